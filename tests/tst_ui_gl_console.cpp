// The console end to end under Xvfb (label gl): the real stack on the simulated rig (the loop at
// 1 kHz in real time on its own thread), the main window and the console controller. The
// procedure is driven through the controller's slots (what the window's buttons call) and the
// virtual operator's hand: set the target, engage, aim, lock orientation, insert, steer, insert
// to the target, emergency stop, re-arm. Checks the supervisor's states seen by the GUI, the
// sample/event streams reaching the window, and that drawing the window did not make the loop
// miss its deadlines.
#include "core/config/json_reader.hpp"
#include "hardware/sim/sim_stack.hpp"
#include "ui/console_controller.hpp"
#include "ui/force_plot.hpp"
#include "ui/main_window.hpp"
#include "ui/surface_format.hpp"
#include "ui/virtual_master_dock.hpp"
#include "ui/vtk_view.hpp"

#include <QApplication>
#include <QElapsedTimer>
#include <QSignalSpy>
#include <QtTest>
#include <fstream>
#include <sstream>

using namespace ns;
using namespace ns::ui;

namespace {

Json loadDefaultConfig()
{
    const std::string path = std::string(NEEDLESTEER_SOURCE_DIR) + "/resources/config/default-rig.json";
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    return parseJsonText(text.str(), path);
}

ConsoleGeometry geometryOf(const Json& json)
{
    const JsonReader root(json, "");
    ConsoleGeometry g;
    g.master = MasterGeometry::fromJson(root.object("master"));
    g.slave = SlaveGeometry::fromJson(root.object("slave"));
    g.phantom = sim::PhantomParams::fromJson(root.object("phantom"));
    return g;
}

} // namespace

class TestUiGlConsole : public QObject {
    Q_OBJECT
private slots:
    void nextStepTriggers();
    void legLimitMarksOnlyTheLegsAtTheirLimit();
    void procedureThroughTheController();
};

void TestUiGlConsole::legLimitMarksOnlyTheLegsAtTheirLimit()
{
    // The core says which legs the slave IK found outside their stroke; the view marks those.
    ControlSnapshot snap;
    snap.clamps = kClampLegStroke | kClampAngularRate;
    snap.sample.clampFlags = snap.clamps;
    snap.legLimitMask = 0b0100;
    ConsoleViewState st;
    fillViewState(snap, st);
    QCOMPARE(int(st.slave.legLimitMask), 0b0100);
    snap.legLimitMask = 0b1001;
    fillViewState(snap, st);
    QCOMPARE(int(st.slave.legLimitMask), 0b1001);
    // No leg clamp this cycle: nothing marked, whatever the mask held.
    snap.clamps = kClampAngularRate;
    snap.sample.clampFlags = snap.clamps;
    fillViewState(snap, st);
    QCOMPARE(int(st.slave.legLimitMask), 0);
}

void TestUiGlConsole::nextStepTriggers()
{
    QCOMPARE(nextStepTrigger(ProcedureStep::SetTargetAndEntry), ProcedureTrigger::PlanConfirmed);
    QCOMPARE(nextStepTrigger(ProcedureStep::Insert), ProcedureTrigger::Pause);
    QCOMPARE(nextStepTrigger(ProcedureStep::Check), ProcedureTrigger::Correct);
    QCOMPARE(nextStepTrigger(ProcedureStep::Done), ProcedureTrigger::Restart);
}

