#include "app/console/operator_text.hpp"

#include "core/kinematics/rotations.hpp"

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>

namespace ns::app {

namespace {

using S = SafetyState;
using Step = ProcedureStep;

__attribute__((format(printf, 1, 2))) std::string format(const char* fmt, ...)
{
    char buf[400];
    va_list args;
    va_start(args, fmt);
    std::vsnprintf(buf, sizeof buf, fmt, args);
    va_end(args);
    return std::string(buf);
}

double mm(double metres)
{
    return metres * 1e3;
}

bool stopped(S s)
{
    return s == S::Fault || s == S::EmergencyStop;
}

bool inserting(Step step)
{
    return step == Step::Insert || step == Step::Check || step == Step::Steer;
}

const ActiveFault* firstPresentCause(const OperatorState& snap)
{
    for (std::size_t i = 0; i < snap.faultCount && i < snap.faults.size(); ++i)
        if (snap.faults[i].causePresent) return &snap.faults[i];
    return nullptr;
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
    case FaultKind::EncoderStuck:
    case FaultKind::FkNotConverged:
    case FaultKind::FkBranchMismatch: return "check the master's encoders; home the master, then re-arm";
    case FaultKind::ForceLimit: return "reduce the needle force (retract a little), then re-arm";
    case FaultKind::ForceSensorOverload:
    case FaultKind::ForceSensorFault:
    case FaultKind::ForceSensorStale: return "check the force sensor and its cable, tare, then re-arm";
    case FaultKind::EmergencyStop: return "make the workspace safe, release the emergency stop, then re-arm";
    case FaultKind::LoopOverrun:
    case FaultKind::LoopWatchdog:
        return "the control loop ran late (machine overloaded?): close other programs, then re-arm";
    case FaultKind::NeedleHold:
        return "pull the handle back to take the needle away from the critical structure, then re-arm";
    case FaultKind::RigIo:
        return "check the CAN interfaces (ip -details link show) and the rig's cables; the event log has the "
               "rig's message; then re-arm";
    default: return "remove the cause, then re-arm";
    }
}

std::string stopInstruction(const OperatorState& snap)
{
    const double depth = mm(snap.sample.needleDepth);
    const ActiveFault* cause = firstPresentCause(snap);
    if (snap.state == S::EmergencyStop && snap.emergencyStopPressed)
        return format("Emergency stop: the needle is held at %.1f mm. 1. Make the workspace safe. 2. Release "
                      "emergency stop. 3. Re-arm.",
                      depth);
    if (cause)
        return format("%s: the needle is held at %.1f mm. %s is still present: %s.",
                      snap.state == S::EmergencyStop ? "Stop released" : "Fault", depth, toString(cause->kind),
                      faultRemedy(cause->kind).c_str());
    return format("%s: re-arm to return to Ready (the needle is held at %.1f mm).",
                  snap.state == S::EmergencyStop ? "Stop released" : "The fault's causes are gone", depth);
}

/// Engaged (not clutched, not stopped): what the step asks in this state.
std::string engagedInstruction(const OperatorState& snap)
{
    const S s = snap.state;
    const double depth = mm(snap.sample.needleDepth);
    switch (snap.step) {
    case Step::Insert:
        if (s == S::Align) return "Aligned: Lock orientation (L), then push the handle to insert the needle slowly.";
        if (s == S::Steer) return "Lock orientation (L) to insert again, or keep steering.";
        break;
    case Step::Check:
        if (s == S::Insert)
            return "Hold still and compare the tip with the target: Next step (N) steers (then Unlock orientation, "
                   "L), or push on to insert further.";
        break;
    case Step::Steer:
        if (s == S::Insert)
            return "Unlock orientation (L), then tilt the master gently to point the needle at the target again.";
        break;
    case Step::Retract:
        if (s != S::Retract) return "Press Retract (R), then pull the handle back to take the needle out.";
        return format("Pull the handle back to take the needle out (%.1f mm in).", depth);
    case Step::Done:
        if (depth > mm(snap.procedureLimits.retractedDepth))
            return format("The needle is %.1f mm in: press Retract (R) and pull the handle back.", depth);
        return "The needle is out. The procedure is complete: Disengage (Space), or Next step (N) for a new plan.";
    default: break;
    }
    return stepInfo(snap.step).instruction;
}

std::string readyInstruction(const OperatorState& snap)
{
    const double depth = mm(snap.sample.needleDepth);
    if (!snap.transitionFacts.needleRetracted)
        return format("Ready with the needle %.1f mm in: Engage (Space) engages with the orientation locked; then "
                      "Retract (R) and pull the handle back, or continue.",
                      depth);
    switch (snap.step) {
    case Step::SetTargetAndEntry:
        return "Type the target and press Set target. The entry point is where the slave sits on the skin.";
    case Step::Align:
    case Step::Insert: return "Engage (Space), then move the master to point the needle at the target.";
    case Step::Done: return "The procedure is complete: Next step (N) starts a new plan.";
    default: return "Engage (Space) to continue.";
    }
}

std::string targetText(const OperatorState& snap)
{
    return format("(%.1f, %.1f, %.1f) mm", mm(snap.target[0]), mm(snap.target[1]), mm(snap.target[2]));
}

std::string reachNotice(const OperatorState& snap)
{
    const ProcedureConfig& c = snap.procedureLimits;
    const Vec3 t(snap.target[0], snap.target[1], snap.target[2]);
    const ReachCheck r = checkReach(t, c);
    const std::string where = format("Choose a target within %.0f deg of straight down (-z) and %.0f mm of the entry "
                                     "point, then Set target.",
                                     rad2deg(c.tiltLimit), mm(c.needleStroke));
    switch (r.limit) {
    case ReachCheck::Limit::Tilt:
        return format("Refused: the target %s is out of reach: tilt %.1f deg > limit %.0f deg (%.1f deg too far). ",
                      targetText(snap).c_str(), rad2deg(r.value), rad2deg(r.threshold),
                      rad2deg(r.value - r.threshold)) +
               where;
    case ReachCheck::Limit::Stroke:
        return format("Refused: the target %s is out of reach: %.1f mm from the entry point > needle stroke %.0f mm "
                      "(%.1f mm too far). ",
                      targetText(snap).c_str(), mm(r.value), mm(r.threshold), mm(r.value - r.threshold)) +
               where;
    case ReachCheck::Limit::AtEntryPoint: return "Refused: the target is at the entry point itself. " + where;
    default: return "Refused: the target is out of reach. " + where;
    }
}

constexpr const char* kDoneRefusal =
    "Refused: the procedure is done, the plan cannot change now (your values are kept). Press "
    "Next step (N) to start a new plan, then Set target.";

std::string procedureRefusalNotice(ProcedureTrigger t, ProcedureRefusal r, Step step, const OperatorState& snap)
{
    const ProcedureConfig& c = snap.procedureLimits;
    if (t == ProcedureTrigger::PlanConfirmed) {
        if (step == Step::Done) return kDoneRefusal;
        if (r == ProcedureRefusal::TargetUnreachable) return reachNotice(snap);
        if (r == ProcedureRefusal::PlanNotSet) return "Refused: no target set. Type the target, then Set target.";
    }
    if (r == ProcedureRefusal::Misaligned)
        return format("Refused: the needle does not point at the target: alignment error %.2f deg > tolerance %.2f "
                      "deg. Tilt the master as the alignment guidance says, then Next step.",
                      rad2deg(snap.measurements.alignmentError), rad2deg(c.alignmentTolerance));
    if (r == ProcedureRefusal::NotRetracted)
        return format("Refused: the needle is still %.1f mm in. Pull the handle back until it is out.",
                      mm(snap.sample.needleDepth));
    return format("Refused: %s in step %s: %s.", toString(t), toString(step), toString(r));
}

std::string procedureNotice(const SessionEvent& e, const OperatorState& snap)
{
    const std::string text = e.reason;
    const auto from = static_cast<Step>(e.from);
    if (e.from == e.to) { // "<trigger> refused in step <step>: <refusal>"
        const auto refused = text.find(" refused in step ");
        const auto colon = text.find(": ", refused == std::string::npos ? 0 : refused);
        if (refused == std::string::npos || colon == std::string::npos) return {};
        return procedureRefusalNotice(procedureTriggerNamed(text.substr(0, refused)),
                                      procedureRefusalNamed(text.substr(colon + 2)), from, snap);
    }
    if (text.find(toString(ProcedureTrigger::TargetReached)) != std::string::npos)
        return format("Target reached: tip %.1f mm from the target (acceptance radius %.1f mm). Press Retract (R) and "
                      "pull the handle back.",
                      mm(e.value[0]), mm(snap.procedureLimits.targetTolerance));
    return {};
}

std::string operatorActionNotice(const SessionEvent& e, const OperatorState& snap)
{
    const std::string text = e.reason;
    if (text.rfind("target refused", 0) == 0) {
        if (snap.step != Step::SetTargetAndEntry) return kDoneRefusal;
        return "Refused: the target is not a number. Type the target in millimetres, then Set target.";
    }
    if (text.rfind("emergency stop released", 0) == 0) return "Stop released: re-arm to return to Ready.";
    if (text.rfind("emergency stop pressed", 0) == 0)
        return "Emergency stop: the robot holds where it is. Release emergency stop, then Re-arm.";
    // Pressing the stop again while stopped changes nothing: no notice for it.
    if (text.find("refused") == std::string::npos || text.rfind("emergency-stop refused", 0) == 0) return {};
    std::string notice = "Refused: " + text + ".";
    if (text.rfind("engage refused", 0) == 0 && text.find("deg from the slave") != std::string::npos)
        notice += " Move the master to the slave's orientation (the master view), then Engage.";
    else if (text.find("the cause is still present") != std::string::npos)
        notice += " Remove the cause (the fault list says what to do), then Re-arm.";
    else if (text.find("the emergency stop is still pressed") != std::string::npos)
        notice += " Release emergency stop first, then Re-arm.";
    return notice;
}

} // namespace

