#pragma once
// Teleoperation: master pose and handle -> slave pose, leg lengths and needle depth, one call per
// cycle (fixed-size in and out, no allocation).
//
// Motion scaling is RELATIVE to the poses captured at engage (and at every re-index: clutch
// release, mode change), so clutching re-indexes cleanly: orientation: the master's rotation
// since the index, R_m R_m0^T, is turned into a rotation vector (axis-angle) whose angle is
// divided by the orientation scale (default 2), and applied to the slave's pose at the index:
// R_s = exp(log(R_m R_m0^T) / 2) R_s0 (base frame). Insertion: needle depth = depth0 +
// (handle - handle0) / insertion scale (default 2).
//
// Engage only when the master is aligned with the slave within a tolerance (default 5 deg):
// the error is the angle between the master's orientation and the master image of the slave
// under the same scaling from home, exp(2 log R_s); engage() reports it when refusing, and
// alignmentError() gives it every cycle for the GUI.
//
// Modes: Align (slave orientation follows, needle depth held), Insert (orientation locked,
// master joints held by master_haptics, needle depth follows the handle), Steer (needle in,
// orientation follows about the RCM with a tighter angular rate limit, depth held), Clutch
// (master free, slave holds; on release everything re-indexes), Retract (orientation locked,
// needle withdrawn at the retract speed).
//
// Limits on the slave (tilt, roll and needle stroke from SlaveGeometry; leg strokes from the
// slave IK; angular and insertion rate limits): a command outside is CLAMPED and every clamp is
// reported in TeleopOutput::clamps; what was cut off (tilt/roll excess and directions) is
// reported for the master's virtual wall.
#include "core/kinematics/rotations.hpp"
#include "core/kinematics/slave_geometry.hpp"
#include "core/kinematics/slave_kinematics.hpp"

#include <cstdint>

namespace ns {

enum class TeleopMode : std::uint8_t { Disengaged, Align, Insert, Steer, Clutch, Retract };
const char* toString(TeleopMode m);

struct TeleopConfig {
    double orientationScale = 2.0;         ///< master rotation per slave rotation
    double insertionScale = 2.0;           ///< handle travel per needle travel
    double engageTolerance = deg2rad(5);   ///< rad, master vs image of the slave
    double alignAngularRate = deg2rad(30); ///< rad/s, slave, in Align
    double steerAngularRate = deg2rad(10); ///< rad/s, slave, in Steer (needle in the body)
    double insertionRate = 0.010;          ///< m/s, needle
    double retractSpeed = 0.005;           ///< m/s, needle, in Retract
};

enum TeleopClamp : std::uint16_t {
    kClampTilt = 1u << 0,          ///< tilt beyond the slave's limit, clamped onto the cone
    kClampRoll = 1u << 1,          ///< roll beyond the limit
    kClampStroke = 1u << 2,        ///< needle depth outside [0, stroke]
    kClampAngularRate = 1u << 3,   ///< orientation change faster than the mode's rate limit
    kClampInsertionRate = 1u << 4, ///< depth change faster than the insertion rate limit
    kClampLegStroke = 1u << 5,     ///< the slave IK found a leg (or the plate distance) out of range: held back
    kClampIkFailed = 1u << 6,      ///< no feasible pose at all: slave held at the last feasible target
    kClampMasterInvalid = 1u << 7, ///< the master's pose is not valid (FK): slave held
};

struct TeleopInput {
    Vec3 masterMu = Vec3::Zero(); ///< master platform orientation (x-y-z Euler), rad, from the FK
    bool masterValid = true;      ///< FK converged this cycle
    double handlePosition = 0;    ///< m
    bool clutch = false;          ///< the clutch pedal/button is held
};

struct TeleopOutput {
    TeleopMode mode = TeleopMode::Disengaged;
    SlavePose slaveTarget{};                ///< clamped and rate limited
    Vec4 legTargets = Vec4::Zero();         ///< m, from the slave IK of slaveTarget
    double needleDepthTarget = 0;           ///< m
    std::uint16_t clamps = 0;               ///< TeleopClamp bits
    SlaveStatus ikStatus = SlaveStatus::Ok; ///< of the desired (unclamped by legs) pose
    int failedLeg = -1;
    /// With kClampLegStroke: bit i set if leg i of the desired pose is outside [legMin, legMax]
    /// (failedLeg is only the first of them); all four bits when no single leg is out (the pose
    /// was out of the workspace, e.g. the plate distance). 0 without the clamp.
    std::uint8_t legLimitMask = 0;
    double alignmentError = 0; ///< rad, master vs image of the slave (what engage checks)
    // What the limits cut off (slave space), for the master's virtual wall.
    double tiltExcess = 0;               ///< rad beyond the tilt limit (0 inside)
    Vec3 tiltRestoreAxis = Vec3::Zero(); ///< unit (base frame): rotating about it reduces the tilt
    double rollExcess = 0;               ///< rad beyond +-rollLimit (signed, 0 inside)
    Vec3 rollAxis = Vec3::UnitZ();       ///< the needle axis R z about which roll is measured
};

enum class EngageRefusal : std::uint8_t { None, Misaligned, MasterInvalid, BadMode, SlaveInfeasible };
const char* toString(EngageRefusal r);

struct EngageResult {
    bool accepted = false;
    EngageRefusal refusal = EngageRefusal::None;
    double alignmentError = 0; ///< rad, the remaining error (master space)
};

class Teleoperation {
public:
    /// period in s. The geometry provides the slave's tilt, roll and stroke limits.
    Teleoperation(const TeleopConfig& config, const SlaveGeometry& slave, double period);

    /// Engages in mode Align or Insert from the slave's measured pose and needle depth, if the
    /// master is aligned with the slave within the tolerance. Real-time safe.
    EngageResult engage(TeleopMode mode, const TeleopInput& in, const SlavePose& slaveMeasured, double needleDepth);
    /// Switches between Align, Insert, Steer and Retract while engaged (re-indexes). False when
    /// not engaged or for Disengaged/Clutch (clutch is an input).
    bool setMode(TeleopMode mode, const TeleopInput& in);
    /// Slave holds its last target.
    void disengage();
    TeleopOutput update(const TeleopInput& in);

    /// Master-space angle between the master orientation and the master image of a slave pose.
    double alignmentError(const Vec3& masterMu, const SlavePose& slave) const;
    /// The master orientation that corresponds to a slave orientation (the image), for guidance.
    Mat3 masterImageOf(const Mat3& slaveRotation) const;

    TeleopMode mode() const { return clutched_ ? TeleopMode::Clutch : mode_; }
    const TeleopConfig& config() const { return config_; }
    const SlavePose& target() const { return target_; }
    double depthTarget() const { return depth_; }

private:
    void index(const TeleopInput& in);
    /// Clamps a desired slave rotation into the tilt cone and the roll range; fills the excess.
    Mat3 clampWorkspace(const Mat3& desired, TeleopOutput& out, bool reportExcess) const;

    TeleopConfig config_;
    SlaveGeometry slave_;
    double period_;
    TeleopMode mode_ = TeleopMode::Disengaged;
    bool clutched_ = false;
    bool indexed_ = false;
    Mat3 masterIndex_ = Mat3::Identity();
    Mat3 slaveIndex_ = Mat3::Identity();
    double handleIndex_ = 0;
    double depthIndex_ = 0;
    SlavePose target_{}; ///< last commanded (feasible) slave pose
    Mat3 targetRotation_ = Mat3::Identity();
    Vec4 legs_ = Vec4::Zero();
    double depth_ = 0; ///< last commanded needle depth
    bool haveTarget_ = false;
};

} // namespace ns
