#include "core/control/teleoperation.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace ns {
namespace {

// Targets are clamped a hair inside the limits so that the IK's strict checks accept them.
constexpr double kInside = 1.0 - 1e-9;

using AngleAxis = Eigen::AngleAxisd;

/// Angle of a rotation matrix, accurate for small angles too (atan2 of the skew and symmetric parts).
double rotationAngle(const Mat3& r)
{
    const Vec3 skew(r(2, 1) - r(1, 2), r(0, 2) - r(2, 0), r(1, 0) - r(0, 1));
    return std::atan2(0.5 * skew.norm(), 0.5 * (r.trace() - 1.0));
}

Mat3 scaledRotation(const Mat3& r, double factor)
{
    const AngleAxis aa(r);
    if (!(aa.angle() > 1e-15)) return Mat3::Identity();
    return AngleAxis(aa.angle() * factor, aa.axis()).toRotationMatrix();
}

/// Rotation from a toward b by fraction f of the way (geodesic).
Mat3 interpolate(const Mat3& a, const Mat3& b, double f)
{
    return a * scaledRotation(a.transpose() * b, f);
}

bool masterUsable(const TeleopInput& in)
{
    return in.masterValid && in.masterMu.allFinite() && std::isfinite(in.handlePosition);
}

/// The needle depth asked for in `mode`: Insert follows the handle's travel since the index
/// (scaled), Retract backs out at the retract speed, the others hold `depth` (m).
double requestedDepth(TeleopMode mode, const TeleopConfig& config, double handleTravel, double depthIndex, double depth,
                      double period)
{
    switch (mode) {
    case TeleopMode::Insert: return depthIndex + handleTravel / config.insertionScale;
    case TeleopMode::Retract: return std::max(0.0, depth - config.retractSpeed * period);
    default: return depth;
    }
}

/// The slave orientation the master asks for: the master's rotation since its index, scaled down
/// by the motion scale, applied to the slave's index.
Mat3 followedRotation(const Mat3& master, const Mat3& masterIndex, const Mat3& slaveIndex, double orientationScale)
{
    const Mat3 masterDelta = master * masterIndex.transpose();
    return scaledRotation(masterDelta, 1.0 / orientationScale) * slaveIndex;
}

/// Limits the step from `from` to `to` to maxStep (rad) along the geodesic; true when it did.
bool limitRotationStep(const Mat3& from, Mat3& to, double maxStep)
{
    const double step = rotationAngle(from.transpose() * to);
    if (!(step > maxStep)) return false;
    to = interpolate(from, to, maxStep / step);
    return true;
}

/// The depth within the stroke, then within maxStep (m) of `current`; clamps flagged.
double limitDepth(double depth, double current, double stroke, double maxStep, std::uint16_t& clamps)
{
    if (depth < 0 || depth > stroke) {
        depth = std::clamp(depth, 0.0, stroke);
        clamps |= kClampStroke;
    }
    if (std::abs(depth - current) > maxStep) {
        depth = current + std::copysign(maxStep, depth - current);
        clamps |= kClampInsertionRate;
    }
    return depth;
}

/// The legs the IK put beyond their stroke (bit i: leg i); all four when none is (the IK failed
/// for another reason).
std::uint8_t legsOutOfStroke(const SlaveGeometry& slave, const SlaveInverseResult& ik)
{
    std::uint8_t mask = 0;
    for (int i = 0; i < 4; ++i) {
        if (ik.legs[i] < slave.legMin || ik.legs[i] > slave.legMax) mask = static_cast<std::uint8_t>(mask | (1u << i));
    }
    return mask == 0 ? std::uint8_t{0x0f} : mask;
}

struct FeasibleRotation {
    Mat3 rotation;
    SlaveInverseResult ik;
};

/// The farthest orientation from `current` toward `wanted` that the slave IK accepts (bisection,
/// 12 halvings); `current` itself (with its IK) when none is.
FeasibleRotation feasiblePartOfTheWay(const SlaveGeometry& slave, const SlavePose& target, const Mat3& current,
                                      const Mat3& wanted)
{
    double lo = 0, hi = 1;
    FeasibleRotation best{current, solveSlaveInverse(slave, target)};
    for (int k = 0; k < 12; ++k) {
        const double mid = 0.5 * (lo + hi);
        const Mat3 trial = interpolate(current, wanted, mid);
        SlavePose p;
        p.mu = eulerXyzFromMatrix(trial);
        p.d = target.d;
        const SlaveInverseResult t = solveSlaveInverse(slave, p);
        if (t.status == SlaveStatus::Ok) {
            lo = mid;
            best = {trial, t};
        } else {
            hi = mid;
        }
    }
    return best;
}

} // namespace

