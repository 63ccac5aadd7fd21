#include "core/control/control_cycle.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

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
    case OperatorAction::Count: break;
    }
    return "unknown";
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

} // namespace

ControlCycle::ControlCycle(const ControlCycleConfig& config)
    : config_(config), period_(config.control.loop.period()), teleop_(config.control.teleop, config.slave, period_),
      forcePath_(config.control.force.path, period_), haptics_(config.control.haptics, config.master, period_),
      supervisor_(config.control.safety), procedure_(config.control.procedure.steps),
      puncture_(config.control.procedure.puncture, period_, config.phantom),
      forceControl_(config.control.procedure.insertion, period_),
      masterConstants_(MasterConstants::from(config.master)), frozenEncoder_(config.control.safety.frozenEncoderLimit)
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
    const auto refusedBySupervisor = [&](const RequestResult& r) {
        std::snprintf(text, sizeof(text), "%s refused in %s: %s", toString(command.action),
                      toString(supervisor_.state()), toString(r.refusal));
        pushEvent(time, SessionEventKind::OperatorAction, 0, 0, text);
    };
    switch (command.action) {
    case OperatorAction::Engage: {
        if (supervisor_.state() != SafetyState::Ready) {
            std::snprintf(text, sizeof(text), "engage refused: the rig is %s, not ready",
                          toString(supervisor_.state()));
            pushEvent(time, SessionEventKind::OperatorAction, 0, 0, text);
            break;
        }
        const bool inserted = needleDepth_ > config_.control.safety.retractedDepth;
        const EngageResult r =
            teleop_.engage(inserted ? TeleopMode::Insert : TeleopMode::Align, teleopInput(), pose_.slave, needleDepth_);
        if (!r.accepted) {
            std::snprintf(text, sizeof(text), "engage refused: %s (master %.1f deg from the slave, tolerance %.1f deg)",
                          toString(r.refusal), rad2deg(r.alignmentError),
                          rad2deg(config_.control.teleop.engageTolerance));
            pushEvent(time, SessionEventKind::OperatorAction, 0, 0, text, r.alignmentError);
            break;
        }
        const RequestResult s = supervisor_.request(SafetyTrigger::Engage, time);
        if (!s.accepted) {
            teleop_.disengage();
            refusedBySupervisor(s);
            break;
        }
        if (s.state == SafetyState::Insert) haptics_.captureHold(pose_.phi);
        pushEvent(time, SessionEventKind::OperatorAction, 0, 0, "engaged", r.alignmentError);
        break;
    }
    case OperatorAction::Disengage: {
        const RequestResult s = supervisor_.request(SafetyTrigger::Disengage, time);
        if (s.accepted) {
            teleop_.disengage();
            forceControl_.stop();
        } else {
            refusedBySupervisor(s);
        }
        break;
    }
    case OperatorAction::SelectAlign:
    case OperatorAction::SelectInsert:
    case OperatorAction::SelectSteer:
    case OperatorAction::SelectRetract: {
        const RequestResult s = supervisor_.request(triggerFor(command.action), time);
        if (!s.accepted) {
            refusedBySupervisor(s);
            break;
        }
        teleop_.setMode(teleopModeFor(s.state), teleopInput());
        if (s.state == SafetyState::Insert) haptics_.captureHold(pose_.phi);
        if (s.state != SafetyState::Insert) forceControl_.stop();
        break;
    }
    case OperatorAction::ClutchPress:
        clutch_ = true;
        pushEvent(time, SessionEventKind::OperatorAction, 0, 1, "clutch pressed: slave holds, master free");
        break;
    case OperatorAction::ClutchRelease:
        clutch_ = false;
        pushEvent(time, SessionEventKind::OperatorAction, 1, 0, "clutch released: re-indexed");
        break;
    case OperatorAction::EmergencyStop:
        emergencyPressed_ = true;
        supervisor_.request(SafetyTrigger::EmergencyStop, time);
        teleop_.disengage();
        forceControl_.stop();
        pushEvent(time, SessionEventKind::OperatorAction, 0, 0, "emergency stop pressed");
        break;
    case OperatorAction::EmergencyStopRelease:
        emergencyPressed_ = false;
        pushEvent(time, SessionEventKind::OperatorAction, 0, 0, "emergency stop released (re-arm to continue)");
        break;
    case OperatorAction::Rearm: {
        const RequestResult s = supervisor_.request(SafetyTrigger::Rearm, time);
        if (!s.accepted) refusedBySupervisor(s);
        break;
    }
    case OperatorAction::ResetDriveFaults: supervisor_.request(SafetyTrigger::ResetDriveFaults, time); break;
    case OperatorAction::Tare:
        forcePath_.requestTare();
        pushEvent(time, SessionEventKind::OperatorAction, 0, 0, "force sensor tare");
        break;
    case OperatorAction::SetTarget: {
        const Vec3 t(command.value[0], command.value[1], command.value[2]);
        const bool ok = procedure_.setTarget(t);
        std::snprintf(text, sizeof(text), "target %s at (%.1f, %.1f, %.1f) mm", ok ? "set" : "refused", t.x() * 1e3,
                      t.y() * 1e3, t.z() * 1e3);
        pushEvent(time, SessionEventKind::OperatorAction, 0, ok ? 1 : 0, text);
        break;
    }
    case OperatorAction::Procedure:
        if (command.arg < static_cast<std::uint8_t>(ProcedureTrigger::Count)) {
            procedure_.request(static_cast<ProcedureTrigger>(command.arg), time);
        }
        break;
    case OperatorAction::ForceControlOn:
        if (supervisor_.state() == SafetyState::Insert) {
            forceControl_.start(needleDepth_);
            pushEvent(time, SessionEventKind::OperatorAction, 0, 1, "force-controlled insertion on");
        } else {
            pushEvent(time, SessionEventKind::OperatorAction, 0, 0, "force-controlled insertion needs insert mode");
        }
        break;
    case OperatorAction::ForceControlOff:
        forceControl_.stop();
        pushEvent(time, SessionEventKind::OperatorAction, 1, 0, "force-controlled insertion off");
        break;
    case OperatorAction::Count: break;
    }
}

