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
#include "ui/guidance_view.hpp"

#include <string>

namespace ns::app {

/// The parameters from the cycle's configuration (teleop scale, procedure tolerance, slave tilt limit).
ui::GuidanceParams guidanceParamsFrom(const ControlCycleConfig& config);

/// The guidance for one pose (plain maths, any thread).
ui::Guidance computeGuidance(const ui::GuidanceInput& in, const ui::GuidanceParams& params);

/// The one line a person follows: "Tilt right 2.4° and forward 0.8° (error 2.5°, tolerance 1.0°)",
/// "Aligned: error 0.4° (tolerance 1.0°)". Degrees of MASTER tilt, larger component first; a
/// component under half a key step is left out.
std::string guidanceLine(const ui::Guidance& g, const ui::GuidanceParams& params);

/// Fills the guidance from the loop's snapshot (GUI thread; leaves params alone).
void fillGuidanceView(const ControlSnapshot& snapshot, ui::GuidanceViewState& view);

} // namespace ns::app