const char* toString(TeleopMode m)
{
    switch (m) {
    case TeleopMode::Disengaged: return "disengaged";
    case TeleopMode::Align: return "align";
    case TeleopMode::Insert: return "insert";
    case TeleopMode::Steer: return "steer";
    case TeleopMode::Clutch: return "clutch";
    case TeleopMode::Retract: return "retract";
    }
    return "unknown";
}

const char* toString(EngageRefusal r)
{
    switch (r) {
    case EngageRefusal::None: return "none";
    case EngageRefusal::Misaligned: return "master not aligned with the slave";
    case EngageRefusal::MasterInvalid: return "master pose not valid";
    case EngageRefusal::BadMode: return "engage only into align or insert";
    case EngageRefusal::SlaveInfeasible: return "slave pose outside its workspace";
    }
    return "unknown";
}

Teleoperation::Teleoperation(const TeleopConfig& config, const SlaveGeometry& slave, double period)
    : config_(config), slave_(slave), period_(period)
{
    target_.d = slave_.plateDistanceNominal;
}

Mat3 Teleoperation::masterImageOf(const Mat3& slaveRotation) const
{
    return scaledRotation(slaveRotation, config_.orientationScale);
}

double Teleoperation::alignmentError(const Vec3& masterMu, const SlavePose& slave) const
{
    return rotationAngle(eulerXyz(masterMu).transpose() * masterImageOf(eulerXyz(slave.mu)));
}

void Teleoperation::index(const TeleopInput& in)
{
    masterIndex_ = eulerXyz(in.masterMu);
    slaveIndex_ = targetRotation_;
    handleIndex_ = in.handlePosition;
    depthIndex_ = depth_;
    indexed_ = true;
}

EngageResult Teleoperation::engage(TeleopMode mode, const TeleopInput& in, const SlavePose& slaveMeasured,
                                   double needleDepth)
{
    EngageResult r;
    if (mode != TeleopMode::Align && mode != TeleopMode::Insert) {
        r.refusal = EngageRefusal::BadMode;
        return r;
    }
    if (!in.masterValid || !in.masterMu.allFinite()) {
        r.refusal = EngageRefusal::MasterInvalid;
        return r;
    }
    r.alignmentError = alignmentError(in.masterMu, slaveMeasured);
    if (!(r.alignmentError <= config_.engageTolerance)) {
        r.refusal = EngageRefusal::Misaligned;
        return r;
    }
    const SlaveInverseResult ik = solveSlaveInverse(slave_, slaveMeasured);
    if (ik.status != SlaveStatus::Ok || !std::isfinite(needleDepth)) {
        r.refusal = EngageRefusal::SlaveInfeasible;
        return r;
    }
    target_ = slaveMeasured;
    targetRotation_ = eulerXyz(slaveMeasured.mu);
    legs_ = ik.legs;
    depth_ = std::clamp(needleDepth, 0.0, slave_.needleStroke);
    haveTarget_ = true;
    mode_ = mode;
    clutched_ = in.clutch;
    index(in);
    r.accepted = true;
    return r;
}

bool Teleoperation::setMode(TeleopMode mode, const TeleopInput& in)
{
    if (mode_ == TeleopMode::Disengaged) return false;
    if (mode != TeleopMode::Align && mode != TeleopMode::Insert && mode != TeleopMode::Steer &&
        mode != TeleopMode::Retract)
        return false;
    mode_ = mode;
    if (in.masterValid) index(in); // the new mode starts from where master and slave are now
    return true;
}

void Teleoperation::disengage()
{
    mode_ = TeleopMode::Disengaged;
    clutched_ = false;
}

