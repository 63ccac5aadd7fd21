// The loop's watchdog under stress (issue 14.12), under Xvfb (label gl): the real stack on the
// simulated rig (the loop at 1 kHz in real time on its own thread) with the console window drawing
// flat out (a 0 ms timer repainting it) while stress-ng loads every CPU. The loop thread is made
// late on purpose from its world hook, once below the watchdog's 30 ms (no fault) and once beyond
// it (a LoopWatchdog fault, detected in the very cycle that came late, with the safe reaction).
#include "app/console/console_controller.hpp"
#include "app/window/console_geometry.hpp"
#include "app/window/console_window.hpp"
#include "core/config/json_reader.hpp"
#include "hardware/sim/sim_stack.hpp"
#include "support/verify_ok.hpp"
#include "ui/main_window.hpp"
#include "ui/vtk_view.hpp"

#include <QApplication>
#include <QProcess>
#include <QStandardPaths>
#include <QtTest>
#include <atomic>
#include <fstream>
#include <sstream>
#include <thread>

using namespace ns;
using namespace ns::ui;
using namespace ns::app;

namespace {

Json loadDefaultConfig()
{
    const std::string path = std::string(NEEDLESTEER_SOURCE_DIR) + "/resources/config/default-rig.json";
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    return parseJsonText(text.str(), path).value();
}

const ActiveFault* findFault(const ControlSnapshot& s, FaultKind k)
{
    for (std::size_t i = 0; i < s.faultCount && i < s.faults.size(); ++i)
        if (s.faults[i].kind == k) return &s.faults[i];
    return nullptr;
}

} // namespace

class TestUiGlWatchdog : public QObject {
    Q_OBJECT
private slots:
    void lateCycleBeyondTheLimitFaultsBelowItDoesNot();
};

void TestUiGlWatchdog::lateCycleBeyondTheLimitFaultsBelowItDoesNot()
{
    const QString stressNg = QStandardPaths::findExecutable("stress-ng");
    QVERIFY2(!stressNg.isEmpty(), "stress-ng is missing (scripts/install-deps.sh --test installs it)");
    QProcess stress;
    stress.start(stressNg, {"--cpu", "0", "--cpu-method", "matrixprod", "--timeout", "60s", "--quiet"});
    QVERIFY(stress.waitForStarted());

    // The dVRK-like 30 ms limit the classic profile uses (the simulated rig's default is 100 ms:
    // software OpenGL on a 2-core VM wakes a SCHED_FIFO loop 30+ ms late now and then).
    Json config = loadDefaultConfig();
    config["safety"]["loop_watchdog_ms"] = 30;
    sim::SimStackOptions so;
    so.timeMode = LoopTimeMode::RealTime;
    const auto stackOwner = ns::test::valueOf(sim::SimStack::create(config, so));
    sim::SimStack& stack = *stackOwner;
    NS_VERIFY_OK(stack.boot());
    // The stalls, on the loop thread: sleep in the world hook (the cycle's work takes that long,
    // the next cycle comes that late). Session times of the stalled cycles are kept for the checks.
    constexpr double kBelow = 0.015, kBeyond = 0.060;
    std::atomic<int> stage{0};
    std::atomic<double> beyondAt{-1};
    // stage 1 / 3: the test asks for a stall; the hook stalls once and moves to 2 / 4.
    stack.setWorldHook([&](double) {
        if (stage == 1) {
            std::this_thread::sleep_for(std::chrono::duration<double>(kBelow));
            stage = 2;
        } else if (stage == 3) {
            beyondAt = stack.cycle().sample().time;
            std::this_thread::sleep_for(std::chrono::duration<double>(kBeyond));
            stage = 4;
        }
    });
    stack.start();

    MainWindow window(consoleGeometryFromJson(config).value(), nullptr, false);
    window.resize(1280, 800);
    ConsoleController controller(stack.loop());
    connectWindow(controller, window);
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));
    QTimer flatOut;             // the console drawing as fast as it can, beside the controller's 30 Hz poll
    std::uint64_t repaints = 0; // the window's paints (a view renders its scene only when it changed)
    connect(&flatOut, &QTimer::timeout, &window, [&] {
        window.repaint();
        ++repaints;
    });
    flatOut.start(0);
    controller.start();
    QTRY_VERIFY_WITH_TIMEOUT(controller.snapshot().state == SafetyState::Ready, 10000);
    const std::uint64_t frames0 = window.slaveView()->frameCount();
    const std::uint64_t repaints0 = repaints;

    // Below the limit: a 15 ms late cycle on a loaded machine is no fault.
    QTest::qWait(1000);
    stage = 1;
    QTRY_VERIFY_WITH_TIMEOUT(stage == 2, 10000);
    QTest::qWait(1000);
    const ControlSnapshot calm = controller.snapshot();
    // (QVERIFY2 evaluates its message always: no dereference of a fault that is not there.)
    const ActiveFault* early = findFault(calm, FaultKind::LoopWatchdog);
    QVERIFY2(early == nullptr,
             qPrintable(QString("watchdog fault below the limit: %1 s late").arg(early ? early->value : 0.0)));
    QCOMPARE(calm.state, SafetyState::Ready);
    qInfo("below: worst period error %.1f ms with the window drawing and stress-ng", calm.loop.periodError.max * 1e3);
    stage = 3;

    // Beyond it: the fault, in the cycle that came late, with the safe reaction.
    QTRY_VERIFY_WITH_TIMEOUT(findFault(controller.snapshot(), FaultKind::LoopWatchdog) != nullptr, 20000);
    const ControlSnapshot s = controller.snapshot();
    const ActiveFault* f = findFault(s, FaultKind::LoopWatchdog);
    QCOMPARE(s.state, SafetyState::Fault);
    QVERIFY2(f->value >= kBeyond - 0.001 && f->threshold == 0.030, qPrintable(QString::number(f->value)));
    // The late cycle's session time is the stall's plus its length: detected there, not later.
    QVERIFY2(f->detectedAt >= beyondAt + kBeyond - 0.002 && f->detectedAt <= beyondAt + kBeyond + 0.005,
             qPrintable(QString("stall at %1 s, detected at %2 s").arg(beyondAt.load()).arg(f->detectedAt)));
    QVERIFY(s.reactions & kReactNeedleHold);
    QVERIFY(s.reactions & kReactHandleRampToZero);
    QVERIFY(repaints > repaints0 + 10); // the window kept drawing
    qInfo("beyond: %.1f ms late, detected at %.4f s (stall at %.4f s); %llu frames drawn", f->value * 1e3,
          f->detectedAt, beyondAt.load(), static_cast<unsigned long long>(window.slaveView()->frameCount() - frames0));
    controller.stop();
    stack.stop();
    stress.kill();
    stress.waitForFinished();
}

QTEST_MAIN(TestUiGlWatchdog)
#include "tst_ui_gl_watchdog.moc"
