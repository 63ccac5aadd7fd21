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

    Mat3 desired = targetRotation_;
    double depth = depth_;
    bool follow = false;
    double rate = config_.alignAngularRate;
    if (engaged && !clutched_) {
        if (!in.masterValid || !in.masterMu.allFinite() || !std::isfinite(in.handlePosition)) {
            out.clamps |= kClampMasterInvalid;
        } else {
            switch (mode_) {
            case TeleopMode::Align: follow = true; break;
            case TeleopMode::Steer:
                follow = true;
                rate = config_.steerAngularRate;
                break;
            case TeleopMode::Insert:
                depth = depthIndex_ + (in.handlePosition - handleIndex_) / config_.insertionScale;
                break;
            case TeleopMode::Retract: depth = std::max(0.0, depth_ - config_.retractSpeed * period_); break;
            default: break;
            }
            if (follow) {
                const Mat3 masterDelta = eulerXyz(in.masterMu) * masterIndex_.transpose();
                desired = scaledRotation(masterDelta, 1.0 / config_.orientationScale) * slaveIndex_;
            }
        }
    }

    // Orientation: workspace clamp, rate limit, clamp again (the geodesic may graze the cone).
    Mat3 r = clampWorkspace(desired, out, true);
    const double step = rotationAngle(targetRotation_.transpose() * r);
    const double maxStep = rate * period_;
    if (step > maxStep) {
        r = interpolate(targetRotation_, r, maxStep / step);
        out.clamps |= kClampAngularRate;
        TeleopOutput scratch;
        r = clampWorkspace(r, scratch, false);
    }

    // Depth: stroke, then rate.
    if (depth < 0 || depth > slave_.needleStroke) {
        depth = std::clamp(depth, 0.0, slave_.needleStroke);
        out.clamps |= kClampStroke;
    }
    const double maxDepthStep = config_.insertionRate * period_;
    if (std::abs(depth - depth_) > maxDepthStep) {
        depth = depth_ + std::copysign(maxDepthStep, depth - depth_);
        out.clamps |= kClampInsertionRate;
    }

    // Legs: the slave IK decides; an infeasible pose is held back to the feasible part of the way.
    SlavePose pose;
    pose.mu = eulerXyzFromMatrix(r);
    pose.d = target_.d;
    SlaveInverseResult ik = solveSlaveInverse(slave_, pose);
    out.ikStatus = ik.status;
    out.failedLeg = ik.failedLeg;
    if (ik.status != SlaveStatus::Ok) {
        out.clamps |= kClampLegStroke;
        for (int i = 0; i < 4; ++i) {
            if (ik.legs[i] < slave_.legMin || ik.legs[i] > slave_.legMax)
                out.legLimitMask = static_cast<std::uint8_t>(out.legLimitMask | (1u << i));
        }
        if (out.legLimitMask == 0) out.legLimitMask = 0x0f;
        double lo = 0, hi = 1;
        Mat3 best = targetRotation_;
        SlaveInverseResult bestIk = solveSlaveInverse(slave_, target_);
        for (int k = 0; k < 12; ++k) {
            const double mid = 0.5 * (lo + hi);
            const Mat3 trial = interpolate(targetRotation_, r, mid);
            SlavePose p;
            p.mu = eulerXyzFromMatrix(trial);
            p.d = target_.d;
            const SlaveInverseResult t = solveSlaveInverse(slave_, p);
            if (t.status == SlaveStatus::Ok) {
                lo = mid;
                best = trial;
                bestIk = t;
            } else {
                hi = mid;
            }
        }
        if (bestIk.status != SlaveStatus::Ok) out.clamps |= kClampIkFailed;
        r = best;
        pose.mu = eulerXyzFromMatrix(r);
        ik = bestIk;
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
