#include "core/session/synthetic_session.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

namespace ns {

namespace {

// Fractions of the duration at which the steps begin.
constexpr double kAlignAt = 0.05, kInsertAt = 0.25, kCheckAt = 0.60, kClutchAt = 0.615, kClutchEnd = 0.63,
                 kFaultAt = 0.64, kFaultEnd = 0.66, kSteerAt = 0.68, kDoneAt = 0.92;

// Phantom of the default configuration (N, mm): skin then gelatin, almond-shaped target.
constexpr double kSkinK1 = 0.15, kSkinK2 = 0.02, kSkinPuncture = 1.6, kSkinCutting = 0.35;
constexpr double kGelCutting = 0.18, kGelFriction = 0.006;
constexpr double kCapK1 = 0.9, kCapK2 = 0.1, kCapPuncture = 3.0, kCapCutting = 0.9;
constexpr double kBiasN = 0.02, kNoiseN = 0.005;
constexpr double kEncoderStep = 2 * kPi / 131072;

double minimumJerk(double s)
{
    s = std::clamp(s, 0.0, 1.0);
    return s * s * s * (10 - 15 * s + 6 * s * s);
}

// Depth (mm) at which k1 x + k2 x^2 reaches f.
double depthForForce(double k1, double k2, double f)
{
    return (-k1 + std::sqrt(k1 * k1 + 4 * k2 * f)) / (2 * k2);
}

double quantiseTo(double v, double step)
{
    return std::round(v / step) * step;
}

std::array<double, 3> needleDirection(double a, double b)
{
    return {-std::cos(a) * std::sin(b), std::sin(a), -std::cos(a) * std::cos(b)};
}

// The milestones of SyntheticProcedure::reachMilestone, in order.
constexpr std::array<double, 9> kMilestoneAt = {kAlignAt, kInsertAt, kCheckAt, kClutchAt, kClutchEnd,
                                                kFaultAt, kFaultEnd, kSteerAt, kDoneAt};

/// Leg length (m) of the leg at angle phi about the axis, for tilts a, b and a roll.
double legLength(double a, double b, double roll, double phi)
{
    return 0.080 / (std::cos(a) * std::cos(b)) + 0.040 * (std::sin(a) * std::cos(phi) + std::sin(b) * std::sin(phi)) +
           0.002 * roll * std::sin(2 * phi);
}

/// The slave: tilts a, b (measured, encoder-quantised) and aCmd, bCmd (commanded), the legs,
/// the needle depth (m) and its target, and the tip.
void writeSlave(ControlSample& s, double a, double b, double aCmd, double bCmd, double roll, double depth,
                double depthTarget)
{
    s.slaveMu = {a, b, roll};
    s.slavePlateDistance = 0.080;
    s.needleDepth = depth;
    s.needleDepthTarget = depthTarget;
    for (int i = 0; i < 4; ++i) {
        const double phi = kPi / 6 + i * kPi / 2;
        s.legLength[static_cast<std::size_t>(i)] = quantiseTo(legLength(a, b, roll, phi), 1e-6);
        s.legTarget[static_cast<std::size_t>(i)] = legLength(aCmd, bCmd, roll, phi);
    }
    const auto dir = needleDirection(a, b);
    for (std::size_t k = 0; k < 3; ++k)
        s.tipPosition[k] = dir[k] * depth;
}

/// The master at twice the slave's angles, its joints quantised to the encoders' steps.
void writeMaster(ControlSample& s, double a, double b, double roll)
{
    s.masterMu = {2 * a, 2 * b, 2 * roll};
    for (int i = 0; i < 4; ++i) {
        const double phi = i * kPi / 2;
        const double q = 0.9 + s.masterMu[0] * std::cos(phi) + s.masterMu[1] * std::sin(phi) + 0.5 * s.masterMu[2];
        s.masterJoint[static_cast<std::size_t>(i)] = quantiseTo(q, kEncoderStep);
    }
}

} // namespace

SyntheticProcedure::SyntheticProcedure(SyntheticOptions options) : options_(options)
{
    options_.seconds = std::max(options_.seconds, 1.0);
    options_.rateHz = std::clamp(options_.rateHz, 10.0, 100000.0);
    total_ = static_cast<std::uint64_t>(std::llround(options_.seconds * options_.rateHz));
    rng_ = options_.seed * 0x9E3779B97F4A7C15ull + 0x1234567ull;
    plan_.valid = true;
    plan_.entry = {0, 0, 0};
    plan_.target = {0.004, -0.003, -0.040};
    plan_.targetRadius = 0.002;
    const double len = std::sqrt(plan_.target[0] * plan_.target[0] + plan_.target[1] * plan_.target[1] +
                                 plan_.target[2] * plan_.target[2]);
    const std::array<double, 3> u = {plan_.target[0] / len, plan_.target[1] / len, plan_.target[2] / len};
    finalA_ = std::asin(u[1]);
    finalB_ = std::atan2(-u[0], -u[2]);
    alignA_ = finalA_ + 0.9 * kPi / 180;
    alignB_ = finalB_ - 0.7 * kPi / 180;
    finalDepth_ = len - 0.0004;
    insertDepth_ = 0.75 * len;
    skinPunctureDepth_ = 1e-3 * depthForForce(kSkinK1, kSkinK2, kSkinPuncture);
    capsuleSurfaceDepth_ = len - 0.0045;
    capsulePunctureDepth_ = capsuleSurfaceDepth_ + 1e-3 * depthForForce(kCapK1, kCapK2, kCapPuncture);
    last_.mode = SafetyState::Ready;
    pushEvent(0, SessionEventKind::StateTransition, static_cast<std::uint8_t>(SafetyState::Booting),
              static_cast<std::uint8_t>(SafetyState::Ready), "rig operational: all 11 nodes in OPERATIONAL");
    char buf[120];
    std::snprintf(buf, sizeof(buf), "target set: almond centre (%.1f, %.1f, %.1f) mm", 1e3 * plan_.target[0],
                  1e3 * plan_.target[1], 1e3 * plan_.target[2]);
    pushEvent(0, SessionEventKind::Note, 0, 0, buf);
}

double SyntheticProcedure::gaussian()
{
    const auto uniform = [this] {
        rng_ += 0x9E3779B97F4A7C15ull;
        std::uint64_t z = rng_;
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        z ^= z >> 31;
        return (static_cast<double>(z >> 11) + 0.5) * (1.0 / 9007199254740992.0);
    };
    return std::sqrt(-2 * std::log(uniform())) * std::cos(2 * kPi * uniform());
}

void SyntheticProcedure::pushEvent(double t, SessionEventKind kind, std::uint8_t from, std::uint8_t to,
                                   const char* reason, double v0, double v1)
{
    SessionEvent e;
    e.time = t;
    e.kind = kind;
    e.from = from;
    e.to = to;
    e.value = {v0, v1};
    e.setReason(reason);
    events_.push_back(e);
}

double SyntheticProcedure::depthAt(double t) const
{
    const double T = options_.seconds;
    if (t < kInsertAt * T) return 0;
    if (t < kCheckAt * T) return insertDepth_ * minimumJerk((t - kInsertAt * T) / ((kCheckAt - kInsertAt) * T));
    if (t < kSteerAt * T) return insertDepth_;
    return insertDepth_ + (finalDepth_ - insertDepth_) * minimumJerk((t - kSteerAt * T) / ((kDoneAt - kSteerAt) * T));
}

void SyntheticProcedure::anglesAt(double t, double& a, double& b) const
{
    const double T = options_.seconds;
    if (t < kAlignAt * T) {
        a = b = 0;
    } else if (t < kSteerAt * T) {
        const double s = minimumJerk((t - kAlignAt * T) / ((kInsertAt - kAlignAt) * T));
        a = alignA_ * s;
        b = alignB_ * s;
    } else {
        const double s = minimumJerk((t - kSteerAt * T) / ((kDoneAt - kSteerAt) * T * 0.8));
        a = alignA_ + (finalA_ - alignA_) * s;
        b = alignB_ + (finalB_ - alignB_) * s;
    }
}

void SyntheticProcedure::timeCycle(ControlSample& s, double tNominal, double dt)
{
    // Loop timing: wake-up lateness ~0.1 ms median with rare hypervisor spikes of 1-4 ms.
    // A late cycle makes the next ones late too until the loop has caught up with its schedule.
    double lateness = 1e-4 * std::exp(0.5 * gaussian());
    if (index_ % 1777 == 0) lateness += 1e-3 * (1 + 3 * std::fabs(std::sin(0.37 * static_cast<double>(index_))));
    lateness = std::max(lateness, last_.periodError - dt + last_.computeTime);
    s.periodError = lateness;
    s.computeTime = 6e-5 + 8e-6 * std::fabs(gaussian());
    s.time = tNominal + lateness;
}

void SyntheticProcedure::setMode(double time, SafetyState to, const char* reason)
{
    pushEvent(time, SessionEventKind::StateTransition, static_cast<std::uint8_t>(mode_), static_cast<std::uint8_t>(to),
              reason);
    mode_ = to;
}

void SyntheticProcedure::setStep(double time, ProcedureStep to, const char* reason)
{
    pushEvent(time, SessionEventKind::ProcedureStep, static_cast<std::uint8_t>(step_), static_cast<std::uint8_t>(to),
              reason);
    step_ = to;
}

void SyntheticProcedure::reachMilestone(int milestone, double time)
{
    switch (milestone) {
    case 0:
        setStep(time, ProcedureStep::Align, "target confirmed by the operator");
        setMode(time, SafetyState::Align, "operator selected align mode");
        break;
    case 1:
        setStep(time, ProcedureStep::Insert, "needle axis within 1.2 deg of the planned line");
        setMode(time, SafetyState::Insert, "operator selected insert mode");
        break;
    case 2:
        setStep(time, ProcedureStep::Check, "planned insertion depth reached; imaging check");
        setMode(time, SafetyState::Ready, "insertion paused for the check");
        break;
    case 3:
        pushEvent(time, SessionEventKind::OperatorAction, 0, 1, "clutch pressed: master repositioned");
        teleopMode_ = 4; // TeleopMode::Clutch
        break;
    case 4:
        pushEvent(time, SessionEventKind::OperatorAction, 1, 0, "clutch released");
        teleopMode_ = 0;
        break;
    case 5:
        pushEvent(time, SessionEventKind::Fault, 0, 3, "force-sensor heartbeat late: 34 ms > 30 ms (node 0x16)", 0.034,
                  0.030);
        setMode(time, SafetyState::Fault, "fault: force-sensor heartbeat timeout");
        break;
    case 6:
        pushEvent(time, SessionEventKind::FaultCleared, 3, 0, "heartbeats regular for 1 s; operator acknowledged");
        setMode(time, SafetyState::Ready, "fault cleared by the operator");
        break;
    case 7:
        setStep(time, ProcedureStep::Steer, "check done: steer towards the target");
        setMode(time, SafetyState::Steer, "operator selected steer mode");
        break;
    case 8: {
        const double dx = last_.tipPosition[0] - plan_.target[0], dy = last_.tipPosition[1] - plan_.target[1],
                     dz = last_.tipPosition[2] - plan_.target[2];
        char buf[120];
        std::snprintf(buf, sizeof(buf), "target reached: tip %.2f mm from the target centre",
                      1e3 * std::sqrt(dx * dx + dy * dy + dz * dz));
        setStep(time, ProcedureStep::Done, buf);
        setMode(time, SafetyState::Ready, "procedure done");
        break;
    }
    default: break;
    }
}

double SyntheticProcedure::needleForce(double depth, double time)
{
    // Skin tenting then puncture, friction in gelatin, capsule puncture.
    const double dmm = 1e3 * depth;
    if (!skinPunctured_) {
        const double f = kSkinK1 * dmm + kSkinK2 * dmm * dmm;
        peakForce_ = std::max(peakForce_, f);
        if (depth >= skinPunctureDepth_) {
            skinPunctured_ = true;
            char buf[120];
            std::snprintf(buf, sizeof(buf), "skin punctured: force drop after a %.2f N peak at %.1f mm", peakForce_,
                          dmm);
            pushEvent(time, SessionEventKind::Puncture, 0, 1, buf, peakForce_, depth);
            peakForce_ = 0;
        }
        return f;
    }
    const double inside = dmm - 1e3 * skinPunctureDepth_;
    double f = kSkinCutting * std::exp(-inside / 2.0) + kGelCutting + kGelFriction * inside;
    const double intoCapsule = dmm - 1e3 * capsuleSurfaceDepth_;
    if (intoCapsule > 0 && !capsulePunctured_) {
        f += kCapK1 * intoCapsule + kCapK2 * intoCapsule * intoCapsule;
        peakForce_ = std::max(peakForce_, f);
        if (depth >= capsulePunctureDepth_) {
            capsulePunctured_ = true;
            char buf[120];
            std::snprintf(buf, sizeof(buf), "target capsule punctured: force drop after a %.2f N peak at %.1f mm",
                          peakForce_, dmm);
            pushEvent(time, SessionEventKind::Puncture, 1, 2, buf, peakForce_, depth);
        }
    } else if (capsulePunctured_) {
        f += kCapCutting * std::exp(-(dmm - 1e3 * capsulePunctureDepth_) / 1.5);
    }
    return f;
}

ControlSample SyntheticProcedure::next()
{
    const double T = options_.seconds;
    const double dt = 1.0 / options_.rateHz;
    const double t = static_cast<double>(index_) * dt;
    ++index_;
    ControlSample s;
    timeCycle(s, t, dt);

    // Procedure milestones (step, supervisor mode, events) in order, at most one per cycle.
    if (nextMilestone_ < static_cast<int>(kMilestoneAt.size()) &&
        t >= kMilestoneAt[static_cast<std::size_t>(nextMilestone_)] * T) {
        reachMilestone(nextMilestone_++, s.time);
    }
    s.mode = mode_;
    s.teleopMode = teleopMode_;
    s.step = step_;

    // Slave pose: commanded leads measured by the drives' 5 ms lag.
    double a = 0, b = 0, aCmd = 0, bCmd = 0;
    anglesAt(t, a, b);
    anglesAt(t + 0.005, aCmd, bCmd);
    const double roll = 0.02 * std::sin(2 * kPi * t / T);
    const double depth = quantiseTo(depthAt(t), 1e-6);
    writeSlave(s, a, b, aCmd, bCmd, roll, depth, depthAt(t + 0.005));

    // Master: 2:1 motion scaling, encoder-quantised joints, a consistent redundant chain.
    writeMaster(s, a, b, roll);
    s.masterResidual = std::fabs(2e-9 * gaussian());
    s.fkIterations = static_cast<std::uint8_t>(2 + (std::fabs(a - last_.slaveMu[0]) > 2e-6 ? 1 : 0));
    s.fkStatus = 0;
    s.handlePosition = quantiseTo(1.5 * depth, 5e-6);

    const double f = needleForce(depth, s.time);
    s.forceRaw = f + kBiasN + kNoiseN * gaussian();
    const double alpha = 1 - std::exp(-2 * kPi * 30 * dt);
    filtered_ += alpha * ((s.forceRaw - kBiasN) - filtered_);
    s.forceFiltered = filtered_;
    s.handleForceCommand = std::clamp(1.0 * filtered_, -5.0, 5.0);
    for (int i = 0; i < 4; ++i) {
        s.masterTorqueCommand[static_cast<std::size_t>(i)] =
            0.02 * std::sin(s.masterJoint[static_cast<std::size_t>(i)]) + (i == 0 ? 0.01 * s.handleForceCommand : 0);
    }
    s.clampFlags = static_cast<std::uint16_t>(std::fabs(aCmd - a) > 2e-4 ? 1 : 0);
    last_ = s;
    return s;
}

std::size_t SyntheticProcedure::popEvents(std::span<SessionEvent> out)
{
    std::size_t n = 0;
    while (n < out.size() && !events_.empty()) {
        out[n++] = events_.front();
        events_.pop_front();
    }
    return n;
}

SessionResult SyntheticProcedure::result() const
{
    SessionResult r;
    r.valid = index_ > 0;
    const double dx = last_.tipPosition[0] - plan_.target[0], dy = last_.tipPosition[1] - plan_.target[1],
                 dz = last_.tipPosition[2] - plan_.target[2];
    r.tipToTargetDistance = std::sqrt(dx * dx + dy * dy + dz * dz);
    r.targetReached = r.tipToTargetDistance <= plan_.targetRadius;
    r.finalDepth = last_.needleDepth;
    return r;
}

std::size_t SyntheticSource::pop(std::span<ControlSample> out)
{
    std::size_t want = out.size();
    if (maxPerPop_ > 0) want = std::min(want, maxPerPop_);
    std::size_t n = 0;
    while (n < want && !procedure_.done())
        out[n++] = procedure_.next();
    return n;
}

std::size_t SyntheticSource::pop(std::span<SessionEvent> out)
{
    return procedure_.popEvents(out);
}

} // namespace ns
