// The app layer's stack composition without widgets (app/console/console_stack): the simulated
// rig's stack on its threads (loop, bus, world, recorder), drained by the controller on this
// thread; a session file per start; the refusals named. Runs under the TSan preset (no UI, no
// cross-thread signals: poll() is called here).
#include "app/console/console_controller.hpp"
#include "app/console/console_stack.hpp"
#include "app/console/operator_text.hpp"
#include "core/config/config_paths.hpp"
#include "core/session/session_reader.hpp"
#include "support/sanitizer.hpp"
#include "support/test_support.hpp"
#include "support/verify_ok.hpp"

#include <QElapsedTimer>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QtTest>
#include <chrono>
#include <functional>
#include <thread>

using namespace ns;
using namespace ns::ui;
using namespace ns::app;

namespace {

/// Polls the controller at display rate until `done` or the time is up.
bool pollUntil(ConsoleController& c, const std::function<bool(const ControlSnapshot&)>& done, int ms)
{
    QElapsedTimer t;
    t.start();
    while (t.elapsed() < ms) {
        c.poll();
        if (done(c.snapshot())) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(ConsoleController::kDisplayIntervalMs));
    }
    return false;
}

/// The state and every latched fault with its measured value, for a failed wait's message.
std::string stateOf(const ConsoleController& c)
{
    const ControlSnapshot& s = c.snapshot();
    std::string text = std::string("state ") + toString(s.state);
    for (std::uint8_t i = 0; i < s.faultCount; ++i)
        text += std::string("; fault ") + toString(s.faults[i].kind) + ": " + faultReason(s.faults[i]);
    return text + "; last message: " + c.lastOperatorMessage();
}

bool contains(const std::string& text, const char* part)
{
    return text.find(part) != std::string::npos;
}

} // namespace

class TestConsoleStack : public QObject {
    Q_OBJECT
    Json config_;
    QTemporaryDir dir_;

private slots:
    void initTestCase()
    {
        config_ = parseJsonText(test::readFile(defaultRigConfigPath()), "default").value();
        if (test::kSanitized) {
            // Under a sanitizer an engaged cycle can take longer than 1 ms: at 1 kHz the loop
            // latched loop-overrun-streak (100 deadline misses in a row, limit 5) once engaged, in
            // CI's tsan step, and once in its asan step (two suites at a time on 2 cores). This
            // suite is about the stack's composition and its threads, not the rate. 500 Hz:
            // force.reflection_cutoff_hz (200) stays below half the rate; SYNC at the period.
            config_["loop"]["rate_hz"] = 500;
            config_["can"]["period_us"] = 2000;
        }
    }

    void theSimulatedStackRunsRecordsAndRefusesARestartWhileEngaged()
    {
        ConsoleStackOptions o;
        o.realTimeScheduling = false;
        o.record = true;
        o.session.path = dir_.filePath("stack.nss").toStdString();
        ConsoleStack stack(o);
        NS_VERIFY_OK(stack.start(config_));
        for (const std::string& w : stack.warnings())
            QVERIFY2(!contains(w, "not recording"), w.c_str());
        QVERIFY(stack.simStack() && stack.loop() && stack.rigStack());
        QVERIFY(stack.recording() && stack.recording()->recording());
        QVERIFY(stack.initialHandlePosition() >= 0);
        ConsoleController& c = *stack.controller();
        // The rate configured (loop.rate_hz: 500 Hz under a sanitizer), not a literal "1 kHz".
        QCOMPARE(c.viewState().status.backend, std::string(test::kSanitized ? "simulated rig (real-time loop, 500 Hz)"
                                                                            : "simulated rig (real-time loop, 1 kHz)"));
        QVERIFY2(pollUntil(
                     c, [](const ControlSnapshot& s) { return s.state == SafetyState::Ready; }, 15000),
                 stateOf(c).c_str());
        QVERIFY(stack.restartRefusal().empty());
        c.setTarget(0.006, -0.004, -0.040);
        QVERIFY2(pollUntil(
                     c, [](const ControlSnapshot& s) { return s.step == ProcedureStep::Align; }, 10000),
                 c.lastOperatorMessage().c_str());
        c.engage(true);
        QVERIFY2(pollUntil(
                     c, [](const ControlSnapshot& s) { return s.state == SafetyState::Align; }, 10000),
                 stateOf(c).c_str());
        QVERIFY2(contains(stack.restartRefusal(), "the robot is engaged (align)"), stack.restartRefusal().c_str());
        c.engage(false);
        QVERIFY2(pollUntil(
                     c, [](const ControlSnapshot& s) { return s.state == SafetyState::Ready; }, 10000),
                 stateOf(c).c_str());
        // The samples arrive at the loop's rate: wait for them rather than assume how long the
        // steps above took (under TSan they took 0.5 s with fewer than 100 drained).
        QVERIFY(pollUntil(
            c, [&c](const ControlSnapshot&) { return c.samplesDrained() > 100; }, 10000));
        QVERIFY(c.eventsDrained() > 0);
        const std::uint64_t drained = c.samplesDrained(); // c goes with the stack's stop
        stack.stop();
        QVERIFY(!stack.active());
        QVERIFY(!stack.controller() && !stack.recording());
        stack.stop(); // idempotent
        SessionReader r = test::valueOf(SessionReader::open(o.session.path));
        QCOMPARE(r.info().endState, std::string("closed"));
        QVERIFY(r.info().sampleCount >= drained || r.info().sampleCount > 100);
        // A second start records into a new file beside the first.
        NS_VERIFY_OK(stack.start(config_));
        QCOMPARE(stack.recording()->path(), dir_.filePath("stack-2.nss").toStdString());
        stack.stop();
    }

