#pragma once
// The control sections of the rig configuration: "loop", "teleop" (with "haptics"), "force",
// "safety" and "procedure" (with "puncture" and "force_controlled_insertion"). Keys carry their
// unit (deg, mm, us, ms, hz, n, n_per_s, n_s_per_m, ...), values come back in SI. A missing
// section or key takes the default documented here and in the module headers; an unknown key,
// a value out of range or an inconsistent combination is refused with a ConfigError naming the
// field, the value and the allowed range. Edge code (allocates, throws), never on the loop.
#include "core/config/json_reader.hpp" // the fromJson() declarations; defined in needlesteer_config
#include "core/control/force_path.hpp"
#include "core/control/master_haptics.hpp"
#include "core/control/teleoperation.hpp"
#include "core/procedure/force_controlled_insertion.hpp"
#include "core/procedure/procedure.hpp"
#include "core/procedure/puncture_detector.hpp"
#include "core/rt/periodic_thread.hpp"
#include "core/safety/supervisor.hpp"

namespace ns {

struct LoopConfig {
    double rateHz = 1000;  ///< (0, 4000]
    double spinMargin = 0; ///< s (key spin_margin_us), 0 = off
    RtRequest realTime{};  ///< sched_fifo, fifo_priority, lock_memory, cpu
    std::uint32_t statsPublishEvery = 100;

    double period() const { return 1.0 / rateHz; }
    PeriodicThreadOptions threadOptions() const;
};

/// The force path plus the numbers its stability bound is checked against.
struct ForceSettings {
    ForcePathConfig path{};
    double designSkinStiffness = 1420; ///< N/m at the needle (key design_skin_stiffness_n_per_mm): the stiffest contact
    double slaveLag = 0.005;           ///< s, the needle drive's position lag (key slave_lag_ms)
};

struct ProcedureSettings {
    ProcedureConfig steps{};
    PunctureDetectorConfig puncture{};
    ForceControlledInsertionConfig insertion{};
};

struct ControlConfig {
    LoopConfig loop{};
    TeleopConfig teleop{};
    MasterHapticsConfig haptics{};
    ForceSettings force{};
    SafetyConfig safety{};
    ProcedureSettings procedure{};

    /// Reads the sections from the configuration's root object (the slave section, when
    /// present, supplies the needle stroke and tilt limit used by the procedure) and checks
    /// them together: filter cut-off below Nyquist, damping above the stability bound, spin
    /// margin below the period, the loop period equal to can.period_us when that is present.
    static ControlConfig fromJson(const Json& root);
};

LoopConfig parseLoopConfig(const JsonReader& section);
void parseTeleopConfig(const JsonReader& section, TeleopConfig& teleop, MasterHapticsConfig& haptics);
ForceSettings parseForceConfig(const JsonReader& section);
SafetyConfig parseSafetyConfig(const JsonReader& section);
ProcedureSettings parseProcedureConfig(const JsonReader& section, const SlaveGeometry& slave);

} // namespace ns