OperatorState operatorStateOf(const ControlSnapshot& snapshot, const OperatorLimits& limits)
{
    OperatorState st;
    static_cast<ControlSnapshot&>(st) = snapshot;
    st.transitionFacts.needleRetracted = snapshot.sample.needleDepth <= limits.retractedDepth;
    st.transitionFacts.needleHeld = snapshot.needleHold.latched;
    st.procedureLimits = limits.procedure;
    for (std::size_t i = 0; i < snapshot.faultCount && i < snapshot.faults.size(); ++i)
        if (snapshot.faults[i].kind == FaultKind::EmergencyStop && snapshot.faults[i].causePresent)
            st.emergencyStopPressed = true;
    return st;
}

ProcedureTrigger nextStepTrigger(ProcedureStep step)
{
    switch (step) {
    case Step::SetTargetAndEntry: return ProcedureTrigger::PlanConfirmed;
    case Step::Align: return ProcedureTrigger::AlignmentReached;
    case Step::Insert: return ProcedureTrigger::Pause;
    case Step::Check: return ProcedureTrigger::Correct;
    case Step::Steer: return ProcedureTrigger::AlignmentReached;
    case Step::Retract: return ProcedureTrigger::Retracted;
    case Step::Done: return ProcedureTrigger::Restart;
    case Step::Count: break;
    }
    return ProcedureTrigger::Count;
}

