#pragma once
// Alignment guidance (no widgets): where the target lies against the needle's axis, and which
// MASTER tilt (in the virtual master's arrow-key terms) still brings the needle onto it.
//
// The slave follows the master through the teleoperation's scaled rotation
// (core/control/teleoperation.hpp): R_s = exp(log(R_m R_m0^T) / k) R_s0. The indices R_m0, R_s0
// are not in the loop's snapshot, so the guidance models the mapping as
// R_s(R_m') = exp(log(R_m' C) / k) with C = image(R_s) R_m^T (image = Teleoperation::masterImageOf),
// which reproduces the current pose and is the exact mapping when the index pair is the home pose
// (or any consistent pair: R_m0 = image(R_s0)); after a clutch re-index it is a first-order model
// and a second read of the guidance finishes the alignment. The two master tilt angles (Euler x and
// y, what the virtual master's sliders show; roll held) that put the modelled needle axis on the
// target are found by Newton's method (2 x 2, numerical Jacobian).
//
// Keys (ui/virtual_master_dock.cpp): Up = master tilt x - step ("forward"), Down = x + step
// ("back"), Left = tilt y - step ("left"), Right = tilt y + step ("right").
#include "core/control/control_cycle.hpp"
#include "core/kinematics/rotations.hpp"

#include <string>

namespace ns::ui {

struct GuidanceParams {
    double orientationScale = 2.0;          ///< master rotation per slave rotation (teleop)
    double alignmentTolerance = deg2rad(1); ///< rad, the procedure's (needle axis vs target direction)
    double keyStep = deg2rad(0.5);          ///< rad of master tilt per arrow-key press
    double tiltLimit = deg2rad(25);         ///< rad, the slave's tilt cone
};
/// The parameters from the cycle's configuration (teleop scale, procedure tolerance, slave tilt limit).
GuidanceParams guidanceParamsFrom(const ControlCycleConfig& config);

struct GuidanceInput {
    Vec3 slaveMu = Vec3::Zero();  ///< rad, measured slave orientation
    Vec3 masterMu = Vec3::Zero(); ///< rad, master orientation (FK)
    double depth = 0;             ///< m past the RCM
    Vec3 target{0, 0, -0.04};     ///< m, RCM frame
};

struct Guidance {
    bool valid = false;               ///< false: target at the RCM or behind the entry (no direction)
    bool solved = false;              ///< the master tilt below was found
    bool reachable = false;           ///< the aligned slave pose is inside the slave's tilt cone
    bool aligned = false;             ///< alignmentError < tolerance
    double alignmentError = 0;        ///< rad (as the procedure measures it)
    double tolerance = 0;             ///< rad
    double targetDistance = 0;        ///< m, |target| (RCM to target)
    double axialDistance = 0;         ///< m, target's projection on the needle axis (the target depth)
    double depthToTarget = 0;         ///< m, axialDistance - depth (> 0: still ahead)
    double lateralOffset = 0;         ///< m, target's distance from the axis at its depth
    double toleranceRadius = 0;       ///< m, the lateral offset at the tolerance: |target| sin(tolerance)
    Vec3 offsetNeedle = Vec3::Zero(); ///< m, target's lateral offset in the needle frame (x, y; z = 0)
    double masterTiltX = 0;           ///< rad, master Euler x change still needed
    double masterTiltY = 0;           ///< rad, master Euler y change still needed
    double right = 0;                 ///< rad of master tilt to the right (< 0: left) = masterTiltY
    double forward = 0;               ///< rad of master tilt forward (< 0: back) = -masterTiltX
    /// Unit direction of (right, forward) on screen axes (x right, y forward); zero when aligned.
    double dirRight = 0, dirForward = 0;
};

/// The guidance for one pose (plain maths, any thread).
Guidance computeGuidance(const GuidanceInput& in, const GuidanceParams& params);

/// The one line a person follows: "Tilt right 2.4° and forward 0.8° (error 2.5°, tolerance 1.0°)",
/// "Aligned: error 0.4° (tolerance 1.0°)". Degrees of MASTER tilt, larger component first; a
/// component under half a key step is left out.
std::string guidanceLine(const Guidance& g, const GuidanceParams& params);

/// What the targeting view shows now.
enum class GuidanceMode : std::uint8_t {
    NoTarget,   ///< no plan
    NotEngaged, ///< teleoperation not engaged: "Engage to align"
    Aligning,   ///< Align or Steer: orientation follows the master
    Locked,     ///< Insert or Retract: orientation locked (the picture stays, no tilt advice)
    Clutch,     ///< clutch held
    Stopped     ///< fault or emergency stop
};

struct GuidanceViewState {
    GuidanceParams params{}; ///< set once from the configuration (fill leaves it alone)
    GuidanceMode mode = GuidanceMode::NoTarget;
    Guidance guidance{};
    double depth = 0; ///< m
    std::string line; ///< the "Alignment guidance" text
};

/// Fills the guidance from the loop's snapshot (GUI thread; leaves params alone).
void fillGuidanceView(const ControlSnapshot& snapshot, GuidanceViewState& view);

} // namespace ns::ui