void ControlCycle::syncTeleopWithSupervisor(double time)
{
    const SafetyState s = supervisor_.state();
    if (!isEngaged(s) && teleop_.mode() != TeleopMode::Disengaged) {
        teleop_.disengage();
        forceControl_.stop();
    }
    if (s == SafetyState::Retract && needleDepth_ <= config_.control.safety.retractedDepth) {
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

void ControlCycle::step(double time, const RigState& state, RigCommand& command)
{
    // Measurements in SI and in the kinematic conventions.
    pose_ = measurePose(config_.master, config_.slave, state, tracker_);
    handle_ = state.handlePosition;
    needleDepth_ = state.needleDepth;
    checkFrozenEncoders(state);
    if (!haveState_) {
        // Until the first engage the slave holds where it is.
        lastLegTargets_ = state.legLength;
        lastDepthTarget_ = state.needleDepth;
        haveState_ = true;
    }

    syncTeleopWithSupervisor(time);
    const bool engaged = isEngaged(supervisor_.state()) && teleop_.mode() != TeleopMode::Disengaged;

    // Teleoperation: the slave target, clamped and flagged.
    std::array<double, 4> legTargets = lastLegTargets_;
    double depthTarget = lastDepthTarget_;
    teleopOut_ = TeleopOutput{};
    if (engaged) {
        teleopOut_ = teleop_.update(teleopInput());
        for (int i = 0; i < 4; ++i)
            legTargets[i] = teleopOut_.legTargets[i];
        depthTarget = teleopOut_.needleDepthTarget;
    }
    teleopOut_.alignmentError = teleop_.alignmentError(pose_.master.mu, pose_.slave);

    // Force path: tare, filter, scaling, saturation, rate limit, damping.
    ForcePathInput fin;
    fin.needleForce = state.needleForce;
    fin.handlePosition = handle_;
    fin.sensorValid = !state.forceOverload && !state.forceSensorFault && std::isfinite(state.needleForce);
    forceOut_ = forcePath_.update(fin);

    if (forceControl_.active()) {
        depthTarget =
            std::min(forceControl_.update(forceOut_.needleForceFiltered).depthTarget, config_.slave.needleStroke);
    }

    // Safety supervisor.
    SafetyInputs sin;
    sin.period = period_;
    sin.rig = state;
    sin.time = time; // fault events on the session clock, like the operator's requests and the samples
    sin.needleForce = forceOut_.needleForceTared;
    sin.fkEvaluated = true;
    sin.fkStatus = pose_.master.status;
    sin.fkResidual = pose_.master.residual;
    for (int i = 0; i < 4; ++i)
        sin.legTrackingError[i] = std::abs(lastLegTargets_[i] - state.legLength[i]);
    sin.needleTrackingError = std::abs(lastDepthTarget_ - state.needleDepth);
    sin.slaveCommanded = slaveCommanded_;
    sin.overrunStreak = overrunStreak_;
    sin.cycleLateness = cycleLateness_;
    sin.rigIoFailed = rigIoFailed_;
    sin.frozenEncoder = frozen_;
    sin.emergencyStopPressed = emergencyPressed_;
    sin.lastHandleForce = lastHandleForce_;
    safetyOut_ = supervisor_.update(sin);
    takeSupervisorEvents(safetyOut_);

    // Master haptics: hold in Insert (or as a safety reaction), a wall at the slave's limits.
    MasterHapticsInput hin;
    hin.phi = pose_.phi;
    hin.mu = pose_.master.mu;
    hin.fkValid = pose_.master.status == MasterFkStatus::Converged;
    hin.orientationScale = config_.control.teleop.orientationScale;
    if (safetyOut_.reactions & kReactMasterHold) {
        haptics_.captureHold(Vec4(safetyOut_.holdMasterJoints[0], safetyOut_.holdMasterJoints[1],
                                  safetyOut_.holdMasterJoints[2], safetyOut_.holdMasterJoints[3]));
        hin.mode = HapticsMode::Hold;
    } else if (engaged && supervisor_.state() == SafetyState::Insert) {
        hin.mode = HapticsMode::Hold;
    } else if (engaged && (teleopOut_.tiltExcess > 0 || teleopOut_.rollExcess != 0)) {
        hin.mode = HapticsMode::Wall;
        hin.tiltExcess = teleopOut_.tiltExcess;
        hin.tiltRestoreAxis = teleopOut_.tiltRestoreAxis;
        hin.rollExcess = teleopOut_.rollExcess;
        hin.rollAxis = teleopOut_.rollAxis;
    }
    const MasterHapticsOutput hout = haptics_.update(hin);

    // The command, then the supervisor's reactions on top.
    command = RigCommand{};
    for (int m = 0; m < 4; ++m) {
        command.masterJointTorque[m] = config_.master.chains[m].encoderDirection * hout.torque[m];
    }
    // The force path's command resists motion toward +handle (the insertion direction); the
    // drive's convention is positive toward increasing handle position.
    command.handleForce = -forceOut_.handleForce;
    command.legTarget = legTargets;
    command.needleDepthTarget = std::clamp(depthTarget, 0.0, config_.slave.needleStroke);
    applySafetyReactions(safetyOut_, command);

    slaveCommanded_ = engaged;
    lastLegTargets_ = command.legTarget;
    lastDepthTarget_ = command.needleDepthTarget;
    lastHandleForce_ = command.handleForce;

    // Procedure and puncture detection.
    ProcedureMeasurements pm{};
    if (procedure_.plan().set) pm = measureProcedure(pose_.slave, needleDepth_, procedure_.plan().target);
    pm.depth = needleDepth_;
    procedure_.update(pm, time);
    takeProcedureEvents();
    if (puncture_.update(forceOut_.needleForceFiltered, needleDepth_, time)) {
        const PunctureEvent& p = puncture_.lastEvent();
        char text[120];
        std::snprintf(text, sizeof(text), "puncture: peak %.2f N at %.1f mm, tip now in %s", p.peakForce,
                      p.peakDepth * 1e3, p.layer.name.data());
        pushEvent(time, SessionEventKind::Puncture, 0, 0, text, p.peakForce, p.depth);
    }

    // The sample of this cycle.
    ControlSample& s = sample_;
    s.time = time;
    writePose(pose_, s);
    s.handlePosition = handle_;
    s.legLength = state.legLength;
    s.legTarget = command.legTarget;
    s.needleDepth = needleDepth_;
    s.needleDepthTarget = command.needleDepthTarget;
    s.forceRaw = state.needleForce;
    s.forceFiltered = forceOut_.needleForceFiltered;
    s.handleForceCommand = command.handleForce;
    s.masterTorqueCommand = command.masterJointTorque;
    s.mode = supervisor_.state();
    s.teleopMode = static_cast<std::uint8_t>(teleop_.mode());
    s.step = procedure_.step();
    s.clampFlags = teleopOut_.clamps;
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
}

} // namespace ns
