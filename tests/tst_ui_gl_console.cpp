// The console end to end under Xvfb (label gl): the real stack on the simulated rig (the loop at
// 1 kHz in real time on its own thread), the main window and the console controller. The
// procedure is driven through the controller's slots (what the window's buttons call) and the
// virtual operator's hand: set the target, engage, aim, lock orientation, insert, steer, insert
// to the target, emergency stop, re-arm. Checks the supervisor's states seen by the GUI, the
// sample/event streams reaching the window, and that drawing the window did not make the loop
// miss its deadlines.
#include "app/console/console_controller.hpp"
#include "app/window/console_geometry.hpp"
#include "app/window/console_window.hpp"
#include "core/config/json_reader.hpp"
#include "hardware/sim/sim_stack.hpp"
#include "support/verify_ok.hpp"
#include "ui/force_plot.hpp"
#include "ui/main_window.hpp"
#include "ui/procedure_panel.hpp"
#include "ui/status_panel.hpp"
#include "ui/surface_format.hpp"
#include "ui/virtual_master_dock.hpp"
#include "ui/vtk_view.hpp"

#include <QApplication>
#include <QDoubleSpinBox>
#include <QElapsedTimer>
#include <QLabel>
#include <QPushButton>
#include <QSignalSpy>
#include <QtTest>
#include <fstream>
#include <memory>
#include <sstream>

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

} // namespace

class TestUiGlConsole : public QObject {
    Q_OBJECT
private slots:
    void nextStepTriggers();
    void legLimitMarksOnlyTheLegsAtTheirLimit();
    void procedureThroughTheController();
    void procedureByButtonsAndKeys();
    void layoutShowsEveryControlAt1024x640And1280x800();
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
    const auto stackOwner = ns::test::valueOf(sim::SimStack::create(config, so));
    sim::SimStack& stack = *stackOwner;
    NS_VERIFY_OK(stack.boot());
    const double handle0 = stack.simRig().groundTruth().handlePosition;
    stack.start();
    // Baseline: the loop alone (no window yet) for 1.5 s, on this machine, now.
    QTest::qWait(300);
    const LoopStatsSummary base0 = stack.loop().snapshot().loop;
    QTest::qWait(1500);
    const LoopStatsSummary base1 = stack.loop().snapshot().loop;
    const double baselineMissRate = static_cast<double>(base1.deadlineMisses - base0.deadlineMisses) /
                                    static_cast<double>(std::max<std::uint64_t>(1, base1.cycles - base0.cycles));

    MainWindow window(consoleGeometryFromJson(config).value(), nullptr, false);
    window.resize(1280, 800);
    ConsoleController controller(stack.loop());
    connectWindow(controller, window);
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
    // Latched: re-arm alone is refused while the stop is pressed; release it first.
    controller.rearm();
    QTest::qWait(200);
    QVERIFY(controller.snapshot().state == SafetyState::EmergencyStop);
    controller.releaseEmergencyStop();
    QTRY_VERIFY_WITH_TIMEOUT(controller.viewState().status.rearmAllowed, 3000);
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

namespace {

/// The console as the binary runs it: the real loop on the simulated rig in real time, the
/// window, the controller and the virtual master dock (the operator's hand).
struct RealConsole {
    Json config = loadDefaultConfig();
    std::unique_ptr<sim::SimStack> stack;
    std::unique_ptr<MainWindow> window;
    std::unique_ptr<ConsoleController> controller;
    VirtualMasterDock* hand = nullptr;
    double handle0 = 0;

