#include "app/console/view_state_builder.hpp"

#include "app/console/guidance.hpp"
#include "app/console/operator_text.hpp"
#include "hardware/can/transport.hpp"

#include <algorithm>

namespace ns::app {

ui::SupervisorState displayStateOf(SafetyState state, bool clutchHeld)
{
    switch (state) {
    case SafetyState::Off: return ui::SupervisorState::Off;
    case SafetyState::Booting: return ui::SupervisorState::Booting;
    case SafetyState::Ready: return ui::SupervisorState::Ready;
    case SafetyState::Align: return clutchHeld ? ui::SupervisorState::Clutch : ui::SupervisorState::Align;
    case SafetyState::Insert: return clutchHeld ? ui::SupervisorState::Clutch : ui::SupervisorState::Insert;
    case SafetyState::Steer: return clutchHeld ? ui::SupervisorState::Clutch : ui::SupervisorState::Steer;
    case SafetyState::Retract: return clutchHeld ? ui::SupervisorState::Clutch : ui::SupervisorState::Retract;
    case SafetyState::Fault: return ui::SupervisorState::Fault;
    case SafetyState::EmergencyStop: return ui::SupervisorState::EmergencyStop;
    case SafetyState::Count: break;
    }
    return ui::SupervisorState::Off;
}

namespace {

/// Clamps that mean a workspace or stroke limit (the rate limits only slow the slave down).
constexpr std::uint16_t kLimitClamps = kClampTilt | kClampRoll | kClampStroke | kClampLegStroke | kClampIkFailed;

void fillProcedure(const OperatorState& snap, ui::ProcedureViewState& p)
{
    p.current = snap.step;
    p.insertionPass = snap.corrections;
    p.instruction = operatorInstruction(snap);
    p.measurement = operatorMeasurement(snap);
    p.tolerances = toleranceText(snap.procedureLimits);
    p.clearance = clearanceText(snap);
    p.clearanceAlert = clearanceAlertText(snap);
    p.needleHeld = snap.needleHold.latched;
    p.engaged = isEngaged(snap.state);
    p.clutchActive = snap.teleopMode == TeleopMode::Clutch;
    p.orientationLocked = snap.state == SafetyState::Insert;
    p.stopped = snap.state == SafetyState::Fault || snap.state == SafetyState::EmergencyStop;
    if (snap.targetSet) p.target = Vec3(snap.target[0], snap.target[1], snap.target[2]);
    p.enabledActions = operatorActions(snap);
}

void fillFaults(const OperatorState& snap, ui::StatusViewState& ss)
{
    const bool stopped = snap.state == SafetyState::Fault || snap.state == SafetyState::EmergencyStop;
    ss.faults.clear();
    const ActiveFault* cause = nullptr;
    for (std::size_t i = 0; i < snap.faultCount && i < snap.faults.size(); ++i) {
        const ActiveFault& f = snap.faults[i];
        ui::FaultView v;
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
    ss.rearmAllowed = (actions & ui::kActionRearm) != 0;
    ss.releaseAllowed = (actions & ui::kActionReleaseStop) != 0;
    ss.rearmHint =
        !stopped                    ? std::string()
        : snap.emergencyStopPressed ? std::string("1. Make the workspace safe. 2. Release emergency stop. 3. Re-arm.")
        : cause ? std::string("Still present: ") + toString(cause->kind) + ": " + faultRemedyText(cause->kind) + "."
                : std::string("The causes are gone: re-arm to return to Ready.");
}

} // namespace

void fillViewState(const ControlSnapshot& snapshot, ui::ConsoleViewState& state)
{
    fillViewState(operatorStateOf(snapshot, OperatorLimits{}), state);
}

void fillViewState(const OperatorState& snap, ui::ConsoleViewState& st)
{
    const ControlSample& s = snap.sample;
    const bool engaged = isEngaged(snap.state);
    const bool clutchHeld = snap.teleopMode == TeleopMode::Clutch;

    ui::SlaveViewState& sl = st.slave;
    sl.mu = Vec3(s.slaveMu[0], s.slaveMu[1], s.slaveMu[2]);
    if (s.slavePlateDistance > 0) sl.plateDistance = s.slavePlateDistance;
    sl.legLength = s.legLength;
    // The legs the slave IK found outside their stroke (not all four: the core says which).
    sl.legLimitMask = (snap.clamps & kClampLegStroke) ? snap.legLimitMask : 0;
    sl.needleDepth = s.needleDepth;
    sl.targetSet = snap.targetSet;
    if (snap.targetSet) sl.target = Vec3(snap.target[0], snap.target[1], snap.target[2]);

    ui::MasterViewState& m = st.master;
    m.mu = Vec3(s.masterMu[0], s.masterMu[1], s.masterMu[2]);
    m.phi = s.masterJoint;
    m.handlePosition = s.handlePosition;
    m.state = !engaged || clutchHeld              ? ui::MasterHandleState::Free
              : (snap.clamps & kLimitClamps) != 0 ? ui::MasterHandleState::AtLimit
                                                  : ui::MasterHandleState::Held;
    m.encoderInconsistent = false;
    for (std::size_t i = 0; i < snap.faultCount && i < snap.faults.size(); ++i)
        if (snap.faults[i].kind == FaultKind::EncoderInconsistency) m.encoderInconsistent = true;

    fillProcedure(snap, st.procedure);
    st.status.clearance = st.procedure.clearance;
    st.status.clearanceAlert = !st.procedure.clearanceAlert.empty();

    ui::StatusViewState& ss = st.status;
    ss.state = displayStateOf(snap.state, clutchHeld);
    ss.emergencyStopActive = snap.state == SafetyState::EmergencyStop;
    fillFaults(snap, ss);
    ui::LoopView& l = ss.loop;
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
            ui::BusView& v = ss.buses[i];
            v.name = b.name;
            v.load = b.load;
            v.busOff = b.state == static_cast<std::uint8_t>(can::BusState::BusOff);
            v.errorFrames = static_cast<std::uint32_t>(b.errorFrames);
        }
    }
    st.forceLimit = snap.forceLimit > 0 ? snap.forceLimit : st.forceLimit;
    fillGuidanceView(snap, st.guidance);
}

void fillImageViewState(const ui::SlaveViewState& slave, ui::ImageViewState& images)
{
    images.needleKnown = true;
    images.rcm = Vec3::Zero();
    images.needleAxis = eulerXyz(slave.mu).col(2);
    images.needleDepth = slave.needleDepth;
    images.planSet = slave.targetSet;
    images.entry = Vec3::Zero();
    images.target = slave.target;
}

} // namespace ns::app
