#include "core/control/control_cycle.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <span>

namespace ns {

const char* toString(OperatorAction a)
{
    switch (a) {
    case OperatorAction::Engage: return "engage";
    case OperatorAction::Disengage: return "disengage";
    case OperatorAction::SelectAlign: return "select-align";
    case OperatorAction::SelectInsert: return "select-insert";
    case OperatorAction::SelectSteer: return "select-steer";
    case OperatorAction::SelectRetract: return "select-retract";
    case OperatorAction::ClutchPress: return "clutch-press";
    case OperatorAction::ClutchRelease: return "clutch-release";
    case OperatorAction::EmergencyStop: return "emergency-stop";
    case OperatorAction::EmergencyStopRelease: return "emergency-stop-release";
    case OperatorAction::Rearm: return "rearm";
    case OperatorAction::ResetDriveFaults: return "reset-drive-faults";
    case OperatorAction::Tare: return "tare";
    case OperatorAction::SetTarget: return "set-target";
    case OperatorAction::Procedure: return "procedure";
    case OperatorAction::ForceControlOn: return "force-control-on";
    case OperatorAction::ForceControlOff: return "force-control-off";
    case OperatorAction::SetStructure: return "set-structure";
    case OperatorAction::ClearStructure: return "clear-structure";
    case OperatorAction::Count: break;
    }
    return "unknown";
}

OperatorCommand setStructureCommand(const Vec3& from, const Vec3& to, double radius)
{
    OperatorCommand c;
    c.action = OperatorAction::SetStructure;
    c.value = {from.x(), from.y(), from.z(), to.x(), to.y(), to.z(), radius};
    return c;
}

namespace {

SafetyTrigger triggerFor(OperatorAction a)
{
    switch (a) {
    case OperatorAction::SelectAlign: return SafetyTrigger::SelectAlign;
    case OperatorAction::SelectInsert: return SafetyTrigger::SelectInsert;
    case OperatorAction::SelectSteer: return SafetyTrigger::SelectSteer;
    case OperatorAction::SelectRetract: return SafetyTrigger::SelectRetract;
    default: return SafetyTrigger::Count;
    }
}

/// The supervisor's configuration with the needle hold's distance from the procedure's keys.
SafetyConfig supervisorConfig(const ControlConfig& c)
{
    SafetyConfig s = c.safety;
    s.breachHold = c.procedure.steps.breachHold;
    return s;
}

TeleopMode teleopModeFor(SafetyState s)
{
    switch (s) {
    case SafetyState::Align: return TeleopMode::Align;
    case SafetyState::Insert: return TeleopMode::Insert;
    case SafetyState::Steer: return TeleopMode::Steer;
    case SafetyState::Retract: return TeleopMode::Retract;
    default: return TeleopMode::Disengaged;
    }
}

// ---------------------------------------------------------------------------------------------
// Operator actions (handle())

/// The parts of the cycle an operator action acts on, by reference, and the text buffer of its
/// event (handle() builds it on its stack).
struct ActionTarget {
    Supervisor& supervisor;
    Teleoperation& teleop;
    MasterHaptics& haptics;
    ForceControlledInsertion& forceControl;
    EncoderProbe& probe;
    const MeasuredPose& pose;
    TeleopInput input;
    double needleDepth;
    const ControlCycleConfig& config;
    double time;
    std::span<char> text;
};

/// What handle() records of an action: an OperatorAction event {from, to, reason, value} when
/// text is set.
struct ActionNote {
    const char* text = nullptr;
    std::uint8_t from = 0, to = 0;
    double value = 0;
};

ActionNote refusedBySupervisor(ActionTarget& cx, OperatorAction action, const RequestResult& r)
{
    std::snprintf(cx.text.data(), cx.text.size(), "%s refused in %s: %s", toString(action),
                  toString(cx.supervisor.state()), toString(r.refusal));
    return {cx.text.data()};
}

/// Engage from Ready: into insert with the needle in (orientation locked), else into align; the
/// master must be aligned with the slave.
ActionNote engage(ActionTarget& cx)
{
    if (cx.supervisor.state() != SafetyState::Ready) {
        std::snprintf(cx.text.data(), cx.text.size(), "engage refused: the rig is %s, not ready",
                      toString(cx.supervisor.state()));
        return {cx.text.data()};
    }
    const bool inserted = cx.needleDepth > cx.config.control.safety.retractedDepth;
    const EngageResult r =
        cx.teleop.engage(inserted ? TeleopMode::Insert : TeleopMode::Align, cx.input, cx.pose.slave, cx.needleDepth);
    if (!r.accepted) {
        std::snprintf(cx.text.data(), cx.text.size(),
                      "engage refused: %s (master %.1f deg from the slave, tolerance %.1f deg)", toString(r.refusal),
                      rad2deg(r.alignmentError), rad2deg(cx.config.control.teleop.engageTolerance));
        return {cx.text.data(), 0, 0, r.alignmentError};
    }
    const RequestResult s = cx.supervisor.request(SafetyTrigger::Engage, cx.time);
    if (!s.accepted) {
        cx.teleop.disengage();
        return refusedBySupervisor(cx, OperatorAction::Engage, s);
    }
    if (s.state == SafetyState::Insert) cx.haptics.captureHold(cx.pose.phi);
    // The needle out: the encoders' torque-against-motion check runs in the first cycles of align.
    if (s.state == SafetyState::Align) cx.probe.start();
    return {"engaged", 0, 0, r.alignmentError};
}

ActionNote disengage(ActionTarget& cx)
{
    const RequestResult s = cx.supervisor.request(SafetyTrigger::Disengage, cx.time);
    if (!s.accepted) return refusedBySupervisor(cx, OperatorAction::Disengage, s);
    cx.teleop.disengage();
    cx.forceControl.stop();
    return {};
}

/// Align, insert, steer or retract: the supervisor's transition, then teleoperation re-indexed in
/// the new mode (the master held in insert; force control only there).
ActionNote selectMode(ActionTarget& cx, OperatorAction action)
{
    const RequestResult s = cx.supervisor.request(triggerFor(action), cx.time);
    if (!s.accepted) return refusedBySupervisor(cx, action, s);
    cx.teleop.setMode(teleopModeFor(s.state), cx.input);
    if (s.state == SafetyState::Insert) cx.haptics.captureHold(cx.pose.phi);
    if (s.state != SafetyState::Insert) cx.forceControl.stop();
    return {};
}

ActionNote emergencyStop(ActionTarget& cx)
{
    cx.supervisor.request(SafetyTrigger::EmergencyStop, cx.time);
    cx.teleop.disengage();
    cx.forceControl.stop();
    return {"emergency stop pressed"};
}

ActionNote rearm(ActionTarget& cx)
{
    const RequestResult s = cx.supervisor.request(SafetyTrigger::Rearm, cx.time);
    return s.accepted ? ActionNote{} : refusedBySupervisor(cx, OperatorAction::Rearm, s);
}

ActionNote setTarget(Procedure& procedure, const OperatorCommand& command, std::span<char> text)
{
    const Vec3 t(command.value[0], command.value[1], command.value[2]);
    const bool ok = procedure.setTarget(t);
    std::snprintf(text.data(), text.size(), "target %s at (%.1f, %.1f, %.1f) mm", ok ? "set" : "refused", t.x() * 1e3,
                  t.y() * 1e3, t.z() * 1e3);
    return {text.data(), 0, static_cast<std::uint8_t>(ok ? 1 : 0)};
}

ActionNote forceControlOn(ActionTarget& cx)
{
    if (cx.supervisor.state() != SafetyState::Insert) return {"force-controlled insertion needs insert mode"};
    cx.forceControl.start(cx.needleDepth);
    return {"force-controlled insertion on", 0, 1};
}

// ---------------------------------------------------------------------------------------------
// The cycle (step())

std::array<double, 4> legArray(const Vec4& legs)
{
    return {legs[0], legs[1], legs[2], legs[3]};
}

ForcePathInput forcePathInput(const RigState& state, double handlePosition)
{
    ForcePathInput fin;
    fin.needleForce = state.needleForce;
    fin.handlePosition = handlePosition;
    fin.sensorValid = !state.forceOverload && !state.forceSensorFault && std::isfinite(state.needleForce);
    return fin;
}

/// The supervisor's inputs measured this cycle: the rig, the tared force, the master's FK and the
/// slave's tracking of the last command (the loop's and the operator's reports are the caller's).
SafetyInputs measuredSafetyInputs(const RigState& state, double time, double period, const ForcePathOutput& force,
                                  const MasterForwardResult& fk, const std::array<double, 4>& lastLegTargets,
                                  double lastDepthTarget)
{
    SafetyInputs sin;
    sin.period = period;
    sin.rig = state;
    sin.time = time; // fault events on the session clock, like the operator's requests and the samples
    sin.needleForce = force.needleForceTared;
    sin.fkEvaluated = true;
    sin.fkStatus = fk.status;
    sin.fkResidual = fk.residual;
    for (int i = 0; i < 4; ++i)
        sin.legTrackingError[i] = std::abs(lastLegTargets[i] - state.legLength[i]);
    sin.needleTrackingError = std::abs(lastDepthTarget - state.needleDepth);
    return sin;
}

/// The master's haptic mode: hold (a safety reaction, or engaged in insert), a wall where the
/// slave's workspace clamped the motion, or free.
MasterHapticsInput hapticsInput(const MeasuredPose& pose, double orientationScale, bool reactionHold, bool engaged,
                                SafetyState state, const TeleopOutput& teleop)
{
    MasterHapticsInput hin;
    hin.phi = pose.phi;
    hin.mu = pose.master.mu;
    hin.fkValid = pose.master.status == MasterFkStatus::Converged;
    hin.orientationScale = orientationScale;
    if (reactionHold) {
        hin.mode = HapticsMode::Hold;
    } else if (engaged && state == SafetyState::Insert) {
        hin.mode = HapticsMode::Hold;
    } else if (engaged && (teleop.tiltExcess > 0 || teleop.rollExcess != 0)) {
        hin.mode = HapticsMode::Wall;
        hin.tiltExcess = teleop.tiltExcess;
        hin.tiltRestoreAxis = teleop.tiltRestoreAxis;
        hin.rollExcess = teleop.rollExcess;
        hin.rollAxis = teleop.rollAxis;
    }
    return hin;
}

/// The master joints the supervisor holds at (captured at detection).
Vec4 heldMasterJoints(const SafetyOutputs& out)
{
    return Vec4(out.holdMasterJoints[0], out.holdMasterJoints[1], out.holdMasterJoints[2], out.holdMasterJoints[3]);
}

/// The command before the supervisor's reactions.
void composeCommand(RigCommand& command, const ControlCycleConfig& config, const MasterHapticsOutput& hout,
                    const ForcePathOutput& force, const std::array<double, 4>& legTargets, double depthTarget)
{
    command = RigCommand{};
    for (int m = 0; m < 4; ++m) {
        command.masterJointTorque[m] = config.master.chains[m].encoderDirection * hout.torque[m];
    }
    // The force path's command resists motion toward +handle (the insertion direction); the
    // drive's convention is positive toward increasing handle position.
    command.handleForce = -force.handleForce;
    command.legTarget = legTargets;
    command.needleDepthTarget = std::clamp(depthTarget, 0.0, config.slave.needleStroke);
}

/// The procedure's step conditions from the measured slave pose and needle depth (m).
void updateProcedure(Procedure& procedure, const SlavePose& slave, double needleDepth, double time)
{
    ProcedureMeasurements pm{};
    if (procedure.plan().set) pm = measureProcedure(slave, needleDepth, procedure.plan().target);
    pm.depth = needleDepth;
    procedure.update(pm, time);
}

void describePuncture(const PunctureEvent& p, std::span<char> text)
{
    std::snprintf(text.data(), text.size(), "puncture: peak %.2f N at %.1f mm, tip now in %s", p.peakForce,
                  p.peakDepth * 1e3, p.layer.name.data());
}

/// The measured and commanded values of the sample (its modes and flags are the caller's).
void writeSample(ControlSample& s, double time, const MeasuredPose& pose, const RigState& state,
                 const RigCommand& command, const ForcePathOutput& force)
{
    s.time = time;
    writePose(pose, s);
    s.handlePosition = state.handlePosition;
    s.legLength = state.legLength;
    s.legTarget = command.legTarget;
    s.needleDepth = state.needleDepth;
    s.needleDepthTarget = command.needleDepthTarget;
    s.forceRaw = state.needleForce;
    s.forceFiltered = force.needleForceFiltered;
    s.handleForceCommand = command.handleForce;
    s.masterTorqueCommand = command.masterJointTorque;
}

} // namespace

ControlCycle::ControlCycle(const ControlCycleConfig& config)
    : config_(config), period_(config.control.loop.period()), teleop_(config.control.teleop, config.slave, period_),
      forcePath_(config.control.force.path, period_), haptics_(config.control.haptics, config.master, period_),
      supervisor_(supervisorConfig(config.control)), procedure_(config.control.procedure.steps),
      puncture_(config.control.procedure.puncture, period_, config.phantom),
      forceControl_(config.control.procedure.insertion, period_),
      breach_(planning::breachConfigOf(config.control.procedure.steps)),
      masterConstants_(MasterConstants::from(config.master)), frozenEncoder_(config.control.safety.frozenEncoderLimit),
      encoderProbe_(config.control.safety.encoderProbe, period_)
{
    tracker_.masterOptions.residualFaultThreshold = config.control.safety.residualLimit;
    sample_.mode = SafetyState::Off;
}

void ControlCycle::powerOn(double time)
{
    supervisor_.request(SafetyTrigger::PowerOn, time);
    takeSupervisorEvents(supervisor_.update(SafetyInputs{}));
}

void ControlCycle::bootComplete(double time, bool ok)
{
    // Absolute encoders on every axis: a configured rig needs no homing (core/safety/README.md).
    supervisor_.request(ok ? SafetyTrigger::BootComplete : SafetyTrigger::BootFailed, time);
}

void ControlCycle::pushEvent(double time, SessionEventKind kind, std::uint8_t from, std::uint8_t to, const char* reason,
                             double v0, double v1)
{
    if (eventCount_ == events_.size()) {
        ++eventsDropped_;
        return;
    }
    SessionEvent& e = events_[eventCount_++];
    e = SessionEvent{};
    e.time = time;
    e.kind = kind;
    e.from = from;
    e.to = to;
    e.value = {v0, v1};
    e.setReason(reason);
}

TeleopInput ControlCycle::teleopInput() const
{
    TeleopInput in;
    in.masterMu = pose_.master.mu;
    in.masterValid = pose_.master.status == MasterFkStatus::Converged;
    in.handlePosition = handle_;
    in.clutch = clutch_;
    return in;
}

void ControlCycle::handle(const OperatorCommand& command, double time)
{
    char text[120];
    ActionTarget cx{supervisor_,   teleop_,      haptics_, forceControl_, encoderProbe_, pose_,
                    teleopInput(), needleDepth_, config_,  time,          text};
    ActionNote note;
    switch (command.action) {
    case OperatorAction::Engage: note = engage(cx); break;
    case OperatorAction::Disengage: note = disengage(cx); break;
    case OperatorAction::SelectAlign:
    case OperatorAction::SelectInsert:
    case OperatorAction::SelectSteer:
    case OperatorAction::SelectRetract: note = selectMode(cx, command.action); break;
    case OperatorAction::ClutchPress:
        clutch_ = true;
        note = {"clutch pressed: slave holds, master free", 0, 1};
        break;
    case OperatorAction::ClutchRelease:
        clutch_ = false;
        note = {"clutch released: re-indexed", 1, 0};
        break;
    case OperatorAction::EmergencyStop:
        emergencyPressed_ = true;
        note = emergencyStop(cx);
        break;
    case OperatorAction::EmergencyStopRelease:
        emergencyPressed_ = false;
        note = {"emergency stop released (re-arm to continue)"};
        break;
    case OperatorAction::Rearm: note = rearm(cx); break;
    case OperatorAction::ResetDriveFaults: supervisor_.request(SafetyTrigger::ResetDriveFaults, time); break;
    case OperatorAction::Tare:
        forcePath_.requestTare();
        note = {"force sensor tare"};
        break;
    case OperatorAction::SetTarget: note = setTarget(procedure_, command, text); break;
    case OperatorAction::Procedure:
        if (command.arg < static_cast<std::uint8_t>(ProcedureTrigger::Count)) {
            procedure_.request(static_cast<ProcedureTrigger>(command.arg), time);
        }
        break;
    case OperatorAction::ForceControlOn: note = forceControlOn(cx); break;
    case OperatorAction::ForceControlOff:
        forceControl_.stop();
        note = {"force-controlled insertion off", 1, 0};
        break;
    case OperatorAction::SetStructure: setStructure(command, time); break;
    case OperatorAction::ClearStructure:
        breach_.clearStructure();
        note = {"critical structure cleared"};
        break;
    case OperatorAction::Count: break;
    }
    if (note.text) pushEvent(time, SessionEventKind::OperatorAction, note.from, note.to, note.text, note.value);
}

void ControlCycle::setStructure(const OperatorCommand& command, double time)
{
    const auto& v = command.value;
    const Vec3 from(v[0], v[1], v[2]), to(v[3], v[4], v[5]);
    const double radius = v[6];
    char text[120];
    if (!from.allFinite() || !to.allFinite() || !std::isfinite(radius) || radius <= 0) {
        pushEvent(time, SessionEventKind::OperatorAction, 0, 0,
                  "critical structure refused: not finite or radius <= 0");
        return;
    }
    breach_.setStructure(from, to, radius);
    std::snprintf(text, sizeof text,
                  "critical structure set: (%.1f, %.1f, %.1f) -> (%.1f, %.1f, %.1f) mm, radius %.2f mm", from.x() * 1e3,
                  from.y() * 1e3, from.z() * 1e3, to.x() * 1e3, to.y() * 1e3, to.z() * 1e3, radius * 1e3);
    pushEvent(time, SessionEventKind::OperatorAction, 0, 1, text, radius);
}

/// The needle's shaft (the RCM, where it enters, to the measured tip) against the critical
/// structure: the distance to its wall (m; NaN without a structure), and a note when a warning begins.
double ControlCycle::updateBreach(double time)
{
    if (!breach_.hasStructure()) return std::numeric_limits<double>::quiet_NaN();
    const std::uint32_t warnings = breach_.warnings();
    breach_.updateShaft(Vec3::Zero(), pose_.tip);
    if (breach_.warnings() != warnings) {
        char text[120];
        std::snprintf(text, sizeof text,
                      "breach warning: needle %.2f mm from the critical structure (warning at %.2f mm)",
                      breach_.distance() * 1e3, breach_.config().warning * 1e3);
        pushEvent(time, SessionEventKind::Note, 0, 1, text, breach_.distance(), breach_.config().warning);
    }
    return breach_.distance();
}

/// The supervisor's needle hold: force-controlled insertion stops; once re-armed the monitor's
/// latched level is released too.
void ControlCycle::followNeedleHold(const NeedleHoldStatus& hold)
{
    if (hold.latched && forceControl_.active()) forceControl_.stop();
    if (!hold.latched && breach_.level() == planning::BreachLevel::Hold) breach_.rearm();
    // A hold while steering locked the orientation (the supervisor went to insert): teleoperation follows.
    if (hold.latched && supervisor_.state() == SafetyState::Insert && teleop_.mode() == TeleopMode::Steer) {
        teleop_.setMode(TeleopMode::Insert, teleopInput());
        haptics_.captureHold(pose_.phi);
    }
}

void ControlCycle::syncTeleopWithSupervisor(double time)
{
    const SafetyState s = supervisor_.state();
    if (!isEngaged(s) && teleop_.mode() != TeleopMode::Disengaged) {
        teleop_.disengage();
        forceControl_.stop();
    }
    // Asked once the supervisor has seen the needle out (its depth is the last update's): asked on
    // this cycle's fresh depth it was refused "not allowed in this state" one cycle before it was
    // accepted, and that refusal reached the operator's Notice at every retraction.
    if (s == SafetyState::Retract && supervisor_.needleRetracted()) {
        if (supervisor_.request(SafetyTrigger::RetractComplete, time).accepted) {
            teleop_.setMode(TeleopMode::Align, teleopInput());
        }
    }
}

void ControlCycle::checkFrozenEncoders(const RigState& state)
{
    frozen_ = {};
    if (pose_.master.status != MasterFkStatus::Converged) {
        frozenEncoder_.reset();
        return;
    }
    const MasterInverseResult ik = solveMasterInverse(masterConstants_, pose_.master.mu);
    if (ik.status != MasterIkStatus::Ok) {
        frozenEncoder_.reset();
        return;
    }
    frozen_ = frozenEncoder_.update(state.masterJoint, pose_.phi, ik.phi);
}

void ControlCycle::probeEncoders(const RigState& state, bool engaged)
{
    // The engage probe of the master encoders (a torque doublet per chain) lives only in align.
    if (!engaged || supervisor_.state() != SafetyState::Align) encoderProbe_.stop();
    probed_ = encoderProbe_.update(state.masterJoint, probeTorque_);
}

void ControlCycle::step(double time, const RigState& state, RigCommand& command)
{
    // Measurements in SI and in the kinematic conventions.
    pose_ = measurePose(config_.master, config_.slave, state, tracker_);
    handle_ = state.handlePosition;
    needleDepth_ = state.needleDepth;
    checkFrozenEncoders(state);
    const double breachDistance = updateBreach(time);
    if (!haveState_) {
        // Until the first engage the slave holds where it is.
        lastLegTargets_ = state.legLength;
        lastDepthTarget_ = state.needleDepth;
        haveState_ = true;
    }

    syncTeleopWithSupervisor(time);
    const bool engaged = isEngaged(supervisor_.state()) && teleop_.mode() != TeleopMode::Disengaged;
    probeEncoders(state, engaged);

    // Teleoperation: the slave target, clamped and flagged.
    teleopOut_ = engaged ? teleop_.update(teleopInput()) : TeleopOutput{};
    const std::array<double, 4> legTargets = engaged ? legArray(teleopOut_.legTargets) : lastLegTargets_;
    double depthTarget = engaged ? teleopOut_.needleDepthTarget : lastDepthTarget_;
    teleopOut_.alignmentError = teleop_.alignmentError(pose_.master.mu, pose_.slave);

    // Force path: tare, filter, scaling, saturation, rate limit, damping.
    forceOut_ = forcePath_.update(forcePathInput(state, handle_));
    if (forceControl_.active()) {
        depthTarget =
            std::min(forceControl_.update(forceOut_.needleForceFiltered).depthTarget, config_.slave.needleStroke);
    }

    // Safety supervisor: this cycle's measurements, and what the loop and the operator reported.
    SafetyInputs sin =
        measuredSafetyInputs(state, time, period_, forceOut_, pose_.master, lastLegTargets_, lastDepthTarget_);
    sin.slaveCommanded = slaveCommanded_;
    sin.overrunStreak = overrunStreak_;
    sin.cycleLateness = cycleLateness_;
    sin.rigIoFailed = rigIoFailed_;
    sin.frozenEncoder = frozen_;
    sin.encoderProbe = probed_;
    sin.emergencyStopPressed = emergencyPressed_;
    sin.lastHandleForce = lastHandleForce_;
    sin.breachDistance = breachDistance;
    safetyOut_ = supervisor_.update(sin);
    takeSupervisorEvents(safetyOut_);
    followNeedleHold(safetyOut_.needleHold);

    // Master haptics: hold in Insert (or as a safety reaction), a wall at the slave's limits.
    const bool reactionHold = (safetyOut_.reactions & kReactMasterHold) != 0;
    if (reactionHold) haptics_.captureHold(heldMasterJoints(safetyOut_));
    MasterHapticsOutput hout = haptics_.update(hapticsInput(pose_, config_.control.teleop.orientationScale,
                                                            reactionHold, engaged, supervisor_.state(), teleopOut_));
    hout.torque += Vec4(probeTorque_[0], probeTorque_[1], probeTorque_[2], probeTorque_[3]);

    // The command, then the supervisor's reactions on top.
    composeCommand(command, config_, hout, forceOut_, legTargets, depthTarget);
    applySafetyReactions(safetyOut_, command);

    slaveCommanded_ = engaged;
    lastLegTargets_ = command.legTarget;
    lastDepthTarget_ = command.needleDepthTarget;
    lastHandleForce_ = command.handleForce;

    // Procedure and puncture detection.
    updateProcedure(procedure_, pose_.slave, needleDepth_, time);
    takeProcedureEvents();
    if (puncture_.update(forceOut_.needleForceFiltered, needleDepth_, time)) {
        const PunctureEvent& p = puncture_.lastEvent();
        char text[120];
        describePuncture(p, text);
        pushEvent(time, SessionEventKind::Puncture, 0, 0, text, p.peakForce, p.depth);
    }

    // The sample of this cycle.
    recordSample(time, state, command);
}

void ControlCycle::recordSample(double time, const RigState& state, const RigCommand& command)
{
    writeSample(sample_, time, pose_, state, command, forceOut_);
    sample_.mode = supervisor_.state();
    sample_.teleopMode = static_cast<std::uint8_t>(teleop_.mode());
    sample_.step = procedure_.step();
    sample_.clampFlags = teleopOut_.clamps;
}

void ControlCycle::setRigIo(std::uint8_t failedBits, const char* message)
{
    rigIoFailed_ = failedBits;
    std::snprintf(rigIoMessage_.data(), rigIoMessage_.size(), "%s", failedBits != 0 && message ? message : "");
}

void ControlCycle::takeSupervisorEvents(const SafetyOutputs& out)
{
    for (std::size_t i = 0; i < out.eventCount; ++i) {
        const SupervisorEvent& e = out.events[i];
        char text[sizeof(SessionEvent::reason)];
        const std::size_t n = formatEvent(e, text, sizeof text);
        if (e.fault == FaultKind::RigIo && rigIoMessage_[0] != '\0')
            std::snprintf(text + n, sizeof text - n, ": %s", rigIoMessage_.data());
        const auto from = static_cast<std::uint8_t>(e.from), to = static_cast<std::uint8_t>(e.to);
        if (e.refusal != Refusal::None)
            pushEvent(e.time, SessionEventKind::OperatorAction, from, to, text);
        else if (e.fault != FaultKind::None)
            pushEvent(e.time, SessionEventKind::Fault, from, to, text, e.value, e.threshold);
        else
            pushEvent(e.time, SessionEventKind::StateTransition, from, to, text);
    }
}

void ControlCycle::takeProcedureEvents()
{
    for (std::size_t i = 0; i < procedure_.eventCount(); ++i) {
        const ProcedureEvent& e = procedure_.event(i);
        char text[120];
        if (e.refusal != ProcedureRefusal::None) {
            std::snprintf(text, sizeof(text), "%s refused in step %s: %s", toString(e.trigger), toString(e.from),
                          toString(e.refusal));
        } else {
            std::snprintf(text, sizeof(text), "step %s -> %s: %s", toString(e.from), toString(e.to),
                          toString(e.trigger));
        }
        pushEvent(e.time, SessionEventKind::ProcedureStep, static_cast<std::uint8_t>(e.from),
                  static_cast<std::uint8_t>(e.to), text, e.value);
    }
    procedure_.clearEvents();
}

void ControlCycle::fillSnapshot(ControlSnapshot& snap) const
{
    snap.sample = sample_;
    snap.state = supervisor_.state();
    snap.teleopMode = teleop_.mode();
    snap.alignmentError = teleopOut_.alignmentError;
    snap.engageTolerance = config_.control.teleop.engageTolerance;
    snap.clamps = teleopOut_.clamps;
    snap.legLimitMask = teleopOut_.legLimitMask;
    snap.fkStatus = pose_.master.status;
    snap.masterCondition = pose_.master.conditionNumber;
    snap.faultCount = static_cast<std::uint8_t>(std::min<std::size_t>(safetyOut_.faultCount, snap.faults.size()));
    for (std::size_t i = 0; i < snap.faultCount; ++i)
        snap.faults[i] = safetyOut_.faults[i];
    snap.reactions = safetyOut_.reactions;
    snap.step = procedure_.step();
    snap.measurements = procedure_.measurements();
    snap.targetSet = procedure_.plan().set;
    for (int k = 0; k < 3; ++k)
        snap.target[k] = procedure_.plan().target[k];
    snap.corrections = procedure_.corrections();
    snap.punctures = puncture_.count();
    snap.lastPuncture = puncture_.lastEvent();
    snap.forceLimit = config_.control.safety.forceLimit;
    snap.handleSaturation = config_.control.force.path.handleSaturation;
    snap.forceControlActive = forceControl_.active();
    constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
    snap.breachDistance = breach_.hasStructure() ? breach_.distance() : kNaN;
    snap.breachMinDistance = breach_.hasStructure() && breach_.minDistance() < 1e9 ? breach_.minDistance() : kNaN;
    snap.breachLevel = breach_.hasStructure() ? breach_.level() : planning::BreachLevel::Clear;
    snap.breachWarning = breach_.config().warning;
    snap.breachHold = breach_.config().hold;
    snap.needleHold = safetyOut_.needleHold;
}

} // namespace ns
