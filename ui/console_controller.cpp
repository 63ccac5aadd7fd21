#include "ui/console_controller.hpp"

#include "core/kinematics/rotations.hpp"
#include "hardware/can/transport.hpp"
#include "ui/main_window.hpp"
#include "ui/session_recording.hpp"

#include <algorithm>
#include <cstdio>

namespace ns::ui {

namespace {

/// Clamps that mean a workspace or stroke limit (the rate limits only slow the slave down).
constexpr std::uint16_t kLimitClamps = kClampTilt | kClampRoll | kClampStroke | kClampLegStroke | kClampIkFailed;

void fillProcedure(const OperatorState& snap, ProcedureViewState& p)
{
    p.current = snap.step;
    p.insertionPass = snap.corrections;
    p.instruction = operatorInstruction(snap);
    p.measurement = operatorMeasurement(snap);
    p.tolerances = toleranceText(snap.procedureLimits);
    p.engaged = isEngaged(snap.state);
    p.clutchActive = snap.teleopMode == TeleopMode::Clutch;
    p.orientationLocked = snap.state == SafetyState::Insert;
    p.stopped = snap.state == SafetyState::Fault || snap.state == SafetyState::EmergencyStop;
    if (snap.targetSet) p.target = Vec3(snap.target[0], snap.target[1], snap.target[2]);
    p.enabledActions = operatorActions(snap);
}

void fillFaults(const OperatorState& snap, StatusViewState& ss)
{
    const bool stopped = snap.state == SafetyState::Fault || snap.state == SafetyState::EmergencyStop;
    ss.faults.clear();
    const ActiveFault* cause = nullptr;
    for (std::size_t i = 0; i < snap.faultCount && i < snap.faults.size(); ++i) {
        const ActiveFault& f = snap.faults[i];
        FaultView v;
        v.name = toString(f.kind);
        if (f.node != RigNode::Count) v.name += std::string(" (") + toString(f.node) + ")";
        v.reason = faultReason(f);
        v.remedy = faultRemedyText(f.kind);
        v.time = f.detectedAt;
        v.active = f.causePresent;
        v.latched = true;
        if (f.causePresent && !cause) cause = &f;
        ss.faults.push_back(std::move(v));
    }
    const std::uint32_t actions = operatorActions(snap);
    ss.rearmAllowed = (actions & kActionRearm) != 0;
    ss.releaseAllowed = (actions & kActionReleaseStop) != 0;
    ss.rearmHint =
        !stopped                    ? std::string()
        : snap.emergencyStopPressed ? std::string("1. Make the workspace safe. 2. Release emergency stop. 3. Re-arm.")
        : cause ? std::string("Still present: ") + toString(cause->kind) + ": " + faultRemedyText(cause->kind) + "."
                : std::string("The causes are gone: re-arm to return to Ready.");
}

} // namespace

void fillViewState(const ControlSnapshot& snapshot, ConsoleViewState& state)
{
    fillViewState(operatorStateOf(snapshot, OperatorLimits{}), state);
}

void fillViewState(const OperatorState& snap, ConsoleViewState& st)
{
    const ControlSample& s = snap.sample;
    const bool engaged = isEngaged(snap.state);
    const bool clutchHeld = snap.teleopMode == TeleopMode::Clutch;

    SlaveViewState& sl = st.slave;
    sl.mu = Vec3(s.slaveMu[0], s.slaveMu[1], s.slaveMu[2]);
    if (s.slavePlateDistance > 0) sl.plateDistance = s.slavePlateDistance;
    sl.legLength = s.legLength;
    // The legs the slave IK found outside their stroke (not all four: the core says which).
    sl.legLimitMask = (snap.clamps & kClampLegStroke) ? snap.legLimitMask : 0;
    sl.needleDepth = s.needleDepth;
    sl.targetSet = snap.targetSet;
    if (snap.targetSet) sl.target = Vec3(snap.target[0], snap.target[1], snap.target[2]);

    MasterViewState& m = st.master;
    m.mu = Vec3(s.masterMu[0], s.masterMu[1], s.masterMu[2]);
    m.phi = s.masterJoint;
    m.handlePosition = s.handlePosition;
    m.state = !engaged || clutchHeld              ? MasterHandleState::Free
              : (snap.clamps & kLimitClamps) != 0 ? MasterHandleState::AtLimit
                                                  : MasterHandleState::Held;
    m.encoderInconsistent = false;
    for (std::size_t i = 0; i < snap.faultCount && i < snap.faults.size(); ++i)
        if (snap.faults[i].kind == FaultKind::EncoderInconsistency) m.encoderInconsistent = true;

    fillProcedure(snap, st.procedure);

    StatusViewState& ss = st.status;
    ss.state = displayStateOf(snap.state, clutchHeld);
    ss.emergencyStopActive = snap.state == SafetyState::EmergencyStop;
    fillFaults(snap, ss);
    LoopView& l = ss.loop;
    l.periodErrorMedian = snap.loop.periodError.p50;
    l.periodErrorP99 = snap.loop.periodError.p99;
    l.periodErrorMax = snap.loop.periodError.max;
    l.computeTimeP99 = snap.loop.computeTime.p99;
    l.deadlineMisses = snap.loop.deadlineMisses;
    l.samplesDropped = snap.samplesDropped;
    ss.nodes = snap.nodes;
    if (snap.rig.busCount > 0) { // a backend without bus counters leaves the buses to the caller
        ss.buses.resize(std::min<std::size_t>(snap.rig.busCount, snap.rig.buses.size()));
        for (std::size_t i = 0; i < ss.buses.size(); ++i) {
            const BusDiagnostics& b = snap.rig.buses[i];
            BusView& v = ss.buses[i];
            v.name = b.name;
            v.load = b.load;
            v.busOff = b.state == static_cast<std::uint8_t>(can::BusState::BusOff);
            v.errorFrames = static_cast<std::uint32_t>(b.errorFrames);
        }
    }
    st.forceLimit = snap.forceLimit > 0 ? snap.forceLimit : st.forceLimit;
    fillGuidanceView(snap, st.guidance);
}

ConsoleController::ConsoleController(ControlLoop& loop, QObject* parent) : QObject(parent), loop_(loop)
{
    connect(&timer_, &QTimer::timeout, this, &ConsoleController::poll);
}

void ConsoleController::attach(MainWindow* window)
{
    window_ = window;
    connect(window, &MainWindow::engageRequested, this, &ConsoleController::engage);
    connect(window, &MainWindow::clutchRequested, this, &ConsoleController::clutch);
    connect(window, &MainWindow::lockOrientationRequested, this, &ConsoleController::lockOrientation);
    connect(window, &MainWindow::nextStepRequested, this, &ConsoleController::nextStep);
    connect(window, &MainWindow::retractRequested, this, &ConsoleController::retract);
    connect(window, &MainWindow::setTargetRequested, this, &ConsoleController::setTarget);
    connect(window, &MainWindow::emergencyStopRequested, this, &ConsoleController::emergencyStop);
    connect(window, &MainWindow::rearmRequested, this, &ConsoleController::rearm);
    connect(window, &MainWindow::releaseStopRequested, this, &ConsoleController::releaseEmergencyStop);
}

void ConsoleController::start(int intervalMs)
{
    rateClock_.start();
    rateCycles_ = loop_.snapshot().loop.cycles;
    timer_.start(intervalMs);
}

void ConsoleController::stop()
{
    timer_.stop();
}

void ConsoleController::takeEvent(const SessionEvent& e)
{
    ++eventsDrained_;
    if (recording_) recording_->observeEvent(e);
    // The Reason line follows whatever changed the rig's state or mode last (clutch and stop included).
    const std::string reason = e.reason;
    if (e.kind == SessionEventKind::StateTransition || (e.kind == SessionEventKind::Fault && e.from != e.to) ||
        (e.kind == SessionEventKind::OperatorAction &&
         (reason.rfind("clutch", 0) == 0 || reason.rfind("emergency stop", 0) == 0)))
        lastReason_ = reason;
    if (e.kind == SessionEventKind::OperatorAction) lastOperatorMessage_ = e.reason;
    if (e.kind == SessionEventKind::ProcedureStep || e.kind == SessionEventKind::OperatorAction) toNotice_.push_back(e);
    if (window_) window_->addEvent(e);
}

void ConsoleController::readEvent(const SessionEvent& e)
{
    if (e.kind == SessionEventKind::ProcedureStep && e.from != e.to) {
        const auto from = static_cast<ProcedureStep>(e.from);
        const std::string text = e.reason;
        const auto colon = text.rfind(": ");
        const ProcedureTrigger t =
            colon == std::string::npos ? ProcedureTrigger::Count : procedureTriggerNamed(text.substr(colon + 2));
        if (stepCompletedBy(from, t, op_.sample.needleDepth, op_.procedureLimits))
            completed_ |= 1u << static_cast<unsigned>(from);
        if (static_cast<ProcedureStep>(e.to) == ProcedureStep::SetTargetAndEntry) {
            completed_ = 0; // a new plan
            ++epoch_;
        }
    }
    std::string notice = noticeFor(e, op_);
    if (!notice.empty())
        setNotice(std::move(notice),
                  e.kind == SessionEventKind::OperatorAction && std::string(e.reason).rfind("emergency stop", 0) == 0);
}

void ConsoleController::poll()
{
    // Samples first (the plot), then events (marks on it), then the snapshot: it is then at least
    // as new as every event drained, so a notice reads the state its event left behind (the
    // target just set, the step just entered).
    for (;;) {
        const std::size_t n = popSamples();
        if (n == 0) break;
        samplesDrained_ += n;
        if (window_) window_->appendSamples(sampleBuffer_.data(), n);
    }
    toNotice_.clear();
    drainEvents();
    snapshot_ = loop_.snapshot();
    if (recording_) recording_->observe(snapshot_);
    op_ = operatorStateOf(snapshot_, limits_);
    for (const SessionEvent& e : toNotice_)
        readEvent(e);
    ageNotice();

    // The measured loop rate over about a second.
    if (rateClock_.isValid() && rateClock_.elapsed() >= 1000) {
        const double dt = static_cast<double>(rateClock_.nsecsElapsed()) * 1e-9;
        rateHz_ = static_cast<double>(snapshot_.loop.cycles - rateCycles_) / dt;
        rateCycles_ = snapshot_.loop.cycles;
        rateClock_.restart();
    }
    fillViewState(op_, view_);
    view_.procedure.notice = notice_;
    view_.status.notice = notice_;
    view_.status.quitWarning = quitWarning(op_);
    view_.procedure.completedSteps = completed_;
    view_.slave.trajectoryEpoch = epoch_;
    view_.status.stateReason = lastReason_;
    view_.status.loop.rateHz = rateHz_;
    if (recording_) recording_->fillStatus(view_.status);
    if (window_) window_->setViewState(view_);
    emit polled();
}

std::size_t ConsoleController::popSamples()
{
    if (recording_) return recording_->displaySamples().pop(sampleBuffer_);
    return loop_.samples().popBatch(sampleBuffer_.data(), sampleBuffer_.size());
}

void ConsoleController::drainEvents()
{
    if (recording_) {
        std::array<SessionEvent, 16> events;
        for (std::size_t n = 0; (n = recording_->displayEvents().pop(events)) > 0;)
            for (std::size_t i = 0; i < n; ++i)
                takeEvent(events[i]);
        return;
    }
    SessionEvent e;
    while (loop_.events().pop(e))
        takeEvent(e);
}

void ConsoleController::send(const OperatorCommand& command)
{
    if (!loop_.sendCommand(command)) ++refused_;
}

void ConsoleController::send(OperatorAction action, std::uint8_t arg, std::array<double, 3> value)
{
    send(OperatorCommand{action, arg, value});
}

void ConsoleController::engage(bool on)
{
    send(on ? OperatorAction::Engage : OperatorAction::Disengage);
}

void ConsoleController::clutch(bool held)
{
    send(held ? OperatorAction::ClutchPress : OperatorAction::ClutchRelease);
}

void ConsoleController::lockOrientation(bool lock)
{
    send(lock ? OperatorAction::SelectInsert : OperatorAction::SelectSteer);
}

void ConsoleController::nextStep()
{
    // The trigger for the step the operator sees (the latest snapshot).
    const ProcedureTrigger t = nextStepTrigger(loop_.snapshot().step);
    if (t != ProcedureTrigger::Count) send(OperatorAction::Procedure, static_cast<std::uint8_t>(t));
}

void ConsoleController::retract()
{
    // Already in the procedure's Retract step (the target reached): only the robot's mode changes.
    if (loop_.snapshot().step != ProcedureStep::Retract)
        send(OperatorAction::Procedure, static_cast<std::uint8_t>(ProcedureTrigger::StartRetract));
    send(OperatorAction::SelectRetract);
}

void ConsoleController::setTarget(double x, double y, double z)
{
    send(OperatorAction::SetTarget, 0, {x, y, z});
    send(OperatorAction::Procedure, static_cast<std::uint8_t>(ProcedureTrigger::PlanConfirmed));
}

void ConsoleController::emergencyStop()
{
    send(OperatorAction::EmergencyStop);
}

void ConsoleController::releaseEmergencyStop()
{
    send(OperatorAction::EmergencyStopRelease);
}

void ConsoleController::rearm()
{
    send(OperatorAction::Rearm);
}

void ConsoleController::setNotice(std::string text, bool followsState)
{
    notice_ = std::move(text);
    noticeFollowsState_ = followsState;
    noticeAge_ = 0;
}

void ConsoleController::ageNotice()
{
    // A notice belongs to the state and step the loop is in a few polls after it came (its event
    // may be older than the snapshot); it goes when they change.
    if (notice_.empty()) return;
    if (noticeAge_ < 3) {
        if (++noticeAge_ == 3) {
            noticeState_ = snapshot_.state;
            noticeStep_ = snapshot_.step;
        }
        return;
    }
    if (snapshot_.step != noticeStep_ || (noticeFollowsState_ && snapshot_.state != noticeState_)) notice_.clear();
}

} // namespace ns::ui
