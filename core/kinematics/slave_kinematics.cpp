#include "core/kinematics/slave_kinematics.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>

namespace ns {
namespace {

// Newton's Jacobian is refused as singular below this reciprocal condition estimate
// (angle columns scaled by the top radius, so the number is dimensionless).
constexpr double kMinNewtonRcond = 1e-10;

bool finite(const SlavePose& p)
{
    return p.mu.allFinite() && std::isfinite(p.d);
}

Vec4 legLengths(const SlaveGeometry& g, const Mat3& r, double d)
{
    Vec4 legs;
    const Vec3 centre = d * r.col(2);
    for (int i = 0; i < 4; ++i) {
        const auto k = static_cast<std::size_t>(i);
        legs[i] = (centre + r * g.topJoints[k] - g.baseJoints[k]).norm();
    }
    return legs;
}

// Workspace checks on a (finite) pose, in the order tilt, roll, distance. Roll is read from the
// canonical Euler angles (mu2 in [-90, 90] deg) so that 360 deg of roll counts as none.
SlaveStatus workspaceStatus(const SlaveGeometry& g, const SlavePose& pose, const Mat3& r)
{
    if (tiltOf(pose.mu) > g.tiltLimit) return SlaveStatus::TiltLimit;
    const Vec3 canonical = eulerXyzFromMatrix(r);
    if (std::abs(canonical[2]) > g.rollLimit) return SlaveStatus::RollLimit;
    if (pose.d < g.plateDistanceMin || pose.d > g.plateDistanceMax) return SlaveStatus::DistanceLimit;
    return SlaveStatus::Ok;
}

int firstLegOutOfStroke(const SlaveGeometry& g, const Vec4& legs)
{
    for (int i = 0; i < 4; ++i) {
        if (legs[i] < g.legMin || legs[i] > g.legMax) return i;
    }
    return -1;
}

Mat4 scaledJacobian(const SlaveGeometry& g, const Mat4& j)
{
    Mat4 s = j;
    s.leftCols<3>() /= g.topRadius;
    return s;
}

} // namespace

const char* toString(SlaveStatus s)
{
    switch (s) {
    case SlaveStatus::Ok: return "ok";
    case SlaveStatus::TiltLimit: return "tilt-limit";
    case SlaveStatus::RollLimit: return "roll-limit";
    case SlaveStatus::DistanceLimit: return "distance-limit";
    case SlaveStatus::LegStroke: return "leg-stroke";
    case SlaveStatus::NotConverged: return "not-converged";
    case SlaveStatus::NearSingular: return "near-singular";
    case SlaveStatus::InvalidInput: return "invalid-input";
    }
    return "unknown";
}

SlaveInverseResult solveSlaveInverse(const SlaveGeometry& g, const SlavePose& pose)
{
    SlaveInverseResult res;
    if (!finite(pose)) {
        res.status = SlaveStatus::InvalidInput;
        return res;
    }
    const Mat3 r = eulerXyz(pose.mu);
    res.legs = legLengths(g, r, pose.d);
    res.status = workspaceStatus(g, pose, r);
    if (res.status != SlaveStatus::Ok) return res;
    res.failedLeg = firstLegOutOfStroke(g, res.legs);
    if (res.failedLeg >= 0) res.status = SlaveStatus::LegStroke;
    return res;
}

Mat4 slaveJacobian(const SlaveGeometry& g, const SlavePose& pose)
{
    // dL_i/dq = u_i . dv_i/dq with v_i = R (d z + t_i) - b_i, u_i = v_i / L_i;
    // dR/dmu_k p = E_k x (R p) (E: Euler rates -> angular velocity), dv_i/dd = R z.
    const Mat3 r = eulerXyz(pose.mu);
    const Mat3 e = eulerXyzRateMatrix(pose.mu);
    Mat4 j;
    for (int i = 0; i < 4; ++i) {
        const auto k = static_cast<std::size_t>(i);
        const Vec3 w = r * (pose.d * Vec3::UnitZ() + g.topJoints[k]);
        const Vec3 v = w - g.baseJoints[k];
        const double len = v.norm();
        const Vec3 u = len > 0 ? Vec3(v / len) : Vec3::Zero();
        for (int c = 0; c < 3; ++c)
            j(i, c) = u.dot(e.col(c).cross(w));
        j(i, 3) = u.dot(r.col(2));
    }
    return j;
}

double slaveConditionNumber(const SlaveGeometry& g, const Mat4& jacobian)
{
    const Eigen::JacobiSVD<Mat4> svd(scaledJacobian(g, jacobian));
    const Vec4& s = svd.singularValues();
    if (!(s[3] > 0)) return std::numeric_limits<double>::infinity();
    return s[0] / s[3];
}

SlaveForwardResult solveSlaveForward(const SlaveGeometry& g, const Vec4& legs, SlaveFkState& state, int maxIterations,
                                     double tolerance)
{
    SlaveForwardResult res;
    if (!legs.allFinite() || (legs.array() <= 0).any() || maxIterations < 0 || !(tolerance > 0)) {
        res.status = SlaveStatus::InvalidInput;
        return res;
    }

    SlavePose home;
    home.d = g.plateDistanceNominal;
    const bool warm = state.valid && finite(state.previous);

    // One Newton run from `start`; returns true on convergence (res filled either way).
    const auto newton = [&](const SlavePose& start, int budget) {
        SlavePose q = start;
        for (int it = 0;; ++it) {
            const Mat3 r = eulerXyz(q.mu);
            const Vec4 err = legLengths(g, r, q.d) - legs;
            res.pose = q;
            res.residual = err.cwiseAbs().maxCoeff();
            if (!std::isfinite(res.residual)) {
                res.status = SlaveStatus::NotConverged;
                return false;
            }
            if (res.residual <= tolerance) {
                res.status = SlaveStatus::Ok;
                return true;
            }
            if (it >= budget) {
                res.status = SlaveStatus::NotConverged;
                return false;
            }
            const Mat4 j = slaveJacobian(g, q);
            const Eigen::PartialPivLU<Mat4> lu(scaledJacobian(g, j));
            if (!(lu.rcond() > kMinNewtonRcond)) {
                res.status = SlaveStatus::NearSingular;
                return false;
            }
            // Solve on the scaled columns, then undo the scaling of the angle unknowns.
            Vec4 step = lu.solve(err);
            step.head<3>() /= g.topRadius;
            q.mu -= step.head<3>();
            q.d -= step[3];
            ++res.iterations;
        }
    };

    bool ok = newton(warm ? state.previous : home, maxIterations);
    if (warm && (!ok || !(res.pose.d > 0))) {
        // The previous pose may be far from this one (a jump, a fault) and Newton may have failed
        // or landed on the mirror branch below the base plate (d < 0, never physical): from home.
        const int used = res.iterations;
        res.iterations = 0;
        ok = newton(home, maxIterations);
        res.iterations += used;
    }
    if (!ok) return res;

    // Canonical angles: mu2 in [-90, 90] deg, all wrapped to [-180, 180).
    const Mat3 r = eulerXyz(res.pose.mu);
    res.pose.mu = eulerXyzFromMatrix(r);
    res.conditionNumber = slaveConditionNumber(g, slaveJacobian(g, res.pose));
    state.previous = res.pose;
    state.valid = true;

    if (!(res.conditionNumber <= kSlaveNearSingularCondition)) {
        res.status = SlaveStatus::NearSingular;
        return res;
    }
    res.status = workspaceStatus(g, res.pose, r);
    if (res.status != SlaveStatus::Ok) return res;
    res.failedLeg = firstLegOutOfStroke(g, legs);
    if (res.failedLeg >= 0) res.status = SlaveStatus::LegStroke;
    return res;
}

Vec3 needleTip(const SlavePose& pose, double depth)
{
    return -depth * eulerXyz(pose.mu).col(2);
}

Vec3 topJointWorld(const SlaveGeometry& g, const SlavePose& pose, int i)
{
    const Mat3 r = eulerXyz(pose.mu);
    return pose.d * r.col(2) + r * g.topJoints[static_cast<std::size_t>(i)];
}

} // namespace ns
