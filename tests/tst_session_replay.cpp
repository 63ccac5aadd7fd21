// Replay of a recorded session: seeking, advancing at a speed, pausing, the sample in force and
// the events that have happened by the cursor's time.
#include "core/session/recorder.hpp"
#include "core/session/replay_cursor.hpp"
#include "core/session/session_reader.hpp"
#include "core/session/synthetic_session.hpp"
#include "support/verify_ok.hpp"

#include <QTemporaryDir>
#include <QtTest>
#include <thread>

using namespace ns;

class TestSessionReplay : public QObject {
    Q_OBJECT
private:
    QTemporaryDir dir_;
    std::string path_;
    std::vector<ControlSample> expected_;

private slots:
    void initTestCase()
    {
        path_ = dir_.filePath("replay.nss").toStdString();
        SyntheticProcedure proc(SyntheticOptions{10, 1000, 21});
        SyntheticSource source(proc, 300);
        RecorderOptions o;
        o.path = path_;
        o.configJson = "{}";
        Recorder rec(o, source, &source);
        test::require(rec.start());
        // The generator belongs to the recorder thread now: watch the recorder's atomic count.
        while (rec.samplesWritten() < proc.totalSamples() && rec.state() == RecorderState::Recording)
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
        rec.stop();
        QCOMPARE(rec.state(), RecorderState::Stopped);
        SyntheticProcedure again(SyntheticOptions{10, 1000, 21});
        while (!again.done())
            expected_.push_back(again.next());
    }

    void startsPausedAtTheFirstSample()
    {
        SessionReader r = test::valueOf(SessionReader::open(path_));
        ReplayCursor c(r);
        QVERIFY(!c.playing());
        QCOMPARE(c.time(), r.info().firstSampleTime);
        QCOMPARE(c.current().time, c.time());
        QVERIFY(std::fabs(c.time() - expected_.front().time) < 1e-9);
        QCOMPARE(c.endTime(), r.info().lastSampleTime);
        // Two events are stamped at t = 0 (rig ready, target set).
        QCOMPARE(c.eventsUpToNow().size(), std::size_t(2));
    }

    void seekGivesTheSampleInForce()
    {
        SessionReader r = test::valueOf(SessionReader::open(path_));
        ReplayCursor c(r);
        for (double t : {4.2, 0.05, 9.5, 3.0001, 7.77}) {
            c.seek(t);
            QCOMPARE(c.time(), t);
            // The newest recorded sample at or before t.
            const auto it = std::upper_bound(expected_.begin(), expected_.end(), t,
                                             [](double v, const ControlSample& s) { return v < s.time; }) -
                            1;
            QVERIFY(std::fabs(c.current().time - it->time) < 1e-9);
            QVERIFY(std::fabs(c.current().needleDepth - it->needleDepth) < 1e-7);
            QCOMPARE(c.current().step, it->step);
            for (const SessionEvent& e : c.eventsUpToNow())
                QVERIFY(e.time <= t);
            const std::size_t after = static_cast<std::size_t>(
                std::count_if(r.events().begin(), r.events().end(), [&](const SessionEvent& e) { return e.time > t; }));
            QCOMPARE(c.eventsUpToNow().size() + after, r.events().size());
        }
        c.seek(-5);
        QCOMPARE(c.time(), c.startTime());
        c.seek(1e6);
        QCOMPARE(c.time(), c.endTime());
        QVERIFY(c.atEnd());
    }

    void playAdvancesBySpeedAndStopsAtTheEnd()
    {
        SessionReader r = test::valueOf(SessionReader::open(path_));
        ReplayCursor c(r);
        c.seek(2.0);
        c.tick(0.5); // paused: no motion
        QCOMPARE(c.time(), 2.0);
        c.setSpeed(4);
        c.play();
        QVERIFY(c.playing());
        std::size_t seen = c.eventsUpToNow().size();
        double last = c.time();
        std::size_t fresh = 0;
        while (c.playing()) {
            c.tick(1.0 / 60); // GUI frames
            QVERIFY(c.time() >= last);
            fresh += c.eventsSince(last).size();
            last = c.time();
            QVERIFY(c.current().time <= c.time() + 1e-12);
        }
        QVERIFY(c.atEnd());
        QCOMPARE(seen + fresh, c.eventsUpToNow().size());
        QCOMPARE(c.eventsUpToNow().size(), r.events().size());
        // Backwards too; a steer step was reached at 68 % of the run.
        QVERIFY(!c.advance(-100));
        QCOMPARE(c.time(), c.startTime());
        QVERIFY(c.advance(6.9));
        QCOMPARE(c.current().step, ProcedureStep::Steer);
        c.setSpeed(-1); // refused: keeps 4
        QCOMPARE(c.speed(), 4.0);
        c.pause();
        QVERIFY(!c.playing());
    }
};

QTEST_GUILESS_MAIN(TestSessionReplay)
#include "tst_session_replay.moc"
