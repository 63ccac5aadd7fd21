#pragma once
// Master kinematics (KINEMATICS.md): per-chain closed-form IK, forward kinematics by Newton /
// Gauss-Newton on the linear chain constraint g (the paper's eq. (8) with its lost component
// restored), the Jacobian, conditioning and the redundant-actuation torque map.
// Real-time safe: no allocation, no exceptions. Angles in rad, torques in N m.
#include "core/kinematics/master_geometry.hpp"
#include "core/kinematics/rotations.hpp"

#include <Eigen/Core>
#include <array>
#include <cstdint>

namespace ns {

using Vec4 = Eigen::Vector4d;
using Mat43 = Eigen::Matrix<double, 4, 3>;

enum class MasterIkStatus : std::uint8_t { Ok, Unreachable, InvalidInput };
enum class MasterFkStatus : std::uint8_t { Converged, NotConverged, NearSingular, BranchMismatch, InvalidInput };
const char* toString(MasterIkStatus s);
const char* toString(MasterFkStatus s);

struct MasterInverseResult {
    Vec4 phi = Vec4::Zero();      ///< actuated base joint angles phi1 of chains 1..4, wrapped to [-pi, pi)
    MasterIkStatus status = MasterIkStatus::InvalidInput;
    int failedChain = -1;         ///< first unreachable chain (0..3), -1 if none
};

/// Orientation (x-y-z Euler mu) -> the four actuated angles, on each chain's configured branch.
MasterInverseResult solveMasterInverse(const MasterGeometry& g, const Vec3& mu);

enum class MasterFkChains : std::uint8_t { Three, Four }; ///< square Newton on chains 1-3, or Gauss-Newton on all four

struct MasterFkOptions {
    MasterFkChains chains = MasterFkChains::Four;
    int maxIterations = 20;
    double tolerance = 1e-12;          ///< on the Euler-angle step, rad
    double singularConditionLimit = 1e3;
    double residualFaultThreshold = deg2rad(0.5); ///< redundant-chain consistency, see residual
};

/// Warm-start memory and scratch for the tracker; one per device, owned by the caller.
struct MasterFkState {
    Vec3 previous = Vec3::Zero();   ///< last accepted pose
    Vec3 previous2 = Vec3::Zero();  ///< the one before (linear prediction)
    int history = 0;                ///< number of valid entries (0, 1, 2)
    void reset() { history = 0; }
};

struct MasterForwardResult {
    Vec3 mu = Vec3::Zero();   ///< platform orientation, x-y-z Euler angles
    double residual = 0;      ///< redundant-chain inconsistency: RMS of g over all four chains at mu, rad-equivalent
    int iterations = 0;
    double conditionNumber = 0; ///< of the Jacobian used in the solve
    MasterFkStatus status = MasterFkStatus::InvalidInput;
    bool encoderInconsistent = false; ///< residual above options.residualFaultThreshold
};

/// Forward kinematics from the four joint angles phi1 (rad). Starts from state (prediction from
/// the last two poses) or from home when state is empty; updates state only on Converged.
MasterForwardResult solveMasterForward(const MasterGeometry& g, const Vec4& phi, MasterFkState& state,
                                       const MasterFkOptions& options = {});
/// Same, from an explicit initial guess (state untouched).
MasterForwardResult solveMasterForwardFrom(const MasterGeometry& g, const Vec4& phi, const Vec3& guess,
                                           const MasterFkOptions& options = {});

/// Chain constraints g_m(mu, phi) (linear form) and the paper's squared eq. (8) f_m, for tests.
Vec4 masterConstraints(const MasterGeometry& g, const Vec3& mu, const Vec4& phi);
Vec4 masterConstraintsPaperEq8(const MasterGeometry& g, const Vec3& mu, const Vec4& phi);

/// Velocity kinematics at a consistent (mu, phi): phiDot = J * omega (omega: platform angular
/// velocity in the base frame). Returns false near a chain singularity.
bool masterJacobian(const MasterGeometry& g, const Vec3& mu, const Vec4& phi, Mat43& jointFromOmega);
/// Condition number (2-norm) of the 4x3 Jacobian; +inf when singular.
double masterConditionNumber(const Mat43& jointFromOmega);
/// Minimum-norm joint torques tau (N m) producing the platform torque (N m, base frame):
/// platformTorque = J^T tau, tau = J (J^T J)^-1 platformTorque.
Vec4 distributePlatformTorque(const Mat43& jointFromOmega, const Vec3& platformTorque);

} // namespace ns
