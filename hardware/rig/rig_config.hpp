#pragma once
// One validation of a whole rig configuration, the same code the loaders run: `needlesteer
// check-config`, the calibration panel (every staged edit and the candidate before it is saved)
// and, piece by piece, the stack's constructors (RigLayout, ControlCycleConfig, the simulated
// phantom). An Error naming the field path (what) and the reason (why). Edge code.
#include "core/config/engineer_config.hpp"
#include "core/control/control_cycle.hpp"
#include "core/text/result.hpp"
#include "hardware/can/can_config.hpp"
#include "hardware/rig/rig_layout.hpp"

#include <optional>

namespace ns::rig {

/// Everything validated out of a rig configuration.
struct RigConfigCheck {
    can::CanConfig can;
    RigLayout layout;
    ControlCycleConfig cycle;
    std::optional<EngineerConfig> engineer; ///< absent: the engineer role cannot be entered
};

/// Validates every section: "can" (CanConfig and the rig's node roles, RigLayout), "master",
/// "slave", the control sections (ControlConfig: loop, teleop, force, safety, procedure),
/// "phantom" when present (the simulated rig's tissue model) and "engineer" when present. The
/// first problem found: Error{field, reason} ("safety.force_limit_n", "value 90 out of range ...").
Result<RigConfigCheck> validateRigConfig(const Json& root);

} // namespace ns::rig