void TestUiGlConsole::procedureThroughTheController()
{
    Json config = loadDefaultConfig();
    config["phantom"]["target"]["centre_mm"] = {6.0, -4.0, -40.0}; // off axis: the operator must aim
    const Vec3 target(0.006, -0.004, -0.040);
    sim::SimStackOptions so;
    so.timeMode = LoopTimeMode::RealTime;
    sim::SimStack stack(config, so);
    QVERIFY2(stack.boot(), stack.error().c_str());
    const double handle0 = stack.simRig().groundTruth().handlePosition;
    stack.start();
    // Baseline: the loop alone (no window yet) for 1.5 s, on this machine, now.
    QTest::qWait(300);
    const LoopStatsSummary base0 = stack.loop().snapshot().loop;
    QTest::qWait(1500);
    const LoopStatsSummary base1 = stack.loop().snapshot().loop;
    const double baselineMissRate = static_cast<double>(base1.deadlineMisses - base0.deadlineMisses) /
                                    static_cast<double>(std::max<std::uint64_t>(1, base1.cycles - base0.cycles));

    MainWindow window(geometryOf(config), nullptr, false);
    window.resize(1280, 800);
    ConsoleController controller(stack.loop());
    controller.attach(&window);
    auto* hand = new VirtualMasterDock(0.130, &window, &window);
    window.addDockWidget(Qt::LeftDockWidgetArea, hand);
    sim::VirtualOperator& op = stack.simRig().virtualOperator();
    connect(hand, &VirtualMasterDock::poseRequested, &window,
            [&op](const Vec3& mu, double h) { op.setTargetPose(mu, h); });
    hand->setPose(Vec3::Zero(), handle0);
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));

    // The supervisor's states as the GUI saw them.
    std::vector<SafetyState> seen;
    connect(&controller, &ConsoleController::polled, &window, [&] {
        if (seen.empty() || seen.back() != controller.snapshot().state) seen.push_back(controller.snapshot().state);
    });
    QElapsedTimer clock;
    clock.start();
    connect(&controller, &ConsoleController::polled, &window, [&] {
        static ProcedureStep last = ProcedureStep::Count;
        static SafetyState lastState = SafetyState::Count;
        const ControlSnapshot& s = controller.snapshot();
        if (s.step != last || s.state != lastState)
            qInfo("%.2f s: %s / %s, depth %.1f mm", clock.elapsed() * 1e-3, toString(s.state), toString(s.step),
                  s.sample.needleDepth * 1e3);
        last = s.step;
        lastState = s.state;
    });
    controller.start();
    QTRY_VERIFY_WITH_TIMEOUT(controller.snapshot().state == SafetyState::Ready, 5000);
    QTRY_VERIFY_WITH_TIMEOUT(window.slaveView()->frameCount() >= 2, 5000);
    const LoopStatsSummary before = controller.snapshot().loop;
    const std::uint64_t framesBefore = window.slaveView()->frameCount();

    controller.send(OperatorCommand{OperatorAction::Tare, 0, {}});
    controller.setTarget(target.x(), target.y(), target.z());
    QTRY_VERIFY_WITH_TIMEOUT(controller.snapshot().step == ProcedureStep::Align, 3000);
    QVERIFY(controller.viewState().slave.targetSet);
    QVERIFY(controller.viewState().procedure.enabledActions & kActionEngage);

    controller.engage(true);
    QTRY_VERIFY_WITH_TIMEOUT(controller.snapshot().state == SafetyState::Align, 3000);
    QVERIFY(controller.viewState().procedure.engaged);

    // Aim: the master pose whose image points the needle through the RCM at the target.
    const Vec3 axis = -target.normalized();
    const Vec3 k = Vec3::UnitZ().cross(axis);
    const Mat3 r = Eigen::AngleAxisd(std::asin(k.norm()), k.normalized()).toRotationMatrix();
    const Vec3 aim = eulerXyzFromMatrix(stack.cycle().teleoperation().masterImageOf(r));
    hand->setPose(aim, handle0);
    QTRY_VERIFY_WITH_TIMEOUT(controller.snapshot().step == ProcedureStep::Insert, 10000);

    controller.lockOrientation(true);
    QTRY_VERIFY_WITH_TIMEOUT(controller.snapshot().state == SafetyState::Insert, 3000);
    QVERIFY(controller.viewState().procedure.orientationLocked);

    // Insert: push the handle at 16 mm/s of wall-clock time (the needle follows at half that).
    QTimer push;
    QElapsedTimer pushClock;
    pushClock.start();
    connect(&push, &QTimer::timeout, &window,
            [&] { hand->setPose(aim, handle0 + 0.016 * pushClock.nsecsElapsed() * 1e-9); });
    push.start(20);
    QTRY_VERIFY_WITH_TIMEOUT(controller.snapshot().sample.needleDepth > 0.015, 10000);
    // Steer with the needle in (unlock orientation), then lock it again and go on.
    controller.lockOrientation(false);
    QTRY_VERIFY_WITH_TIMEOUT(controller.snapshot().state == SafetyState::Steer, 3000);
    controller.lockOrientation(true);
    QTRY_VERIFY_WITH_TIMEOUT(controller.snapshot().state == SafetyState::Insert, 3000);
    connect(&controller, &ConsoleController::polled, &window, [&] {
        if (controller.snapshot().step == ProcedureStep::Check) // at the target's depth: continue
            controller.send(
                OperatorCommand{OperatorAction::Procedure, static_cast<std::uint8_t>(ProcedureTrigger::Continue), {}});
        if (controller.snapshot().step == ProcedureStep::Retract) push.stop();
    });
    QTRY_VERIFY_WITH_TIMEOUT(controller.snapshot().step == ProcedureStep::Retract, 15000);
    push.stop();
    // The procedure said "target reached" (its guard: within 1 mm); the hand stops on the next
    // display frame, so the needle may go on a little (8 mm/s, a loaded machine): within 3 mm.
    QVERIFY2(controller.snapshot().measurements.tipToTarget <= 0.003,
             qPrintable(QString::number(controller.snapshot().measurements.tipToTarget * 1e3) + " mm"));
    QVERIFY(controller.snapshot().punctures >= 1); // the skin, seen by the puncture detector

    const LoopStatsSummary after = controller.snapshot().loop;
    QVERIFY(window.slaveView()->frameCount() > framesBefore + 10); // the window kept drawing

    controller.emergencyStop();
    QTRY_VERIFY_WITH_TIMEOUT(controller.snapshot().state == SafetyState::EmergencyStop, 3000);
    QTRY_VERIFY(controller.viewState().status.emergencyStopActive);
    controller.rearm();
    QTRY_VERIFY2_WITH_TIMEOUT(controller.snapshot().state == SafetyState::Ready,
                              qPrintable(QString::fromStdString(controller.lastOperatorMessage() + " / " +
                                                                controller.viewState().status.rearmHint)),
                              3000);

    controller.stop();
    stack.stop();

    // The supervisor's path, in order.
    const std::vector<SafetyState> expected{SafetyState::Ready, SafetyState::Align,  SafetyState::Insert,
                                            SafetyState::Steer, SafetyState::Insert, SafetyState::EmergencyStop,
                                            SafetyState::Ready};
    std::size_t at = 0;
    for (SafetyState s : seen)
        if (at < expected.size() && s == expected[at]) ++at;
    QCOMPARE(at, expected.size());
    QCOMPARE(controller.commandsRefused(), std::uint64_t{0});
    // Every 1 kHz sample reached the window (the ring never overflowed) and the events too.
    QCOMPARE(controller.snapshot().samplesDropped, std::uint64_t{0});
    QVERIFY(controller.samplesDrained() >= after.cycles - 100);
    QVERIFY(controller.eventsDrained() > 0);

    // Drawing on the GUI thread must not make the loop miss its deadlines. This machine is shared
    // (2 cores, software OpenGL rasterising on the same cores, other builds running, no
    // SCHED_FIFO), so misses from the OS alone are tolerated: the loop-alone baseline's miss
    // rate times three, plus 1% of the cycles of the driven part, plus 5 for a short run. A GUI
    // that blocked the loop (a lock, a slow consumer) would miss in every frame (30/s, ~3%+).
    const std::uint64_t cycles = after.cycles - before.cycles;
    const std::uint64_t misses = after.deadlineMisses - before.deadlineMisses;
    qInfo("loop: %llu cycles while the GUI drew, %llu deadline misses, period error p99 %.1f us",
          static_cast<unsigned long long>(cycles), static_cast<unsigned long long>(misses),
          after.periodError.p99 * 1e6);
    QVERIFY(cycles > 3000);
    qInfo("baseline (loop alone): %.2f%% of cycles missed", baselineMissRate * 100);
    const double allowed = 3 * baselineMissRate * static_cast<double>(cycles) + static_cast<double>(cycles) / 100 + 5;
    QVERIFY2(static_cast<double>(misses) <= allowed,
             qPrintable(QString("%1 misses, %2 allowed").arg(misses).arg(allowed)));
}

int main(int argc, char** argv)
{
    setDefaultSurfaceFormat();
    QApplication app(argc, argv);
    TestUiGlConsole test;
    QTEST_SET_MAIN_SOURCE_PATH
    return QTest::qExec(&test, argc, argv);
}
#include "tst_ui_gl_console.moc"
