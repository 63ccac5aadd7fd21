#pragma once
// Slave kinematics: pose q = (mu1, mu2, mu3, d) about the RCM <-> four leg lengths.
// R = Rx(mu1) Ry(mu2) Rz(mu3); needle axis R z; top-plate centre at d R z;
// L_i = |d R z + R t_i - b_i|. Needle tip at -depth R z. Real-time safe (no allocation).
#include "core/kinematics/rotations.hpp"
#include "core/kinematics/slave_geometry.hpp"

#include <Eigen/Core>
#include <cstdint>
#include <limits>

namespace ns {

using Vec4 = Eigen::Vector4d;
using Mat4 = Eigen::Matrix4d;

struct SlavePose {
    Vec3 mu = Vec3::Zero(); ///< rad
    double d = 0;           ///< plate distance along the axis, m
};

enum class SlaveStatus : std::uint8_t {
    Ok,
    TiltLimit,      ///< tilt beyond tiltLimit
    RollLimit,      ///< |mu3| beyond rollLimit
    DistanceLimit,  ///< d outside [plateDistanceMin, plateDistanceMax]
    LegStroke,      ///< a leg outside [legMin, legMax]
    NotConverged,   ///< forward Newton failed
    NearSingular,
    InvalidInput    ///< NaN or the like
};
const char* toString(SlaveStatus s);

struct SlaveInverseResult {
    Vec4 legs = Vec4::Zero(); ///< m
    SlaveStatus status = SlaveStatus::InvalidInput;
    int failedLeg = -1;       ///< with LegStroke: which leg (0..3)
};
/// Pose -> leg lengths (closed form) with workspace and stroke checks, in the order tilt, roll
/// (|mu3| of the canonical angles, mu2 in [-90, 90]), distance, leg stroke (first failing leg).
/// Legs are always filled when the input is finite, so a caller can show how far outside the limits a pose is.
SlaveInverseResult solveSlaveInverse(const SlaveGeometry& g, const SlavePose& pose);

struct SlaveFkState {
    SlavePose previous{};
    bool valid = false;
};
struct SlaveForwardResult {
    SlavePose pose{};
    double residual = 0; ///< max |L_i(pose) - L_i|, m
    int iterations = 0;
    double conditionNumber = 0;
    SlaveStatus status = SlaveStatus::InvalidInput;
    int failedLeg = -1; ///< with LegStroke: which input leg (0..3) is outside the stroke
};
/// A converged forward solution whose scaled Jacobian has a larger condition number than this is
/// reported NearSingular (the default geometry stays below about 5.3 in its workspace).
constexpr double kSlaveNearSingularCondition = 1e3;
/// Leg lengths -> pose by Newton, warm-started from state (or the nominal home pose); when a
/// warm start fails (or lands on the mirror branch d <= 0) it retries once from home
/// (iterations counts both). The pose comes back with canonical angles (mu2 in [-90, 90] deg).
/// On convergence state.previous is updated (also for workspace statuses, which describe the
/// solved pose); on failure state is left unchanged. Status order: InvalidInput, NotConverged /
/// NearSingular, TiltLimit, RollLimit, DistanceLimit, LegStroke (of the input legs, failedLeg set).
SlaveForwardResult solveSlaveForward(const SlaveGeometry& g, const Vec4& legs, SlaveFkState& state,
                                     int maxIterations = 20, double tolerance = 1e-13);

/// dL/dq (rows legs, columns mu1, mu2, mu3, d) at a pose.
Mat4 slaveJacobian(const SlaveGeometry& g, const SlavePose& pose);
/// Condition number of the Jacobian with the angle columns scaled by the top radius.
double slaveConditionNumber(const SlaveGeometry& g, const Mat4& jacobian);

/// Needle tip position (base frame, m) for a depth past the RCM (positive into the body).
Vec3 needleTip(const SlavePose& pose, double depth);
/// Top-plate joint i in the base frame.
Vec3 topJointWorld(const SlaveGeometry& g, const SlavePose& pose, int i);

} // namespace ns