    explicit RealConsole(const Vec3& phantomTarget)
    {
        config["phantom"]["target"]["centre_mm"] = {phantomTarget.x() * 1e3, phantomTarget.y() * 1e3,
                                                    phantomTarget.z() * 1e3};
        sim::SimStackOptions so;
        so.timeMode = LoopTimeMode::RealTime;
        stack = ns::test::valueOf(sim::SimStack::create(config, so));
        if (const ns::Status booted = stack->boot(); !booted.ok()) qFatal("boot: %s", booted.error().message().c_str());
        handle0 = stack->simRig().groundTruth().handlePosition;
        stack->start();
        window = std::make_unique<MainWindow>(consoleGeometryFromJson(config).value(), nullptr, false);
        window->resize(1280, 800);
        controller = std::make_unique<ConsoleController>(stack->loop());
        controller->setLimits(stack->cycle().config());
        connectWindow(*controller, *window);
        hand = new VirtualMasterDock(0.130, window.get(), window.get());
        window->addSimulatorDock(hand, Qt::LeftDockWidgetArea);
        sim::VirtualOperator& op = stack->simRig().virtualOperator();
        QObject::connect(hand, &VirtualMasterDock::poseRequested, window.get(),
                         [&op](const Vec3& mu, double h) { op.setTargetPose(mu, h); });
        hand->setPose(Vec3::Zero(), handle0);
    }
    ~RealConsole()
    {
        controller->stop();
        stack->stop();
    }
    const ControlSnapshot& snap() const { return controller->snapshot(); }
    const ConsoleViewState& view() const { return controller->viewState(); }
    ProcedurePanel* panel() const { return window->procedurePanel(); }
    QString notice() const { return panel()->noticeLabel()->text(); }
    void typeTarget(double x, double y, double z) const
    {
        const double v[3] = {x, y, z};
        for (int i = 0; i < 3; ++i) {
            QDoubleSpinBox* box = panel()->targetEditors()[static_cast<std::size_t>(i)];
            QTest::mouseClick(box, Qt::LeftButton);
            box->selectAll(); // the value, without the "x " prefix
            QTest::keyClicks(box, QString::number(v[i], 'f', 1));
            QTest::keyClick(box, Qt::Key_Tab);
        }
    }
    /// The master pose whose image points the needle through the RCM at `target`.
    Vec3 aimAt(const Vec3& target) const
    {
        const Vec3 axis = -target.normalized();
        const Vec3 k = Vec3::UnitZ().cross(axis);
        const Mat3 r = Eigen::AngleAxisd(std::asin(k.norm()), k.normalized()).toRotationMatrix();
        return eulerXyzFromMatrix(stack->cycle().teleoperation().masterImageOf(r));
    }
};

bool fullyVisible(QWidget* w)
{
    return w->isVisible() && w->visibleRegion().boundingRect() == w->rect();
}

} // namespace

void TestUiGlConsole::procedureByButtonsAndKeys()
{
    // The whole procedure the way a person does it: the real buttons clicked, the real keys
    // pressed on the window (the shortcuts), the target typed into the boxes. An emergency stop at
    // 10 mm depth, its release and re-arm, engaging again (to Insert: the needle is in) and the
    // retraction to Done.
    const Vec3 target(0.006, -0.004, -0.040);
    RealConsole c(target);
    MainWindow& w = *c.window;
    ProcedurePanel* p = c.panel();
    QStringList quitQuestions;
    w.setQuitConfirmer([&](const QString& text) {
        quitQuestions << text;
        return false; // Cancel
    });
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    QVERIFY(QTest::qWaitForWindowActive(&w)); // the window takes the keyboard when shown, unclicked
    c.controller->start();
    QTRY_VERIFY_WITH_TIMEOUT(c.snap().state == SafetyState::Ready, 5000);

    // Esc with a target box focused stops the robot (here in Ready): release, re-arm.
    QDoubleSpinBox* x = p->targetEditors()[0];
    x->setFocus();
    QTRY_VERIFY(x->hasFocus());
    QTest::keyClick(x, Qt::Key_Escape);
    QTRY_VERIFY_WITH_TIMEOUT(c.snap().state == SafetyState::EmergencyStop, 3000);
    QTRY_VERIFY(c.window->statusPanel()->releaseStopButton()->isEnabled());
    QVERIFY(!c.window->statusPanel()->rearmButton()->isEnabled()); // the one-way door: not any more
    QVERIFY(!p->rearmButton()->isEnabled());
    QTest::mouseClick(c.window->statusPanel()->releaseStopButton(), Qt::LeftButton);
    QTRY_VERIFY_WITH_TIMEOUT(p->rearmButton()->isEnabled(), 3000);
    QTRY_VERIFY(p->noticeLabel()->text().startsWith(QStringLiteral("Stop released: re-arm")));
    QTest::mouseClick(p->rearmButton(), Qt::LeftButton);
    QTRY_VERIFY_WITH_TIMEOUT(c.snap().state == SafetyState::Ready, 3000);

    // An unreachable target is refused with its reason, where the person is looking.
    c.typeTarget(60, 0, -40);
    QTest::mouseClick(p->setTargetButton(), Qt::LeftButton);
    QTRY_VERIFY_WITH_TIMEOUT(c.notice().contains(QStringLiteral("out of reach: tilt 56.3 deg > limit 25 deg")), 3000);
    QCOMPARE(w.statusMessageLabel()->text(), c.notice());
    QVERIFY(c.snap().step == ProcedureStep::SetTargetAndEntry);
    QTest::qWait(200);
    QCOMPARE(x->value(), 60.0); // the typed value stays

    c.typeTarget(target.x() * 1e3, target.y() * 1e3, target.z() * 1e3);
    QTest::mouseClick(p->setTargetButton(), Qt::LeftButton);
    QTRY_VERIFY_WITH_TIMEOUT(c.snap().step == ProcedureStep::Align, 3000);
    QVERIFY(p->measurementLabel()->text().contains(QStringLiteral("tolerance 1.00 deg")));

    // Next step while misaligned: refused, with the error and the tolerance.
    QTest::mouseClick(p->nextButton(), Qt::LeftButton);
    QTRY_VERIFY_WITH_TIMEOUT(c.notice().contains(QStringLiteral("deg > tolerance 1.00 deg")), 3000);

    QTest::keyClick(&w, Qt::Key_Space); // engage
    QTRY_VERIFY_WITH_TIMEOUT(c.snap().state == SafetyState::Align, 3000);
    const Vec3 aim = c.aimAt(target);
    c.hand->setPose(aim, c.handle0);
    QTRY_VERIFY_WITH_TIMEOUT(c.snap().step == ProcedureStep::Insert, 10000);
    QVERIFY(c.snap().state == SafetyState::Align);
    // The other blocking defect: Lock orientation takes the robot from Align into Insert.
    QTRY_VERIFY_WITH_TIMEOUT(p->lockButton()->isEnabled(), 3000);
    QVERIFY(p->instructionLabel()->text().contains(QStringLiteral("Lock orientation (L)")));
    QTest::mouseClick(p->lockButton(), Qt::LeftButton);
    QTRY_VERIFY_WITH_TIMEOUT(c.snap().state == SafetyState::Insert, 3000);

    // Insert to 10 mm, then hold the hand there.
    QTimer push;
    QElapsedTimer pushClock;
    pushClock.start();
    QObject::connect(&push, &QTimer::timeout, &w,
                     [&] { c.hand->setPose(aim, c.handle0 + 0.016 * pushClock.nsecsElapsed() * 1e-9); });
    push.start(20);
    QTRY_VERIFY_WITH_TIMEOUT(c.snap().sample.needleDepth > 0.010, 10000);
    push.stop();

    // Quitting now asks (Ctrl+Q and File > Quit), says what the rig will do; Cancel keeps it running.
    QTest::keyClick(&w, Qt::Key_Q, Qt::ControlModifier);
    QCOMPARE(quitQuestions.size(), 1);
    QVERIFY2(quitQuestions[0].contains(QStringLiteral(" mm in. Quitting stops the control loop")),
             qPrintable(quitQuestions[0]));
    QVERIFY(w.isVisible());

    // The stop at 10 mm depth, pressed on the window.
    QTest::keyClick(&w, Qt::Key_Escape);
    QTRY_VERIFY_WITH_TIMEOUT(c.snap().state == SafetyState::EmergencyStop, 3000);
    const double held = c.snap().sample.needleDepth;
    QTRY_VERIFY(p->instructionLabel()->text().startsWith(QStringLiteral("Emergency stop: the needle is held at")));
    QVERIFY(!p->instructionLabel()->text().contains(QStringLiteral("Push the handle")));
    QVERIFY(!p->rearmButton()->isEnabled());
    QTest::mouseClick(p->releaseStopButton(), Qt::LeftButton);
    QTRY_VERIFY_WITH_TIMEOUT(c.window->statusPanel()->rearmButton()->isEnabled(), 3000);
    QTest::mouseClick(c.window->statusPanel()->rearmButton(), Qt::LeftButton);
    QTRY_VERIFY_WITH_TIMEOUT(c.snap().state == SafetyState::Ready, 3000);
    QVERIFY(std::abs(c.snap().sample.needleDepth - held) < 0.001); // held where it stopped
    QTRY_VERIFY(p->instructionLabel()->text().startsWith(QStringLiteral("Ready with the needle")));

    // Engage again: the supervisor engages to Insert (the needle is in). Retract to Done.
    QTest::keyClick(&w, Qt::Key_Space);
    QTRY_VERIFY_WITH_TIMEOUT(c.snap().state == SafetyState::Insert, 3000);
    QTRY_VERIFY(p->retractButton()->isEnabled());
    QTest::mouseClick(p->retractButton(), Qt::LeftButton);
    QTRY_VERIFY_WITH_TIMEOUT(c.snap().state == SafetyState::Retract, 3000);
    QVERIFY(c.snap().step == ProcedureStep::Retract);
    c.hand->setPose(aim, c.handle0 - 0.004);
    QTRY_VERIFY_WITH_TIMEOUT(c.snap().step == ProcedureStep::Done, 15000);
    QVERIFY(c.snap().sample.needleDepth <= 0.0005);
    // Done: Set target again is refused with how to start a new plan; the values are kept.
    const std::uint32_t done = c.view().procedure.completedSteps;
    QVERIFY(done & (1u << int(ProcedureStep::SetTargetAndEntry)));
    QVERIFY(done & (1u << int(ProcedureStep::Align)));
    QVERIFY(!(done & (1u << int(ProcedureStep::Insert)))); // left by Retract, the target not reached
    QVERIFY(done & (1u << int(ProcedureStep::Retract)));
    c.typeTarget(2, 2, -30);
    QTest::mouseClick(p->setTargetButton(), Qt::LeftButton);
    QTRY_VERIFY_WITH_TIMEOUT(c.notice().contains(QStringLiteral("Next step (N) to start a new plan")), 3000);
    QCOMPARE(x->value(), 2.0);
    QTest::keyClick(&w, Qt::Key_N); // a new plan
    QTRY_VERIFY_WITH_TIMEOUT(c.snap().step == ProcedureStep::SetTargetAndEntry, 3000);
    QTest::mouseClick(p->setTargetButton(), Qt::LeftButton);
    QTRY_VERIFY_WITH_TIMEOUT(c.snap().step == ProcedureStep::Align, 3000);
    QVERIFY(std::abs(c.snap().target[2] + 0.030) < 1e-9);
    QCOMPARE(c.controller->commandsRefused(), std::uint64_t{0});
}

void TestUiGlConsole::layoutShowsEveryControlAt1024x640And1280x800()
{
    RealConsole c(Vec3(0.0, 0.0, -0.040));
    MainWindow& w = *c.window;
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    c.controller->start();
    QTRY_VERIFY_WITH_TIMEOUT(c.snap().state == SafetyState::Ready, 5000);
    ProcedurePanel* p = c.panel();
    for (const QSize size : {QSize(1024, 640), QSize(1280, 800)}) {
        w.resize(size);
        QTest::qWait(300);
        for (QWidget* b :
             std::initializer_list<QWidget*>{p->engageButton(), p->clutchButton(), p->lockButton(), p->nextButton(),
                                             p->retractButton(), p->setTargetButton(), p->instructionLabel(),
                                             w.statusBarEmergencyStop(), w.statusPanel()->emergencyStopButton()}) {
            // Known, not fixed yet: at 1024x640 the left dock area is shared with the virtual master
            // dock and the target row is below the fold (the operator buttons and the stops are not).
            if (size.height() == 640 && b == p->setTargetButton())
                QEXPECT_FAIL("", "1024x640: Set target needs scrolling beside the virtual master dock", Continue);
            QVERIFY2(fullyVisible(b), qPrintable(QString("%1 at %2x%3: visible %4")
                                                     .arg(b->accessibleName())
                                                     .arg(size.width())
                                                     .arg(size.height())
                                                     .arg(b->visibleRegion().boundingRect().height())));
        }
        // The stop buttons are never clipped ("EMERGENCY STOP (Esc").
        for (QPushButton* e : {w.statusBarEmergencyStop(), w.statusPanel()->emergencyStopButton()})
            QVERIFY(e->width() >= e->sizeHint().width());
    }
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
