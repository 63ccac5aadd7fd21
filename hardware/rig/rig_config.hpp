#pragma once
// One validation of a whole rig configuration, the same code the loaders run: `needlesteer
// check-config`, the calibration panel (every staged edit and the candidate before it is saved)
// and, piece by piece, the stack's constructors (RigLayout, ControlCycleConfig, the simulated
// phantom). An Error naming the field path (what) and the reason (why). Edge code.
// loadRigConfig is the whole edge for a configuration file: read, parsed and validated; the
// section readers' ConfigError ends in this file (they are not called across it).
#include "core/config/engineer_config.hpp"
#include "core/control/control_cycle.hpp"
#include "core/text/result.hpp"
#include "hardware/can/can_config.hpp"
#include "hardware/rig/rig_layout.hpp"
#include "hardware/sim/tissue_model.hpp"

#include <optional>
#include <string>

namespace ns::rig {

/// Everything validated out of a rig configuration.
struct RigConfigCheck {
    can::CanConfig can;
    RigLayout layout;
    ControlCycleConfig cycle;
    std::optional<sim::PhantomParams> phantom; ///< the simulated rig's tissue model, when the file has one
    std::optional<EngineerConfig> engineer;    ///< absent: the engineer role cannot be entered
};

/// A rig configuration file read, parsed and validated whole: what its callers use.
struct RigConfig {
    std::string path; ///< the file it was read from
    std::string text; ///< its text as read (the calibration panel edits it, a session stores it redacted)
    Json root;        ///< the parsed document
    RigConfigCheck checked;
};

/// Validates every section: "can" (CanConfig and the rig's node roles, RigLayout), "master",
/// "slave", the control sections (ControlConfig: loop, teleop, force, safety, procedure),
/// "phantom" when present (the simulated rig's tissue model) and "engineer" when present. The
/// first problem found: Error{field, reason} ("safety.force_limit_n", "value 90 out of range ...").
Result<RigConfigCheck> validateRigConfig(const Json& root);

/// Reads the file (readConfigText), parses it (parseJsonText) and validates it
/// (validateRigConfig). The first problem: Error{path, reason} when the file cannot be read or
/// is not JSON ("cannot open the configuration file: No such file or directory"), else
/// Error{field, reason} as validateRigConfig gives it ("slave.tilt_limit_deg", "value -5 out of ...").
Result<RigConfig> loadRigConfig(const std::string& path);

/// The same for configuration text that comes from elsewhere (a session's stored configuration):
/// `sourceName` takes the place of the path in the Errors.
Result<RigConfig> rigConfigFromText(std::string text, const std::string& sourceName);

} // namespace ns::rig
