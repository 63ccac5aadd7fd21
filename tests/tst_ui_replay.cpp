// The console's replay logic offscreen (no window): a synthetic procedure recorded through the
// Recorder, replayed by ReplayController with an injected wall clock. Play advances by speed x
// wall time, pause holds, seeking gives the recorded state of that time (step, depth, force,
// events so far, faults), seeking back refills the traces, the end of the session stops. A
// two-plan scripted session (tests/support/scripted_session.hpp): each plan is drawn from the
// time it was set; previous/next event says which event; the event list seeks; the seek bar
// carries the markers; the operator's notes are shown.
#include "app/console/console_controller.hpp"
#include "app/window/replay_bar.hpp"
#include "app/window/replay_controller.hpp"
#include "app/window/replay_panel.hpp"
#include "core/config/config_paths.hpp"
#include "core/session/recorder.hpp"
#include "core/session/synthetic_session.hpp"
#include "support/scripted_session.hpp"
#include "support/verify_ok.hpp"
#include "ui/replay_events.hpp"

#include <QLabel>
#include <QPlainTextEdit>
#include <QSignalSpy>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QtTest>
#include <fstream>
#include <sstream>
#include <thread>

using namespace ns;
using namespace ns::ui;
using namespace ns::app;

class TestUiReplay : public QObject {
    Q_OBJECT
private:
    QTemporaryDir dir_;
    std::string path_;
    std::vector<ControlSample> expected_;
    std::vector<SessionEvent> events_;
    double configForceLimit_ = 0;
    double wall_ = 100.0;

    const ControlSample& expectedAt(double t) const
    {
        const auto it = std::upper_bound(expected_.begin(), expected_.end(), t,
                                         [](double v, const ControlSample& s) { return v < s.time; });
        return it == expected_.begin() ? expected_.front() : *std::prev(it);
    }
    std::size_t eventsUpTo(double t) const
    {
        return static_cast<std::size_t>(
            std::count_if(events_.begin(), events_.end(), [t](const SessionEvent& e) { return e.time <= t; }));
    }
    std::unique_ptr<ReplayController> open()
    {
        auto c = std::make_unique<ReplayController>(test::valueOf(SessionReader::open(path_)));
        c->setClock([this] { return wall_; });
        return c;
    }

