#pragma once
// Slave kinematics: pose q = (mu1, mu2, mu3, d) about the RCM <-> four leg lengths.
// R = Rx(mu1) Ry(mu2) Rz(mu3); needle axis R z; top-plate centre at d R z;
// L_i = |d R z + R t_i - b_i|. Needle tip at -depth R z. Real-time safe (no allocation).
#include "core/kinematics/rotations.hpp"
#include "core/kinematics/slave_geometry.hpp"

#include <Eigen/Core>
#include <cstdint>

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
/// Pose -> leg lengths (closed form) with workspace and stroke checks. Legs are always filled
/// when the input is finite, so a caller can show how far outside the limits a pose is.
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
};
/// Leg lengths -> pose by Newton, warm-started from state (or the nominal home pose).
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
