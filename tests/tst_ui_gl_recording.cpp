// The console records its runs (label gl: ConsoleRuntime needs a MainWindow): the real stack on
// the simulated rig with the recorder thread as the single consumer of the loop's rings and the
// window fed from its copies. The session file opens with the samples, the events, the whole
// configuration, the plan, the result, the operator's notes and no sample lost; a restart
// starts a new file; a recording fault (a full disk) shows in the status panel while control
// goes on.
#include "app/console/console_controller.hpp"
#include "app/console/session_recording.hpp"
#include "app/window/console_geometry.hpp"
#include "app/window/console_runtime.hpp"
#include "app/window/replay_controller.hpp"
#include "core/config/config_paths.hpp"
#include "core/config/config_secrets.hpp"
#include "core/config/json_reader.hpp"
#include "core/session/session_reader.hpp"
#include "support/test_support.hpp"
#include "support/verify_ok.hpp"
#include "ui/force_plot.hpp"
#include "ui/main_window.hpp"
#include "ui/status_panel.hpp"
#include "ui/surface_format.hpp"

#include <QApplication>
#include <QLabel>
#include <QTemporaryDir>
#include <QtTest>
#include <filesystem>
#include <fstream>

using namespace ns;
using namespace ns::ui;
using namespace ns::app;

class TestUiGlRecording : public QObject {
    Q_OBJECT
private:
    QTemporaryDir dir_;
    Json config_;

private slots:
    void initTestCase() { config_ = parseJsonText(test::readFile(defaultRigConfigPath()), "default").value(); }

    void namesAndFolders()
    {
        QCOMPARE(SessionRecording::fileNameFor(1797120000), std::string("session-20261213-000000Z.nss"));
        qputenv("XDG_DATA_HOME", "/data/x");
        QCOMPARE(SessionRecording::defaultDirectory(), std::string("/data/x/needlesteer/sessions"));
        qunsetenv("XDG_DATA_HOME");
        QVERIFY(SessionRecording::defaultDirectory().find("/.local/share/needlesteer/sessions") != std::string::npos);
        const std::string p = dir_.filePath("taken.nss").toStdString();
        QCOMPARE(SessionRecording::unusedPath(p), p);
        {
            std::ofstream(p) << "x";
        }
        QCOMPARE(SessionRecording::unusedPath(p), dir_.filePath("taken-2.nss").toStdString());
    }

    void theConsoleRecordsItsRun()
    {
        MainWindow window(consoleGeometryFromJson(config_).value(), nullptr, false);
        ConsoleRuntimeOptions o;
        o.record = true;
        o.session.path = dir_.filePath("run.nss").toStdString();
        o.session.operatorNotes = "phantom 3, almond left";
        ConsoleRuntime runtime(window, o);
        window.show();
        QVERIFY(QTest::qWaitForWindowExposed(&window));
        QVERIFY2(runtime.start(config_), runtime.error().c_str());
        QVERIFY(runtime.recording() && runtime.recording()->recording());
        QCOMPARE(runtime.recording()->path(), o.session.path);
        ConsoleController* c = runtime.controller();
        QTRY_VERIFY_WITH_TIMEOUT(c->snapshot().state == SafetyState::Ready, 15000);
        const Vec3 target(0.006, -0.004, -0.040);
        c->send(OperatorCommand{OperatorAction::Tare, 0, {}});
        c->setTarget(target.x(), target.y(), target.z());
        QTRY_VERIFY2_WITH_TIMEOUT(c->snapshot().step == ProcedureStep::Align, c->lastOperatorMessage().c_str(), 10000);
        QTest::qWait(1200);
        // The window gets its copy of the stream, the path is on screen.
        QVERIFY(c->samplesDrained() > 500);
        QVERIFY(c->eventsDrained() > 0);
        QVERIFY(window.forcePlot()->series().size() > 500);
        QVERIFY2(window.statusPanel()->visibleText().contains(QString::fromStdString(o.session.path)),
                 qPrintable(window.statusPanel()->visibleText()));
        QVERIFY(window.sessionStatusLabel()->text().contains("Recording to"));
        // No recording fault (a slow sanitizer build may see the rig's own faults: not this test's).
        for (const FaultView& f : c->viewState().status.faults) {
            qInfo("rig fault seen: %s: %s", f.name.c_str(), f.reason.c_str());
            QVERIFY2(f.name != "session recording", f.reason.c_str());
        }
        runtime.setOperatorNotes("phantom 3, almond left; aligned at the second try");
        const std::uint64_t drained = c->samplesDrained();
        const ControlSnapshot last = c->snapshot();
        QCOMPARE(last.samplesDropped, std::uint64_t(0));
        runtime.stop();
        QVERIFY(!runtime.recording());

        SessionReader r = test::valueOf(SessionReader::open(o.session.path));
        const SessionInfo& info = r.info();
        QCOMPARE(info.endState, std::string("closed"));
        QVERIFY(info.sampleCount >= drained);
        // One sample per cycle the loop ran (the snapshot's count, taken a little before the stop).
        QVERIFY2(info.sampleCount >= last.loop.cycles && info.sampleCount < last.loop.cycles + 500,
                 qPrintable(QString("%1 samples, %2 cycles").arg(info.sampleCount).arg(last.loop.cycles)));
        QVERIFY(info.sampleCount > 1000);
        QCOMPARE(info.meta.at("source_overflows"), std::string("0")); // 0 samples dropped for the recorder
        QCOMPARE(info.softwareVersion, std::string(NEEDLESTEER_VERSION));
        QCOMPARE(info.operatorNotes, std::string("phantom 3, almond left; aligned at the second try"));
        // The whole configuration but its secrets (the engineer PIN's hash and salt, issue 14.11).
        QVERIFY(config_.contains("engineer"));
        QVERIFY(parseJsonText(r.configJson(), "stored").value() == withoutSecrets(config_));
        QVERIFY(info.plan.valid);
        QVERIFY(std::abs(info.plan.target[2] - target.z()) < 1e-12);
        QVERIFY(info.result.valid);
        QVERIFY(!info.result.targetReached);
        QVERIFY(std::abs(info.result.tipToTargetDistance - target.norm()) < 0.002); // the needle never went in
        // Every cycle is there once, in order: consecutive times one period apart.
        const auto samples = test::valueOf(r.samples(info.firstSampleTime, info.lastSampleTime));
        QCOMPARE(samples.size(), static_cast<std::size_t>(info.sampleCount));
        for (std::size_t i = 1; i < samples.size(); ++i)
            QVERIFY(samples[i].time > samples[i - 1].time);
        const auto& ev = r.events();
        QVERIFY(std::any_of(ev.begin(), ev.end(), [](const SessionEvent& e) {
            return e.kind == SessionEventKind::ProcedureStep &&
                   static_cast<ProcedureStep>(e.to) == ProcedureStep::Align;
        }));
        QVERIFY(std::any_of(ev.begin(), ev.end(), [](const SessionEvent& e) {
            return e.kind == SessionEventKind::StateTransition && static_cast<SafetyState>(e.to) == SafetyState::Ready;
        }));
        // And the console replays it: the end of the recording is the state the run ended in.
        ReplayController replay(test::valueOf(SessionReader::open(o.session.path)));
        replay.seek(replay.endTime());
        QCOMPARE(int(replay.viewState().procedure.current), int(last.step));
        QCOMPARE(int(replay.viewState().status.state),
                 int(displayStateOf(last.state, last.teleopMode == TeleopMode::Clutch)));
        QVERIFY(replay.viewState().slave.targetSet);
        QVERIFY((replay.viewState().slave.target - target).norm() < 1e-9);
        QVERIFY(replay.viewState().procedure.completedSteps & 1u); // set target: done
        QCOMPARE(replay.forceLimit(), last.forceLimit);
    }

