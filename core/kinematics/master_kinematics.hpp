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
    Vec4 phi = Vec4::Zero(); ///< actuated base joint angles phi1 of chains 1..4, wrapped to [-pi, pi)
    MasterIkStatus status = MasterIkStatus::InvalidInput;
    int failedChain = -1; ///< first unreachable chain (0..3), -1 if none
};

/// Per-chain constants derived from the geometry: the trigonometry of the fixed angles, so that
/// the per-cycle code evaluates no sine of a constant. Built by MasterConstants::from().
struct MasterChainConstants {
    Vec3 b1 = Vec3::UnitX(), b2 = Vec3::UnitY(), b3 = Vec3::UnitZ(); ///< columns of R0b = Rz(g01) Rx(a01); b3 = S_1
    Vec3 v = Vec3::UnitZ();                                          ///< S_3 in the platform frame: Rz(g34) Rx(a34) z
    double s12 = 1, c12 = 0, s23 = 1, c23 = 0;
    int elbow = 1;
};
struct MasterConstants {
    std::array<MasterChainConstants, 4> chains{};
    Vec4 phiHome = Vec4::Zero(); ///< IK of the home pose R = I (the continuation start)
    bool homeReachable = false;
    static MasterConstants from(const MasterGeometry& g);
};

/// Orientation (x-y-z Euler mu) -> the four actuated angles, on each chain's configured branch.
MasterInverseResult solveMasterInverse(const MasterGeometry& g, const Vec3& mu);
MasterInverseResult solveMasterInverse(const MasterConstants& k, const Vec3& mu);

enum class MasterFkChains : std::uint8_t { Three, Four }; ///< square Newton on chains 1-3, or Gauss-Newton on all four

struct MasterFkOptions {
    MasterFkChains chains = MasterFkChains::Four;
    int maxIterations = 20;
    double tolerance = 1e-12; ///< on the Euler-angle step, rad
    double singularConditionLimit = 1e3;
    /// Redundant-chain consistency limit on residual. 0.05 deg: with one redundant chain a fault on
    /// chain m shows in the residual scaled by |n_m| (n: the left null vector of J), as low as 0.06 in
    /// the default workspace, so a 3 deg fault on any chain gives an RMS residual >= 0.11 deg there.
    double residualFaultThreshold = deg2rad(0.05);
};

/// Warm-start memory and scratch for the tracker; one per device, owned by the caller.
struct MasterFkState {
    Vec3 previous = Vec3::Zero();  ///< last accepted pose
    Vec3 previous2 = Vec3::Zero(); ///< the one before (linear prediction)
    int history = 0;               ///< number of valid entries (0, 1, 2)
    void reset() { history = 0; }
    /// Records an accepted pose (shifts previous into previous2).
    void accept(const Vec3& mu)
    {
        previous2 = previous;
        previous = mu;
        history = history < 2 ? history + 1 : 2;
    }

    // Scratch: the constants of the geometry last solved for, rebuilt when the geometry changes.
    MasterGeometry cachedGeometry{};
    MasterConstants constants{};
    bool constantsValid = false;
};

struct MasterForwardResult {
    Vec3 mu = Vec3::Zero(); ///< platform orientation, x-y-z Euler angles
    /// Redundant-chain inconsistency: RMS of g over all four chains at mu, rad-equivalent: each g_m is
    /// divided by dg_m/dphi1 = det[S1, S2, S3], i.e. the joint-angle mismatch of chain m to first order.
    double residual = 0;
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
/// g_m = S_2 . S_3 - cos(alpha23); f_m is eq. (8) as printed, with R3t = Rot(X, -a34) Rot(Z, -gamma34)
/// (the paper's -gamma01 there is a typo, KINEMATICS.md). f_m = g_m(psi1) g_m(psi1 + pi).
Vec4 masterConstraints(const MasterGeometry& g, const Vec3& mu, const Vec4& phi);
Vec4 masterConstraintsPaperEq8(const MasterGeometry& g, const Vec3& mu, const Vec4& phi);
/// d g / d mu (4x3): rows (S_3 x S_2)^T E(mu), the analytic Jacobian the FK iterates with.
Mat43 masterConstraintJacobian(const MasterGeometry& g, const Vec3& mu, const Vec4& phi);

/// Velocity kinematics at a consistent (mu, phi): phiDot = J * omega (omega: platform angular
/// velocity in the base frame). Returns false near a chain singularity.
/// Row m = (S_2 x S_3)^T / det[S_1, S_2, S_3]; false when |sin psi2| of a chain is below 1e-6.
bool masterJacobian(const MasterGeometry& g, const Vec3& mu, const Vec4& phi, Mat43& jointFromOmega);
bool masterJacobian(const MasterConstants& k, const Vec3& mu, const Vec4& phi, Mat43& jointFromOmega);
/// Condition number (2-norm) of the 4x3 Jacobian; +inf when singular.
double masterConditionNumber(const Mat43& jointFromOmega);
/// Minimum-norm joint torques tau (N m) producing the platform torque (N m, base frame):
/// platformTorque = J^T tau, tau = J (J^T J)^-1 platformTorque.
Vec4 distributePlatformTorque(const Mat43& jointFromOmega, const Vec3& platformTorque);

} // namespace ns
