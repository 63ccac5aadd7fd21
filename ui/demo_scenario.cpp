#include "ui/demo_scenario.hpp"

#include "core/kinematics/master_kinematics.hpp"
#include "core/kinematics/slave_kinematics.hpp"

#include <QCoreApplication>
#include <cmath>
#include <cstdio>

namespace ns::ui {

namespace {

constexpr double kMasterScale = 2.0; // master moves twice as far as the slave (the paper's 2:1)

double smooth(double a, double b, double t0, double t1, double t)
{
    const double s = std::clamp((t - t0) / (t1 - t0), 0.0, 1.0);
    return a + (b - a) * s * s * (3 - 2 * s);
}
Vec3 smooth(const Vec3& a, const Vec3& b, double t0, double t1, double t)
{
    return {smooth(a.x(), b.x(), t0, t1, t), smooth(a.y(), b.y(), t0, t1, t), smooth(a.z(), b.z(), t0, t1, t)};
}
double ramp(double a, double b, double t0, double t1, double t)
{
    const double s = std::clamp((t - t0) / (t1 - t0), 0.0, 1.0);
    return a + (b - a) * s;
}

std::string tr(const char* text)
{
    return QCoreApplication::translate("ns::ui::DemoScenario", text).toStdString();
}

const Vec3 kStartMu(deg2rad(9.0), deg2rad(-11.0), deg2rad(6.0));
const Vec3 kAlignedMu(deg2rad(-5.0), deg2rad(4.0), 0.0); // a residual alignment error, found at the check

/// The scripted procedure's instruction and the buttons it enables, per step.
void setInstruction(ProcedureViewState& p, ProcedureStep step)
{
    switch (step) {
    case ProcedureStep::SetTargetAndEntry:
        p.instruction = tr("Target set at the almond's centre. Engage to align the needle.");
        p.enabledActions = kActionEngage | kActionSetTarget;
        break;
    case ProcedureStep::Align:
        p.instruction = tr("Tilt the master until the needle points at the target.");
        p.enabledActions = kActionEngage | kActionClutch | kActionNextStep | kActionSetTarget;
        break;
    case ProcedureStep::Insert:
        p.instruction = tr("Push the handle to insert the needle; orientation is held.");
        p.enabledActions = kActionEngage | kActionClutch | kActionLockOrientation | kActionNextStep | kActionRetract;
        break;
    case ProcedureStep::Check:
        p.instruction = tr("Check the position error against the plan.");
        p.enabledActions = kActionEngage | kActionNextStep | kActionRetract;
        break;
    case ProcedureStep::Steer:
        p.instruction = tr("Steer: pivot the needle about the entry point towards the target.");
        p.enabledActions = kActionEngage | kActionClutch | kActionNextStep | kActionRetract;
        break;
    case ProcedureStep::Retract:
        p.instruction = tr("Retracting the needle.");
        p.enabledActions = kActionEngage;
        break;
    case ProcedureStep::Done:
        p.instruction = tr("Procedure complete; the needle is out.");
        p.enabledActions = kActionSetTarget;
        break;
    case ProcedureStep::Count: break;
    }
}

/// A puncture found by the tissue model, as the session's event.
SessionEvent punctureEvent(const sim::PunctureEvent& p, const sim::PhantomParams& phantom, double t)
{
    SessionEvent e;
    e.time = t;
    e.kind = SessionEventKind::Puncture;
    e.value = {p.force, p.depth};
    const bool target = p.boundary == sim::kTargetBoundary;
    const std::string what =
        (target ? phantom.target.name : phantom.layers[static_cast<std::size_t>(std::max(0, p.boundary))].name) +
        " punctured";
    e.setReason(what.c_str());
    return e;
}

/// The sample's safety state (and the clutch's teleoperation mode) for the scripted mode.
void setMode(ControlSample& c, SupervisorState mode)
{
    switch (mode) {
    case SupervisorState::Clutch:
        c.mode = SafetyState::Steer;
        c.teleopMode = 4;
        break;
    case SupervisorState::Off: c.mode = SafetyState::Off; break;
    case SupervisorState::Booting: c.mode = SafetyState::Booting; break;
    case SupervisorState::Ready: c.mode = SafetyState::Ready; break;
    case SupervisorState::Align: c.mode = SafetyState::Align; break;
    case SupervisorState::Insert: c.mode = SafetyState::Insert; break;
    case SupervisorState::Steer: c.mode = SafetyState::Steer; break;
    case SupervisorState::Retract: c.mode = SafetyState::Retract; break;
    case SupervisorState::Fault: c.mode = SafetyState::Fault; break;
    case SupervisorState::EmergencyStop: c.mode = SafetyState::EmergencyStop; break;
    }
}

} // namespace

DemoScenario::Script DemoScenario::scriptAt(double tau)
{
    Script s;
    if (tau < 2.0) {
        s.mu = kStartMu;
        s.step = ProcedureStep::SetTargetAndEntry;
        s.mode = SupervisorState::Ready;
    } else if (tau < 6.0) {
        s.mu = smooth(kStartMu, kAlignedMu, 2.0, 6.0, tau);
        s.step = ProcedureStep::Align;
        s.mode = SupervisorState::Align;
    } else if (tau < 14.0) {
        s.mu = kAlignedMu;
        s.depth = ramp(0.0, 0.024, 7.0, 14.0, tau);
        s.step = ProcedureStep::Insert;
        s.mode = SupervisorState::Insert;
        s.pass = 1;
    } else if (tau < 16.5) {
        s.mu = kAlignedMu;
        s.depth = 0.024;
        s.step = ProcedureStep::Check;
        s.mode = SupervisorState::Clutch;
        s.pass = 1;
    } else if (tau < 20.0) {
        s.mu = smooth(kAlignedMu, Vec3::Zero(), 16.5, 20.0, tau);
        s.depth = 0.024;
        s.step = ProcedureStep::Steer;
        s.mode = SupervisorState::Steer;
        s.pass = 1;
    } else if (tau < 27.0) {
        s.depth = ramp(0.024, 0.040, 20.0, 27.0, tau);
        s.step = ProcedureStep::Insert;
        s.mode = SupervisorState::Insert;
        s.pass = 2;
    } else if (tau < 29.0) {
        s.depth = 0.040;
        s.step = ProcedureStep::Check;
        s.mode = SupervisorState::Clutch;
        s.pass = 2;
    } else if (tau < 34.0) {
        s.depth = ramp(0.040, 0.0, 29.0, 34.0, tau);
        s.step = ProcedureStep::Retract;
        s.mode = SupervisorState::Retract;
        s.pass = 2;
    } else {
        s.step = ProcedureStep::Done;
        s.mode = SupervisorState::Ready;
        s.pass = 2;
    }
    return s;
}

DemoScenario::DemoScenario(const MasterGeometry& master, const SlaveGeometry& slave, const sim::PhantomParams& phantom)
    : master_(master), slave_(slave), phantom_(PhantomGeometry::fromParams(phantom)), phantomParams_(phantom),
      tissue_(phantom), noise_(phantom.noiseRms, 0x6e6565646c65ull)
{
    slave_.finalize();
    resetCycle();
    state_.status.backend = tr("demo: synthetic trajectory, no rig");
    state_.status.loop = LoopView{1000.0, 60e-6, 310e-6, 1.4e-3, 290e-6, 48e-6, 0, 0};
    state_.status.buses = {BusView{"master", 0.18, false, 0}, BusView{"slave", 0.23, false, 0}};
    for (std::size_t i = 0; i < kRigNodeCount; ++i) {
        NodeHealth& n = state_.status.nodes[i];
        n.nmt = NmtState::Operational;
        n.drive = static_cast<RigNode>(i) == RigNode::ForceSensor ? DriveState::Unknown : DriveState::OperationEnabled;
        n.heartbeatOk = true;
        n.heartbeatAge = 0.004 + 0.001 * static_cast<double>(i % 3);
        n.pdoAge = 0.001;
    }
    state_.forceLimit = 4.0;
    fillState(scriptAt(0.0));
}

void DemoScenario::resetCycle()
{
    tissue_.reset();
    lastDepth_ = 0;
    completed_ = 0;
    lastStep_ = ProcedureStep::SetTargetAndEntry;
    ++cycle_;
}

void DemoScenario::advanceTo(double t, std::vector<ControlSample>* samples, std::vector<SessionEvent>* events)
{
    const double dt = 1.0 / kSampleRate;
    while ((static_cast<double>(tick_) + 1.0) * dt <= t) {
        ++tick_;
        step(static_cast<double>(tick_) * dt, samples, events);
    }
    time_ = std::max(time_, t);
}

void DemoScenario::step(double t, std::vector<ControlSample>* samples, std::vector<SessionEvent>* events)
{
    const int cycle = static_cast<int>(std::floor(t / kCycle));
    if (cycle != cycle_) {
        resetCycle();
        cycle_ = cycle;
    }
    const Script s = scriptAt(t - cycle * kCycle);
    const double raw = measureForce(s, t, events);
    noteStep(s.step, t, events);
    fillState(s);
    if (samples) samples->push_back(sampleOf(s, t, raw));
}

double DemoScenario::measureForce(const Script& s, double t, std::vector<SessionEvent>* events)
{
    // Axial force from the simulator's tissue model; the sensor adds noise (tared: no bias).
    const double dt = 1.0 / kSampleRate;
    const double velocity = (s.depth - lastDepth_) / dt;
    const Vec3 down = -eulerXyz(s.mu).col(2);
    const int before = tissue_.punctureCount();
    const double force = tissue_.step(phantom_.entryPoint, down, s.depth, velocity, dt);
    for (int i = before; events && i < tissue_.punctureCount(); ++i)
        events->push_back(punctureEvent(tissue_.puncture(i), phantomParams_, t));
    const double raw = force + noise_.next();
    const double alpha = dt / (dt + 1.0 / (2 * kPi * 30.0)); // 30 Hz low-pass, as the force path's display filter
    filtered_ += alpha * (raw - filtered_);
    lastDepth_ = s.depth;
    return raw;
}

void DemoScenario::noteStep(ProcedureStep step, double t, std::vector<SessionEvent>* events)
{
    if (step == lastStep_) return;
    completed_ |= 1u << static_cast<unsigned>(lastStep_);
    if (events) {
        SessionEvent e;
        e.time = t;
        e.kind = SessionEventKind::ProcedureStep;
        e.from = static_cast<std::uint8_t>(lastStep_);
        e.to = static_cast<std::uint8_t>(step);
        e.setReason("demo script");
        events->push_back(e);
    }
    lastStep_ = step;
}

ControlSample DemoScenario::sampleOf(const Script& s, double t, double raw) const
{
    ControlSample c;
    c.time = t;
    for (int i = 0; i < 4; ++i) {
        c.masterJoint[i] = state_.master.phi[i];
        c.legLength[i] = c.legTarget[i] = state_.slave.legLength[i];
    }
    for (int i = 0; i < 3; ++i) {
        c.masterMu[i] = state_.master.mu[i];
        c.slaveMu[i] = s.mu[i];
    }
    c.handlePosition = state_.master.handlePosition;
    c.slavePlateDistance = state_.slave.plateDistance;
    c.needleDepth = c.needleDepthTarget = s.depth;
    c.forceRaw = raw;
    c.forceFiltered = filtered_;
    const Vec3 tip = needleTip(SlavePose{s.mu, state_.slave.plateDistance}, s.depth);
    c.tipPosition = {tip.x(), tip.y(), tip.z()};
    setMode(c, s.mode);
    c.step = s.step;
    c.periodError = 60e-6; // made up, as the status panel's loop numbers
    c.computeTime = 40e-6;
    return c;
}

void DemoScenario::fillState(const Script& s)
{
    const bool engaged = s.mode == SupervisorState::Align || s.mode == SupervisorState::Insert ||
                         s.mode == SupervisorState::Steer || s.mode == SupervisorState::Retract;
    fillSlave(s);
    fillMaster(s, engaged);
    fillProcedure(s, engaged);
    state_.status.state = s.mode;
    state_.status.stateReason = tr("demo script");
    state_.status.rearmAllowed = false;
}

void DemoScenario::fillSlave(const Script& s)
{
    SlaveViewState& v = state_.slave;
    v.mu = s.mu;
    v.plateDistance = slave_.plateDistanceNominal > 0 ? slave_.plateDistanceNominal : 0.080;
    v.needleDepth = s.depth;
    v.target = phantom_.targetCentre;
    v.targetSet = true;
    v.trajectoryEpoch = static_cast<std::uint32_t>(std::max(cycle_, 0));
    const SlaveInverseResult legs = solveSlaveInverse(slave_, SlavePose{s.mu, v.plateDistance});
    for (int i = 0; i < 4; ++i)
        v.legLength[i] = legs.legs[i];
    v.legLimitMask = legs.status == SlaveStatus::LegStroke && legs.failedLeg >= 0 ? (1u << legs.failedLeg) : 0;
}

void DemoScenario::fillMaster(const Script& s, bool engaged)
{
    // Orientation scaled 2:1 while engaged or ready; the clutch leaves it where it was.
    if (engaged || s.mode == SupervisorState::Ready) lastMasterMu_ = kMasterScale * s.mu;
    MasterViewState& v = state_.master;
    v.mu = lastMasterMu_;
    const MasterInverseResult ik = solveMasterInverse(master_, v.mu);
    for (int i = 0; i < 4; ++i)
        v.phi[i] = ik.phi[i];
    const double stroke = master_.handleStroke > 0 ? master_.handleStroke : 0.130;
    const double needleStroke = slave_.needleStroke > 0 ? slave_.needleStroke : 0.080;
    v.handlePosition = std::clamp(s.depth * stroke / needleStroke, 0.0, stroke);
    v.state = engaged ? MasterHandleState::Held : MasterHandleState::Free;
    v.encoderInconsistent = false;
}

void DemoScenario::fillProcedure(const Script& s, bool engaged)
{
    ProcedureViewState& p = state_.procedure;
    p.current = s.step;
    p.completedSteps = completed_;
    p.insertionPass = s.pass;
    p.engaged = engaged;
    p.clutchActive = s.mode == SupervisorState::Clutch;
    p.orientationLocked = s.mode == SupervisorState::Insert;
    p.target = phantom_.targetCentre;
    setInstruction(p, s.step);
    const Vec3 tip = needleTip(SlavePose{s.mu, state_.slave.plateDistance}, s.depth);
    const Vec3 down = -eulerXyz(s.mu).col(2);
    const double offAxis = phantom_.targetCentre.cross(down).norm();
    char buffer[200];
    std::snprintf(buffer, sizeof buffer, tr("Tip %.1f mm from the target, %.1f mm off the needle axis.").c_str(),
                  (phantom_.targetCentre - tip).norm() * 1e3, offAxis * 1e3);
    p.measurement = s.depth > 0 ? std::string(buffer) : std::string();
}

} // namespace ns::ui