Mat3 Teleoperation::clampWorkspace(const Mat3& desired, TeleopOutput& out, bool reportExcess) const
{
    Mat3 r = desired;
    const Vec3 axis = r.col(2);
    const Vec3 cross = axis.cross(Vec3::UnitZ());
    const double tilt = std::atan2(cross.norm(), axis.z());
    const double tiltLimit = slave_.tiltLimit * kInside;
    if (tilt > tiltLimit) {
        const Vec3 n = cross.norm() > 1e-12 ? Vec3(cross.normalized()) : Vec3::UnitX();
        r = AngleAxis(tilt - tiltLimit, n).toRotationMatrix() * r;
        out.clamps |= kClampTilt;
        if (reportExcess) {
            out.tiltExcess = tilt - slave_.tiltLimit;
            out.tiltRestoreAxis = n;
        }
    }
    Vec3 mu = eulerXyzFromMatrix(r);
    const double rollLimit = slave_.rollLimit * kInside;
    if (std::abs(mu[2]) > rollLimit) {
        const double limit = std::copysign(rollLimit, mu[2]);
        if (reportExcess) out.rollExcess = mu[2] - std::copysign(slave_.rollLimit, mu[2]);
        mu[2] = limit;
        r = eulerXyz(mu);
        out.clamps |= kClampRoll;
    }
    if (reportExcess) out.rollAxis = r.col(2);
    return r;
}

TeleopOutput Teleoperation::update(const TeleopInput& in)
{
    TeleopOutput out;
    const bool engaged = mode_ != TeleopMode::Disengaged;
    if (engaged && in.clutch && !clutched_) clutched_ = true;
    if (engaged && !in.clutch && clutched_) {
        clutched_ = false;
        if (in.masterValid) index(in); // re-index on release: no jump
    }
    out.mode = mode();
    out.alignmentError = in.masterMu.allFinite() ? alignmentError(in.masterMu, target_) : 0.0;

    // What the operator asks for in this mode (clutched or disengaged: the slave holds).
    Mat3 desired = targetRotation_;
    double depth = depth_;
    double rate = config_.alignAngularRate;
    if (engaged && !clutched_) {
        if (!masterUsable(in)) {
            out.clamps |= kClampMasterInvalid;
        } else {
            depth = requestedDepth(mode_, config_, in.handlePosition - handleIndex_, depthIndex_, depth_, period_);
            if (mode_ == TeleopMode::Align || mode_ == TeleopMode::Steer)
                desired = followedRotation(eulerXyz(in.masterMu), masterIndex_, slaveIndex_, config_.orientationScale);
            if (mode_ == TeleopMode::Steer) rate = config_.steerAngularRate;
        }
    }

    // Orientation: workspace clamp, rate limit, clamp again (the geodesic may graze the cone).
    Mat3 r = clampWorkspace(desired, out, true);
    if (limitRotationStep(targetRotation_, r, rate * period_)) {
        out.clamps |= kClampAngularRate;
        TeleopOutput scratch;
        r = clampWorkspace(r, scratch, false);
    }
    depth = limitDepth(depth, depth_, slave_.needleStroke, config_.insertionRate * period_, out.clamps);

    // Legs: the slave IK decides; an infeasible pose is held back to the feasible part of the way.
    SlavePose pose;
    pose.mu = eulerXyzFromMatrix(r);
    pose.d = target_.d;
    SlaveInverseResult ik = solveSlaveInverse(slave_, pose);
    out.ikStatus = ik.status;
    out.failedLeg = ik.failedLeg;
    if (ik.status != SlaveStatus::Ok) {
        out.clamps |= kClampLegStroke;
        out.legLimitMask = legsOutOfStroke(slave_, ik);
        const FeasibleRotation feasible = feasiblePartOfTheWay(slave_, target_, targetRotation_, r);
        if (feasible.ik.status != SlaveStatus::Ok) out.clamps |= kClampIkFailed;
        r = feasible.rotation;
        pose.mu = eulerXyzFromMatrix(r);
        ik = feasible.ik;
    }
    if (ik.status == SlaveStatus::Ok || !haveTarget_) {
        targetRotation_ = r;
        target_.mu = pose.mu;
        if (ik.status == SlaveStatus::Ok) legs_ = ik.legs;
    }
    depth_ = depth;

    out.slaveTarget = target_;
    out.legTargets = legs_;
    out.needleDepthTarget = depth_;
    return out;
}

} // namespace ns
