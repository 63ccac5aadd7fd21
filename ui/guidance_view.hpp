#pragma once
// The alignment guidance as the targeting view shows it: plain structs, filled by the app layer
// (app/console/guidance: computeGuidance, fillGuidanceView), drawn by ui/targeting_view.
#include "core/kinematics/rotations.hpp"

#include <cstdint>
#include <string>

namespace ns::ui {

struct GuidanceParams {
    double orientationScale = 2.0;          ///< master rotation per slave rotation (teleop)
    double alignmentTolerance = deg2rad(1); ///< rad, the procedure's (needle axis vs target direction)
    double keyStep = deg2rad(0.5);          ///< rad of master tilt per arrow-key press
    double tiltLimit = deg2rad(25);         ///< rad, the slave's tilt cone
};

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

} // namespace ns::ui