    std::string scripted_;
    test::ScriptedSession script_;

private slots:
    void initTestCase()
    {
        scripted_ = dir_.filePath("two-plans.nss").toStdString();
        script_.passes = {{{0.005, 0, -0.040}, {0, 0, 0}, 0.0403, true},
                          {{-0.006, 0.004, -0.035}, {0, 0, 0}, 0.030, true}};
        QVERIFY(test::writeScriptedSession(script_, scripted_));
        std::ifstream in(defaultRigConfigPath());
        std::stringstream text;
        text << in.rdbuf();
        configForceLimit_ = ControlConfig::fromJson(parseJsonText(text.str(), "default").value()).safety.forceLimit;
        QVERIFY(configForceLimit_ > 0);

        path_ = dir_.filePath("replay.nss").toStdString();
        SyntheticProcedure proc(SyntheticOptions{12, 1000, 3});
        SyntheticSource source(proc, 250);
        RecorderOptions o;
        o.path = path_;
        o.configJson = text.str();
        o.plan = proc.plan();
        Recorder rec(o, source, &source);
        test::require(rec.start());
        while (rec.samplesWritten() < proc.totalSamples() && rec.state() == RecorderState::Recording)
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
        rec.stop();
        QCOMPARE(int(rec.state()), int(RecorderState::Stopped));
        SyntheticProcedure again(SyntheticOptions{12, 1000, 3});
        while (!again.done())
            expected_.push_back(again.next());
        std::array<SessionEvent, 64> buf;
        for (std::size_t n; (n = again.popEvents(buf)) > 0;)
            events_.insert(events_.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
        QVERIFY(events_.size() > 6);
    }

    void opensPausedAtTheStart()
    {
        auto c = open();
        QVERIFY(!c->playing());
        QCOMPARE(c->time(), c->startTime());
        QVERIFY(std::abs(c->endTime() - expected_.back().time) < 1e-6);
        QCOMPARE(c->forceLimit(), configForceLimit_);
        QCOMPARE(c->viewState().forceLimit, configForceLimit_);
        QCOMPARE(c->viewState().procedure.enabledActions, 0u); // a replay sends nothing
        QVERIFY(c->viewState().slave.targetSet);
        QVERIFY(c->viewState().status.session.find("Replay of") == 0);
        QVERIFY(c->viewState().status.session.find("replay.nss") != std::string::npos);
    }

    void playAdvancesBySpeedTimesWallTime()
    {
        auto c = open();
        QSignalSpy playing(c.get(), &ReplayController::playingChanged);
        const double t0 = c->time();
        wall_ += 5; // time passing while paused does not count
        c->play();
        QVERIFY(c->playing());
        QCOMPARE(playing.count(), 1);
        wall_ += 0.5;
        c->tick();
        QVERIFY(std::abs(c->time() - (t0 + 0.5)) < 1e-9);
        c->setSpeed(4);
        QCOMPARE(c->speed(), 4.0);
        wall_ += 0.25;
        c->tick();
        QVERIFY(std::abs(c->time() - (t0 + 1.5)) < 1e-9);
        c->setSpeed(0.25);
        wall_ += 2;
        c->tick();
        QVERIFY(std::abs(c->time() - (t0 + 2.0)) < 1e-9);
        c->setSpeed(100); // clamped to the bar's range
        QCOMPARE(c->speed(), ReplayController::kMaxSpeed);
        c->setSpeed(0.01);
        QCOMPARE(c->speed(), ReplayController::kMinSpeed);
        // The samples handed on follow the time: all of them up to now, each once.
        const double now = c->time();
        const auto upToNow = static_cast<std::uint64_t>(std::count_if(
            expected_.begin(), expected_.end(), [now](const ControlSample& s) { return s.time <= now + 1e-9; }));
        QCOMPARE(c->samplesShown(), upToNow);
        QCOMPARE(c->refills(), 1); // only the first frame
    }

    void pauseHolds()
    {
        auto c = open();
        c->play();
        wall_ += 1;
        c->tick();
        const double t = c->time();
        c->pause();
        QVERIFY(!c->playing());
        wall_ += 3;
        c->tick();
        c->tick();
        QCOMPARE(c->time(), t);
        c->togglePlay();
        wall_ += 0.5;
        c->tick();
        QVERIFY(std::abs(c->time() - (t + 0.5)) < 1e-9);
    }

    void seekGivesTheStateOfThatTime()
    {
        auto c = open();
        const double start = c->startTime();
        // In Steer (past the check, the clutch and the fault), then back into Align, then Insert.
        for (const double rel : {9.0, 1.0, 5.0, 11.9}) {
            const double t = start + rel;
            const int refillsBefore = c->refills();
            const double before = c->time();
            c->seek(t);
            QVERIFY(std::abs(c->time() - t) < 1e-9);
            const ControlSample& want = expectedAt(t);
            const ConsoleViewState& v = c->viewState();
            QCOMPARE(int(v.procedure.current), int(want.step));
            QVERIFY2(std::abs(v.slave.needleDepth - want.needleDepth) < 1e-6,
                     qPrintable(QString("depth %1 vs %2").arg(v.slave.needleDepth).arg(want.needleDepth)));
            QVERIFY(std::abs(c->currentSample().forceFiltered - want.forceFiltered) < 1e-4);
            QVERIFY(std::abs(v.slave.mu.x() - want.slaveMu[0]) < 1e-6);
            QVERIFY(std::abs(v.master.handlePosition - want.handlePosition) < 1e-6);
            QCOMPARE(c->eventsSoFar().size(), eventsUpTo(t));
            QCOMPARE(int(v.status.state), int(displayStateOf(want.mode, want.teleopMode == 4)));
            if (t < before) QCOMPARE(c->refills(), refillsBefore + 1); // back: the traces are rebuilt
            // After a refill the window holds the samples of the refill window before t.
            if (c->refills() > refillsBefore) {
                const double t0 = std::max(start, t - ReplayController::kRefillSeconds);
                const auto n = static_cast<std::uint64_t>(
                    std::count_if(expected_.begin(), expected_.end(),
                                  [&](const ControlSample& s) { return s.time >= t0 - 1e-9 && s.time <= t + 1e-9; }));
                QCOMPARE(c->samplesShown(), n);
            }
        }
        c->seek(start + 9.0);
        QCOMPARE(int(c->viewState().procedure.current), int(ProcedureStep::Steer));
        const std::uint32_t done = c->viewState().procedure.completedSteps;
        for (const ProcedureStep s :
             {ProcedureStep::SetTargetAndEntry, ProcedureStep::Align, ProcedureStep::Insert, ProcedureStep::Check})
            QVERIFY2(done & (1u << static_cast<unsigned>(s)), toString(s));
        QVERIFY(!(done & (1u << static_cast<unsigned>(ProcedureStep::Steer))));
        QVERIFY(!c->viewState().status.stateReason.empty());
        // Beyond the ends: clamped.
        c->seek(start - 5);
        QCOMPARE(c->time(), start);
        c->seek(start + 500);
        QCOMPARE(c->time(), c->endTime());
    }

    void faultsFollowTheEvents()
    {
        auto c = open();
        const auto fault = std::find_if(events_.begin(), events_.end(),
                                        [](const SessionEvent& e) { return e.kind == SessionEventKind::Fault; });
        const auto cleared = std::find_if(events_.begin(), events_.end(), [](const SessionEvent& e) {
            return e.kind == SessionEventKind::FaultCleared;
        });
        QVERIFY(fault != events_.end() && cleared != events_.end() && cleared->time > fault->time);
        c->seek(fault->time - 0.01);
        QVERIFY(c->viewState().status.faults.empty());
        c->seek(0.5 * (fault->time + cleared->time));
        QCOMPARE(c->viewState().status.faults.size(), std::size_t(1));
        QCOMPARE(c->viewState().status.faults[0].reason, std::string(fault->reason));
        QCOMPARE(int(c->viewState().status.state), int(SupervisorState::Fault));
        QVERIFY(!c->viewState().status.rearmAllowed);
        c->seek(cleared->time + 0.01);
        QVERIFY(c->viewState().status.faults.empty());
    }

    void stepsBetweenEvents()
    {
        auto c = open();
        c->seek(c->startTime() + 3.0);
        const double t = c->time();
        c->stepToNextEvent();
        const auto next =
            std::find_if(events_.begin(), events_.end(), [t](const SessionEvent& e) { return e.time > t; });
        QVERIFY(next != events_.end());
        QVERIFY(std::abs(c->time() - next->time) < 1e-9);
        c->stepToPreviousEvent();
        const auto prev = std::find_if(events_.rbegin(), events_.rend(),
                                       [&](const SessionEvent& e) { return e.time < next->time - 1e-9; });
        QVERIFY(prev != events_.rend());
        QVERIFY(std::abs(c->time() - prev->time) < 1e-9);
    }

    void theEndStops()
    {
        auto c = open();
        QSignalSpy finished(c.get(), &ReplayController::finished);
        c->seek(c->endTime() - 0.2);
        c->setSpeed(2);
        c->play();
        wall_ += 0.05;
        c->tick();
        QVERIFY(c->playing());
        wall_ += 1.0;
        c->tick();
        QVERIFY(!c->playing());
        QVERIFY(c->atEnd());
        QCOMPARE(c->time(), c->endTime());
        QCOMPARE(finished.count(), 1);
        wall_ += 1.0;
        c->tick();
        QCOMPARE(c->time(), c->endTime());
        QCOMPARE(finished.count(), 1);
        // Play at the end starts over.
        c->play();
        QCOMPARE(c->time(), c->startTime());
        QVERIFY(c->playing());
    }

    void sharesTheLiveMapping()
    {
        // The replay's view of a sample is the live path's fillViewState of the same data.
        const ControlSample& s = expectedAt(expected_.front().time + 6.5);
        SessionPlan plan;
        plan.valid = true;
        plan.target = {0.004, -0.003, -0.040};
        const ControlSnapshot snap = snapshotFromSample(s, plan, 1, 3.5);
        QCOMPARE(int(snap.state), int(s.mode));
        QCOMPARE(snap.clamps, s.clampFlags);
        QVERIFY(snap.targetSet);
        const Vec3 tip(s.tipPosition[0], s.tipPosition[1], s.tipPosition[2]);
        // The tip position the cycle recorded and the procedure's measurement from the pose agree.
        QVERIFY(std::abs(snap.measurements.tipToTarget - (tip - Vec3(0.004, -0.003, -0.040)).norm()) < 2e-4);
        ConsoleViewState v;
        fillViewState(snap, v);
        QCOMPARE(v.slave.needleDepth, s.needleDepth);
        QCOMPARE(v.master.phi, s.masterJoint);
        QCOMPARE(v.forceLimit, 3.5);
        QCOMPARE(v.procedure.insertionPass, 1);
    }

    // The plan is drawn from the time it was set, and the second plan replaces the first then.
    void planAppearsWhenItWasSet()
    {
        ReplayController c(test::valueOf(SessionReader::open(scripted_)));
        c.setClock([this] { return wall_; });
        const double set1 = script_.planTimes[0], set2 = script_.planTimes[1];
        c.seek(set1 - 0.05);
        QVERIFY(!c.viewState().slave.targetSet);
        QVERIFY(!c.planAt(c.time()).valid);
        c.seek(set1 + 0.05);
        QVERIFY(c.viewState().slave.targetSet);
        QVERIFY(std::abs(c.viewState().slave.target.x() - 0.005) < 1e-9);
        c.seek(set2 - 0.05);
        QVERIFY(std::abs(c.viewState().slave.target.x() - 0.005) < 1e-9);
        c.seek(set2 + 0.05);
        QVERIFY(std::abs(c.viewState().slave.target.x() + 0.006) < 1e-9);
        QVERIFY(std::abs(c.viewState().slave.target.y() - 0.004) < 1e-9);
    }

    // Previous / next event say which event they went to, on the bar and in the list.
    void stepsSayWhichEvent()
    {
        ReplayController c(test::valueOf(SessionReader::open(scripted_)));
        c.setClock([this] { return wall_; });
        ReplayBar bar(c);
        ReplayPanel panel(c);
        QSignalSpy reached(&c, &ReplayController::eventReached);
        c.seek(c.startTime());
        c.stepToNextEvent(); // the first plan
        QCOMPARE(reached.count(), 1);
        QVERIFY2(c.lastEventLine().contains("operator: target set at (5.0, 0.0, -40.0) mm"),
                 qPrintable(c.lastEventLine()));
        QVERIFY(bar.eventLabel()->text().contains("target set at (5.0, 0.0, -40.0) mm"));
        QCOMPARE(panel.eventList()->currentRow(), 0);
        c.stepToNextEvent(); // the procedure's target-reached step of pass 1
        QVERIFY2(c.lastEventLine().contains("step: insert -> retract"), qPrintable(c.lastEventLine()));
        QVERIFY(bar.eventLabel()->text().contains("insert -> retract (target-reached)"));
        QCOMPARE(panel.eventList()->currentRow(), 1);
        c.stepToPreviousEvent();
        QVERIFY(c.lastEventLine().contains("target set at (5.0, 0.0, -40.0) mm"));
        QCOMPARE(c.time(), script_.planTimes[0]);
    }

    // A click on a row of the event list seeks to that event; the notes are shown.
    void eventListSeeksAndNotesAreShown()
    {
        ReplayController c(test::valueOf(SessionReader::open(scripted_)));
        c.setClock([this] { return wall_; });
        ReplayPanel panel(c);
        panel.resize(500, 300);
        panel.show();
        QTableWidget* list = panel.eventList();
        QCOMPARE(list->accessibleName(), QString("Replay events"));
        QCOMPARE(list->rowCount(), static_cast<int>(script_.events.size()));
        QCOMPARE(list->item(2, 1)->text(), QString("operator"));
        QVERIFY(list->item(2, 2)->text().startsWith("target set at (-6.0, 4.0, -35.0) mm"));
        QCOMPARE(list->item(2, 0)->text(), QString::number(script_.planTimes[1] - c.startTime(), 'f', 2));
        const QRect cell = list->visualItemRect(list->item(2, 2));
        QTest::mouseClick(list->viewport(), Qt::LeftButton, {}, cell.center());
        QCOMPARE(c.time(), script_.planTimes[1]);
        QVERIFY(std::abs(c.viewState().slave.target.x() + 0.006) < 1e-9);
        QCOMPARE(panel.notes()->accessibleName(), QString("Session notes"));
        QCOMPARE(panel.notes()->toPlainText(), QString("two targets, one session"));
        QVERIFY(panel.notes()->isReadOnly());
    }

    // The seek bar marks faults, punctures and steps at their times, in their colours.
    void seekBarCarriesTheMarkers()
    {
        ReplayController c(test::valueOf(SessionReader::open(path_)));
        c.setClock([this] { return wall_; });
        ReplayBar bar(c);
        bar.resize(900, 60);
        bar.show();
        const auto& events = c.reader().events();
        const auto markers = std::count_if(events.begin(), events.end(), isReplayMarker);
        QVERIFY(markers >= 4);
        QCOMPARE(static_cast<long>(bar.slider()->marks().size()), static_cast<long>(markers));
        const auto fault = std::find_if(events.begin(), events.end(),
                                        [](const SessionEvent& e) { return e.kind == SessionEventKind::Fault; });
        QVERIFY(fault != events.end());
        const double fraction = (fault->time - c.startTime()) / (c.endTime() - c.startTime());
        const auto mark =
            std::find_if(bar.slider()->marks().begin(), bar.slider()->marks().end(),
                         [&](const ReplaySeekSlider::Mark& m) { return std::abs(m.fraction - fraction) < 1e-9; });
        QVERIFY(mark != bar.slider()->marks().end());
        QCOMPARE(mark->colour, replayMarkerColour(*fault));
        const QImage img = bar.slider()->grab().toImage();
        const int x = bar.slider()->markX(fraction);
        const QColor top = img.pixelColor(x, 1);
        QVERIFY2(top.red() > 180 && top.green() < 80, qPrintable(top.name()));
        QVERIFY(bar.slider()->markX(0.0) < bar.slider()->markX(1.0));
    }
};

QTEST_MAIN(TestUiReplay)
#include "tst_ui_replay.moc"