std::uint32_t operatorActions(const OperatorState& snap)
{
    const S s = snap.state;
    const Step step = snap.step;
    // The supervisor's own table decides which safety transitions are open; the step narrows them.
    const std::uint32_t open = allowedTriggers(s, snap.transitionFacts);
    const auto allowed = [open](SafetyTrigger t) { return (open & triggerBit(t)) != 0; };
    std::uint32_t a = 0;
    if (stopped(s)) {
        if (snap.emergencyStopPressed) a |= ui::kActionReleaseStop;
        if (allowed(SafetyTrigger::Rearm) && !firstPresentCause(snap)) a |= ui::kActionRearm;
        return a;
    }
    // A latched needle hold is re-armed where the operator is (the table's rows; once the shaft is clear).
    if (allowed(SafetyTrigger::Rearm) && snap.needleHold.latched && !snap.needleHold.causePresent)
        a |= ui::kActionRearm;
    if (allowed(isEngaged(s) ? SafetyTrigger::Disengage : SafetyTrigger::Engage)) a |= ui::kActionEngage;
    if (isEngaged(s)) a |= ui::kActionClutch;
    // Locked (Insert): unlock to steer. Otherwise lock to insert, once the step is past aligning.
    const bool lock =
        s == S::Insert ? allowed(SafetyTrigger::SelectSteer) : inserting(step) && allowed(SafetyTrigger::SelectInsert);
    if (lock) a |= ui::kActionLockOrientation;
    // Retract takes a needle out: offered while it is in, or in the steps that insert it.
    if (allowed(SafetyTrigger::SelectRetract) &&
        (!snap.transitionFacts.needleRetracted || inserting(step) || step == Step::Retract))
        a |= ui::kActionRetract;
    if (nextStepTrigger(step) != ProcedureTrigger::Count) a |= ui::kActionNextStep;
    if (step == Step::SetTargetAndEntry || step == Step::Done) a |= ui::kActionSetTarget;
    return a;
}

