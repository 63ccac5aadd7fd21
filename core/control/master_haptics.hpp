#pragma once
// The master's haptics through its four joint torques (CST drives; no mode change mid-procedure):
//  - Hold (Insert, Retract, and the safety reaction "master joints hold"): a joint-space PD
//    tau_j = Kp (phi_hold - phi) - Kd phidot on each of the four joints, which holds the
//    platform's orientation while the operator pushes the handle;
//  - Wall (Align, Steer): a virtual wall at the slave's workspace limit, scaled to the master:
//    what teleoperation had to cut off (tilt / roll excess in slave space) times the orientation
//    scale is the master's penetration; the platform torque K_w pen n - B_w (omega . n) n pushes
//    back along the restoring direction n, and is distributed over the four redundant joints
//    with distributePlatformTorque (minimum norm, platformTorque = J^T tau);
//  - Free (Clutch, Disengaged): zero torque.
// Joint torques are scaled down together (direction kept) to stay within maxJointTorque.
// Real-time safe. Units: rad, N m, s.
#include "core/kinematics/master_kinematics.hpp"

#include <cstdint>

namespace ns {

enum class HapticsMode : std::uint8_t { Free, Hold, Wall };
const char* toString(HapticsMode m);

struct MasterHapticsConfig {
    double holdStiffness = 2.0;   ///< N m/rad per joint
    double holdDamping = 0.03;    ///< N m s/rad per joint
    double wallStiffness = 1.5;   ///< N m/rad (master-space penetration)
    double wallDamping = 0.02;    ///< N m s/rad along the wall normal, while penetrating
    double maxJointTorque = 0.6;  ///< N m (the drives' rated torque is 0.8 N m)
    double velocityCutoffHz = 50; ///< first-order filter on the differentiated joint angles
};

struct MasterHapticsInput {
    HapticsMode mode = HapticsMode::Free;
    Vec4 phi = Vec4::Zero(); ///< measured joint angles phi1 of the four chains, rad
    Vec3 mu = Vec3::Zero();  ///< platform orientation from the FK (for the Jacobian)
    bool fkValid = true;
    // The wall, from TeleopOutput (slave space) and the orientation scale.
    double tiltExcess = 0;
    Vec3 tiltRestoreAxis = Vec3::Zero();
    double rollExcess = 0;
    Vec3 rollAxis = Vec3::UnitZ();
    double orientationScale = 2.0;
};

struct MasterHapticsOutput {
    Vec4 torque = Vec4::Zero();         ///< N m, for RigCommand::masterJointTorque
    Vec3 platformTorque = Vec3::Zero(); ///< N m, base frame (Wall)
    bool saturated = false;             ///< torques scaled down to maxJointTorque
    bool jacobianOk = true;             ///< false: near a singularity, wall torque withheld
    bool wallActive = false;
};

class MasterHaptics {
public:
    MasterHaptics(const MasterHapticsConfig& config, const MasterGeometry& geometry, double period);

    /// The pose to hold (captured when Hold starts: on entering Insert, or by the supervisor).
    void captureHold(const Vec4& phi)
    {
        hold_ = phi;
        haveHold_ = true;
    }
    bool holding() const { return haveHold_; }
    const Vec4& holdPose() const { return hold_; }

    /// One cycle. In Hold without a captured pose, the current pose is captured first.
    MasterHapticsOutput update(const MasterHapticsInput& in);

private:
    MasterHapticsConfig config_;
    MasterConstants constants_; ///< of the geometry, built once: the wall's Jacobian evaluates no sine of a constant
    double period_;
    double alpha_ = 1;
    Vec4 hold_ = Vec4::Zero();
    bool haveHold_ = false;
    Vec4 lastPhi_ = Vec4::Zero();
    Vec4 phiDot_ = Vec4::Zero();
    Vec3 lastMu_ = Vec3::Zero();
    Vec3 omega_ = Vec3::Zero();
    bool havePrevious_ = false;
};

} // namespace ns