    // Latency (issue 15): an operator input makes the controller poll at the input rate for a
    // burst, each input extending it; then the display rate again. Stopped, an input starts nothing.
    void anInputPollsFasterForABurst()
    {
        ConsoleStackOptions o;
        o.realTimeScheduling = false;
        o.record = false;
        ConsoleStack stack(o);
        NS_VERIFY_OK(stack.start(config_));
        ConsoleController& c = *stack.controller();
        c.start();
        QCOMPARE(c.pollIntervalMs(), ConsoleController::kDisplayIntervalMs);
        c.inputArrived();
        QCOMPARE(c.pollIntervalMs(), ConsoleController::kInputPollIntervalMs);
        QSignalSpy polled(&c, &ConsoleController::polled);
        QTest::qWait(ConsoleController::kInputBurstMs / 2);
        c.clutch(false); // a command is an input too: the burst goes on from now
        QTest::qWait(ConsoleController::kInputBurstMs * 3 / 4);
        QCOMPARE(c.pollIntervalMs(), ConsoleController::kInputPollIntervalMs);
        const auto burstPolls = polled.count();
        QVERIFY2(burstPolls >= 20, qPrintable(QString::number(burstPolls))); // ~47 at 8 ms in 375 ms; 11 at 33
        QTRY_COMPARE_WITH_TIMEOUT(c.pollIntervalMs(), ConsoleController::kDisplayIntervalMs,
                                  2 * ConsoleController::kInputBurstMs);
        c.stop();
        c.inputArrived();
        QCOMPARE(c.pollIntervalMs(), 0);
        stack.stop();
    }

    void aWrongNumberOfInterfacesIsNamed()
    {
        ConsoleStackOptions o;
        o.canInterfaces = {"x0", "x1", "x2"};
        ConsoleStack stack(o);
        const Status started = stack.start(config_);
        QVERIFY(!started.ok());
        const std::string e = started.error().message();
        QVERIFY2(contains(e, "--can names 3 interface(s) but the configuration has"), e.c_str());
        QVERIFY2(contains(e, "give one per bus, in that order"), e.c_str());
        QVERIFY(!stack.active());
    }

    void aBusThatCannotBeOpenedIsNamed()
    {
        // The default rig has two buses (master, slave): two interfaces that do not exist.
        ConsoleStackOptions o;
        o.canInterfaces = {"nscan0absent", "nscan1absent"};
        ConsoleStack stack(o);
        const Status started = stack.start(config_);
        QVERIFY(!started.ok());
        const std::string e = started.error().message();
        QVERIFY2(e.rfind("bus master: CAN interface 'nscan0absent': ", 0) == 0, e.c_str());
        QVERIFY(!stack.active());
    }
};

QTEST_GUILESS_MAIN(TestConsoleStack)
#include "tst_app_console_stack.moc"
