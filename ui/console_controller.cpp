#include "ui/console_controller.hpp"

#include "core/kinematics/rotations.hpp"
#include "ui/main_window.hpp"
#include "ui/session_recording.hpp"

#include <algorithm>
#include <cstdio>

namespace ns::ui {

ProcedureTrigger nextStepTrigger(ProcedureStep step)
{
    switch (step) {
    case ProcedureStep::SetTargetAndEntry: return ProcedureTrigger::PlanConfirmed;
    case ProcedureStep::Align: return ProcedureTrigger::AlignmentReached;
    case ProcedureStep::Insert: return ProcedureTrigger::Pause;
    case ProcedureStep::Check: return ProcedureTrigger::Correct;
    case ProcedureStep::Steer: return ProcedureTrigger::AlignmentReached;
    case ProcedureStep::Retract: return ProcedureTrigger::Retracted;
    case ProcedureStep::Done: return ProcedureTrigger::Restart;
    case ProcedureStep::Count: break;
    }
    return ProcedureTrigger::Count;
}

namespace {

/// Clamps that mean a workspace or stroke limit (the rate limits only slow the slave down).
constexpr std::uint16_t kLimitClamps = kClampTilt | kClampRoll | kClampStroke | kClampLegStroke | kClampIkFailed;

bool engagedState(SafetyState s)
{
    return s == SafetyState::Align || s == SafetyState::Insert || s == SafetyState::Steer || s == SafetyState::Retract;
}

std::string faultRemedy(FaultKind k)
{
    switch (k) {
    case FaultKind::HeartbeatLost:
    case FaultKind::PdoStale: return "check the node's power and CAN cable, then re-arm";
    case FaultKind::DriveFault:
    case FaultKind::Emcy: return "read the drive's error code, reset the drive faults, then re-arm";
    case FaultKind::BusOff: return "check the bus termination and wiring, then re-arm";
    case FaultKind::EncoderInconsistency:
    case FaultKind::FkNotConverged:
    case FaultKind::FkBranchMismatch: return "check the master's encoders; home the master, then re-arm";
    case FaultKind::ForceLimit: return "reduce the needle force (retract a little), then re-arm";
    case FaultKind::ForceSensorOverload:
    case FaultKind::ForceSensorFault:
    case FaultKind::ForceSensorStale: return "check the force sensor and its cable, tare, then re-arm";
    case FaultKind::LoopOverrun:
    case FaultKind::LoopWatchdog:
        return "the control loop ran late (machine overloaded?): close other programs, then re-arm";
    default: return "remove the cause, then re-arm";
    }
}

} // namespace

void fillViewState(const ControlSnapshot& snap, ConsoleViewState& st)
{
    const ControlSample& s = snap.sample;
    const bool engaged = engagedState(snap.state);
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

    ProcedureViewState& p = st.procedure;
    p.current = snap.step;
    p.insertionPass = snap.corrections;
    const StepInfo info = stepInfo(snap.step);
    p.instruction = info.instruction;
    char text[200];
    const ProcedureMeasurements& pm = snap.measurements;
    switch (info.measurement) {
    case EndingMeasurement::AlignmentError:
        std::snprintf(text, sizeof text, "Alignment error %.2f deg; tip %.1f mm from the target",
                      rad2deg(pm.alignmentError), pm.tipToTarget * 1e3);
        break;
    case EndingMeasurement::TipToTarget:
    case EndingMeasurement::Depth:
        std::snprintf(text, sizeof text, "Depth %.1f mm, %.1f mm to the target's depth; tip %.1f mm from the target",
                      pm.depth * 1e3, pm.depthToTarget * 1e3, pm.tipToTarget * 1e3);
        break;
    default:
        if (snap.targetSet)
            std::snprintf(text, sizeof text, "Target at (%.1f, %.1f, %.1f) mm", snap.target[0] * 1e3,
                          snap.target[1] * 1e3, snap.target[2] * 1e3);
        else
            std::snprintf(text, sizeof text, "No target set");
        break;
    }
    p.measurement = text;
    p.engaged = engaged;
    p.clutchActive = clutchHeld;
    p.orientationLocked = snap.state == SafetyState::Insert;
    if (snap.targetSet) p.target = sl.target;
    std::uint32_t a = 0;
    const bool stopped = snap.state == SafetyState::Fault || snap.state == SafetyState::EmergencyStop;
    if (!stopped) {
        if (snap.state == SafetyState::Ready || engaged) a |= kActionEngage;
        if (engaged) a |= kActionClutch;
        if (snap.state == SafetyState::Insert || snap.state == SafetyState::Steer) a |= kActionLockOrientation;
        if (snap.state == SafetyState::Insert || snap.state == SafetyState::Steer) a |= kActionRetract;
        if (nextStepTrigger(snap.step) != ProcedureTrigger::Count) a |= kActionNextStep;
        if (snap.step == ProcedureStep::SetTargetAndEntry || snap.step == ProcedureStep::Done) a |= kActionSetTarget;
    }
    p.enabledActions = a;

    StatusViewState& ss = st.status;
    ss.state = displayStateOf(snap.state, clutchHeld);
    ss.emergencyStopActive = snap.state == SafetyState::EmergencyStop;
    ss.faults.clear();
    bool causePresent = false;
    for (std::size_t i = 0; i < snap.faultCount && i < snap.faults.size(); ++i) {
        const ActiveFault& f = snap.faults[i];
        FaultView v;
        v.name = toString(f.kind);
        if (f.node != RigNode::Count) v.name += std::string(" (") + toString(f.node) + ")";
        std::snprintf(text, sizeof text, "value %.4g, threshold %.4g, seen in %u cycles", f.value, f.threshold,
                      static_cast<unsigned>(f.occurrences));
        v.reason = text;
        v.remedy = faultRemedy(f.kind);
        v.time = f.detectedAt;
        v.active = f.causePresent;
        v.latched = true;
        causePresent = causePresent || f.causePresent;
        ss.faults.push_back(std::move(v));
    }
    ss.rearmAllowed = stopped && !causePresent;
    ss.rearmHint = !stopped       ? std::string()
                   : causePresent ? std::string("A fault's cause is still present: remove it before re-arming.")
                   : ss.emergencyStopActive
                       ? std::string("Release the emergency stop, make the workspace safe, then re-arm.")
                       : std::string("The causes are gone: re-arm to return to Ready.");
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
            v.busOff = b.state == 3; // can::BusState::BusOff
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
    if (e.kind == SessionEventKind::StateTransition) lastReason_ = e.reason;
    if (e.kind == SessionEventKind::OperatorAction) lastOperatorMessage_ = e.reason;
    if (window_) window_->addEvent(e);
}

void ConsoleController::poll()
{
    snapshot_ = loop_.snapshot();
    if (recording_) recording_->observe(snapshot_);
    // Samples first (the plot), then events (marks on it).
    for (;;) {
        const std::size_t n = popSamples();
        if (n == 0) break;
        samplesDrained_ += n;
        if (window_) window_->appendSamples(sampleBuffer_.data(), n);
    }
    drainEvents();
    if (rearmPending_ && snapshot_.loop.cycles > releaseCycle_ + 2) {
        rearmPending_ = false;
        send(OperatorAction::Rearm);
    }

    // The measured loop rate over about a second.
    if (rateClock_.isValid() && rateClock_.elapsed() >= 1000) {
        const double dt = static_cast<double>(rateClock_.nsecsElapsed()) * 1e-9;
        rateHz_ = static_cast<double>(snapshot_.loop.cycles - rateCycles_) / dt;
        rateCycles_ = snapshot_.loop.cycles;
        rateClock_.restart();
    }
    if (snapshot_.step != lastStep_) {
        completed_ |= 1u << static_cast<unsigned>(lastStep_);
        if (snapshot_.step == ProcedureStep::SetTargetAndEntry) {
            completed_ = 0; // a new plan
            ++epoch_;
        }
        lastStep_ = snapshot_.step;
    }
    fillViewState(snapshot_, view_);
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

void ConsoleController::rearm()
{
    // The supervisor sees the release at its next step: a Rearm in the same cycle would be refused
    // ("the emergency stop is still pressed"), so it goes out once the loop has stepped past it.
    send(OperatorAction::EmergencyStopRelease);
    rearmPending_ = true;
    releaseCycle_ = loop_.snapshot().loop.cycles;
}

} // namespace ns::ui