std::string operatorInstruction(const OperatorState& snap)
{
    const S s = snap.state;
    if (stopped(s)) return stopInstruction(snap);
    if (s == S::Off || s == S::Booting) return format("The rig is starting (%s): wait until it is ready.", toString(s));
    if (s == S::Ready) return readyInstruction(snap);
    if (snap.teleopMode == TeleopMode::Clutch)
        return "Clutch held: the slave holds where it is. Move the master to a comfortable pose, then Release "
               "clutch (C).";
    return engagedInstruction(snap);
}

std::string toleranceText(const ProcedureConfig& c)
{
    return format("Alignment tolerance %.1f deg; target acceptance radius %.1f mm", rad2deg(c.alignmentTolerance),
                  mm(c.targetTolerance));
}

std::string operatorMeasurement(const OperatorState& snap)
{
    const ProcedureMeasurements& pm = snap.measurements;
    const ProcedureConfig& c = snap.procedureLimits;
    if (!snap.targetSet) return "No target set";
    switch (stepInfo(snap.step).measurement) {
    case EndingMeasurement::AlignmentError:
        return format("Alignment error %.2f deg (tolerance %.2f deg); tip %.1f mm from the target",
                      rad2deg(pm.alignmentError), rad2deg(c.alignmentTolerance), mm(pm.tipToTarget));
    case EndingMeasurement::TipToTarget:
    case EndingMeasurement::Depth:
        return format("Depth %.1f mm, %.1f mm to the target's depth; tip %.1f mm from the target (acceptance radius "
                      "%.1f mm); alignment error %.2f deg",
                      mm(snap.sample.needleDepth), mm(pm.depthToTarget), mm(pm.tipToTarget), mm(c.targetTolerance),
                      rad2deg(pm.alignmentError));
    default: return "Target at " + targetText(snap);
    }
}

std::string noticeFor(const SessionEvent& e, const OperatorState& snap)
{
    switch (e.kind) {
    case SessionEventKind::ProcedureStep: return procedureNotice(e, snap);
    case SessionEventKind::OperatorAction: return operatorActionNotice(e, snap);
    default: return {};
    }
}