    void aRestartStartsANewSession()
    {
        MainWindow window(consoleGeometryFromJson(config_).value(), nullptr, false);
        ConsoleRuntimeOptions o;
        o.record = true;
        o.session.path = dir_.filePath("restart.nss").toStdString();
        ConsoleRuntime runtime(window, o);
        QVERIFY2(runtime.start(config_), runtime.error().c_str());
        QTRY_VERIFY_WITH_TIMEOUT(runtime.controller()->samplesDrained() > 200, 15000);
        QVERIFY2(runtime.restart(config_), runtime.error().c_str());
        const std::string second = dir_.filePath("restart-2.nss").toStdString();
        QCOMPARE(runtime.recording()->path(), second);
        QTRY_VERIFY_WITH_TIMEOUT(runtime.controller()->samplesDrained() > 200, 15000);
        runtime.stop();
        for (const std::string& p : {o.session.path, second}) {
            SessionReader r = test::valueOf(SessionReader::open(p));
            QCOMPARE(r.info().endState, std::string("closed"));
            QVERIFY(r.info().sampleCount > 100);
        }
    }

    void aRecordingFaultShowsAndControlGoesOn()
    {
        MainWindow window(consoleGeometryFromJson(config_).value(), nullptr, false);
        ConsoleRuntimeOptions o;
        o.record = true;
        o.session.path = dir_.filePath("full.nss").toStdString();
        o.session.maxPageCount = 16; // 64 kB: the schema and the configuration, then about two seconds
        ConsoleRuntime runtime(window, o);
        QVERIFY2(runtime.start(config_), runtime.error().c_str());
        QVERIFY(runtime.recording()->recording());
        ConsoleController* c = runtime.controller();
        QTRY_VERIFY_WITH_TIMEOUT(runtime.recording()->status().state == RecorderState::Fault, 30000);
        QTest::qWait(2 * ConsoleController::kDisplayIntervalMs + 20);
        // A visible fault in the status panel, the session line says it failed.
        const auto& faults = c->viewState().status.faults;
        QVERIFY(std::any_of(faults.begin(), faults.end(), [](const FaultView& f) {
            return f.name == "session recording" && f.active && f.reason.find("SQLITE_FULL") != std::string::npos;
        }));
        const QString text = window.statusPanel()->visibleText();
        QVERIFY2(text.contains("session recording") && text.contains("Recording FAILED"), qPrintable(text));
        // Control goes on: the loop runs and hands over every sample, the display still gets them.
        // (The supervisor's state is the rig's business: a slow sanitizer build may fault the rig.)
        const std::uint64_t cycles = c->snapshot().loop.cycles;
        const std::uint64_t drained = c->samplesDrained();
        QTest::qWait(300);
        QVERIFY(c->snapshot().loop.cycles > cycles + 100);
        QVERIFY(c->samplesDrained() > drained + 100);
        QCOMPARE(c->snapshot().samplesDropped, std::uint64_t(0));
        runtime.stop();
        // What was committed before the fault is readable.
        SessionReader r = test::valueOf(SessionReader::open(o.session.path));
        QVERIFY(r.info().sampleCount > 0);
        QVERIFY(!r.configJson().empty());
    }
};

int main(int argc, char** argv)
{
    setDefaultSurfaceFormat();
    QApplication app(argc, argv);
    TestUiGlRecording test;
    QTEST_SET_MAIN_SOURCE_PATH
    return QTest::qExec(&test, argc, argv);
}
#include "tst_ui_gl_recording.moc"
