#pragma once
// The view state's builders: the loop's snapshot (with the configured limits) becomes the plain
// ConsoleViewState of ui/view_state.hpp that the widgets draw. Plain functions, no Qt.
#include "app/console/operator_text.hpp"
#include "core/rt/control_loop.hpp"
#include "ui/slice_view_state.hpp"
#include "ui/view_state.hpp"

namespace ns::app {

/// The display mode from the supervisor's state and whether the clutch is held.
ui::SupervisorState displayStateOf(SafetyState state, bool clutchHeld);

/// Presentation of one snapshot (edge code, GUI thread). Fills everything the snapshot carries;
/// leaves what it does not (backend name, completed steps, the state's reason) alone; the buses
/// come from the snapshot's rig diagnostics when the rig reports any.
void fillViewState(const ControlSnapshot& snapshot, ui::ConsoleViewState& state);
/// The same with the configured limits and the guard facts (what the controller draws from).
void fillViewState(const OperatorState& state, ui::ConsoleViewState& view);

/// The image views' needle and plan from the slave's view state: the needle's axis from its
/// orientation through the RCM (the base frame's origin) at its depth, the plan from the entry (the
/// RCM) to the target when one is set. Leaves the volume, the registration and the critical
/// structure (the loaded images') alone.
void fillImageViewState(const ui::SlaveViewState& slave, ui::ImageViewState& images);

} // namespace ns::app