std::string faultReason(const ActiveFault& f)
{
    const char* now = f.causePresent ? " (still present)" : " (cause gone)";
    switch (f.kind) {
    case FaultKind::HeartbeatLost: return format("no heartbeat for %.0f ms", f.value * 1e3) + now;
    case FaultKind::PdoStale: return format("no process data for %.0f ms", f.value * 1e3) + now;
    case FaultKind::DriveFault:
    case FaultKind::Emcy:
        return (f.value != 0 ? format("error code 0x%04X", static_cast<unsigned>(f.value))
                             : std::string("the drive reports a fault")) +
               now;
    case FaultKind::BusOff: return std::string("the CAN controller went bus-off") + now;
    case FaultKind::EncoderInconsistency:
        return format("redundant-chain residual %.2f deg > %.2f deg", rad2deg(f.value), rad2deg(f.threshold)) + now;
    case FaultKind::EncoderStuck:
        return format(
                   "its encoder did not move under the engage check's torque pulse (the other chains moved %.2f deg)",
                   rad2deg(f.value)) +
               now;
    case FaultKind::SlaveTrackingError:
        return format("%.2f mm from its command > %.2f mm", mm(f.value), mm(f.threshold)) + now;
    case FaultKind::ForceLimit: return format("needle force %.2f N > limit %.2f N", f.value, f.threshold) + now;
    case FaultKind::ForceSensorStale:
        return format("the sensor's counter stood still for %.0f cycles (limit %.0f)", f.value, f.threshold) + now;
    case FaultKind::LoopOverrun:
        return format("%.0f deadline misses in a row (limit %.0f)", f.value, f.threshold) + now;
    case FaultKind::LoopWatchdog:
        return format("one cycle came %.1f ms late (watchdog %.1f ms)", f.value * 1e3, f.threshold * 1e3) + now;
    case FaultKind::FkNotConverged: return std::string("the master's forward kinematics did not converge") + now;
    case FaultKind::FkBranchMismatch: return std::string("the master's kinematics is on the wrong branch") + now;
    case FaultKind::ForceSensorOverload: return std::string("the force sensor reports an overload") + now;
    case FaultKind::ForceSensorFault: return std::string("the force sensor reports a fault") + now;
    case FaultKind::NonFinite: return std::string("a measurement was not a number") + now;
    case FaultKind::RigIo: {
        const auto bits = static_cast<unsigned>(f.value);
        const char* which = (bits & kRigReadFailed) && (bits & kRigWriteFailed) ? "reading and writing"
                            : (bits & kRigWriteFailed)                          ? "writing"
                                                                                : "reading";
        return std::string("the rig failed ") + which + " its CAN frames" + now;
    }
    case FaultKind::EmergencyStop: return f.causePresent ? "the stop is latched: release it" : "the stop is released";
    case FaultKind::NeedleHold:
        return format("needle %.2f mm from the critical structure (hold at %.2f mm)", mm(f.value), mm(f.threshold)) +
               now;
    case FaultKind::None:
    case FaultKind::Count: break; // no enum default: -Wswitch names a kind added without its reason
    }
    return {};
}

std::string clearanceText(const OperatorState& snap)
{
    if (!std::isfinite(snap.breachDistance)) return {};
    return format("Distance to vessel: %.1f mm", mm(snap.breachDistance));
}

std::string clearanceAlertText(const OperatorState& snap)
{
    const NeedleHoldStatus& h = snap.needleHold;
    if (h.latched)
        return format("Needle hold: the needle came within %.1f mm of the vessel (hold at %.1f mm) and goes no "
                      "deeper. %s",
                      mm(h.distance), mm(h.threshold),
                      h.causePresent ? "Pull the handle back to take it out; then Re-arm."
                                     : "It is clear again: Re-arm to insert again.");
    if (snap.breachLevel == planning::BreachLevel::Warning && std::isfinite(snap.breachDistance))
        return format("Warning: the needle is %.1f mm from the vessel (warning at %.1f mm, hold at %.1f mm).",
                      mm(snap.breachDistance), mm(snap.breachWarning), mm(snap.breachHold));
    return {};
}

std::string faultRemedyText(FaultKind k)
{
    return faultRemedy(k);
}

bool stepCompletedBy(ProcedureStep from, ProcedureTrigger t, double depth, const ProcedureConfig& limits)
{
    using T = ProcedureTrigger;
    switch (from) {
    case Step::SetTargetAndEntry: return t == T::PlanConfirmed;
    case Step::Align: return t == T::AlignmentReached;
    case Step::Insert:
        return t == T::TargetReached || t == T::DepthReached || (t == T::Pause && depth > limits.retractedDepth);
    case Step::Check: return t == T::Correct || t == T::Continue || t == T::TargetReached;
    case Step::Steer: return t == T::AlignmentReached || t == T::TargetReached;
    case Step::Retract: return t == T::Retracted;
    default: return false;
    }
}

std::string quitWarning(const OperatorState& snap)
{
    const bool inserted = !snap.transitionFacts.needleRetracted;
    if (!inserted && !isEngaged(snap.state)) return {};
    std::string text = inserted ? format("The needle is %.1f mm in. ", mm(snap.sample.needleDepth))
                                : format("The robot is engaged (%s) with the needle out. ", toString(snap.state));
    text += "Quitting stops the control loop: the robot stops following the master, the session is closed, and the "
            "drives are switched off (on the CAN rig they are disabled, without holding torque). ";
    text += inserted ? "The needle is NOT retracted: it stays where it is. Retract it first (R) unless the rig must "
                       "stop now."
                     : "Disengage first (Space) to stop in Ready.";
    return text;
}

} // namespace ns::app
