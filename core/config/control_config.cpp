#include "core/config/control_config.hpp"

#include "core/config/json_checks.hpp"

#include <cmath>
#include <initializer_list>
#include <sstream>
#include <string>

namespace ns {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

std::string fmt(double v)
{
    std::ostringstream os;
    os << v;
    return os.str();
}

double num(const JsonReader& r, const char* key, double fallback, double min, double max)
{
    return r.numberOr(key, fallback, min, max);
}

JsonReader sub(const JsonReader& r, const char* key, const Json& empty)
{
    return r.has(key) ? r.object(key) : JsonReader(empty, r.fieldPath(key));
}

} // namespace

PeriodicThreadOptions LoopConfig::threadOptions() const
{
    PeriodicThreadOptions o;
    o.rateHz = rateHz;
    o.spinMargin = spinMargin;
    o.realTime = realTime;
    o.statsPublishEvery = statsPublishEvery;
    return o;
}

LoopConfig parseLoopConfig(const JsonReader& r)
{
    allowOnlyKeys(
        r, {"rate_hz", "spin_margin_us", "sched_fifo", "fifo_priority", "lock_memory", "cpu", "stats_publish_every"});
    LoopConfig c;
    c.rateHz = num(r, "rate_hz", c.rateHz, 1, PeriodicThreadOptions::kMaxRateHz);
    const double periodUs = 1e6 / c.rateHz;
    c.spinMargin = num(r, "spin_margin_us", 0, 0, 1e6) * 1e-6;
    if (c.spinMargin >= c.period())
        r.fail("spin_margin_us", "value " + fmt(c.spinMargin * 1e6) + " must be below the period (" + fmt(periodUs) +
                                     " us at rate_hz " + fmt(c.rateHz) + ")");
    c.realTime.schedFifo = r.booleanOr("sched_fifo", true);
    c.realTime.fifoPriority = static_cast<int>(r.has("fifo_priority") ? r.integer("fifo_priority", 1, 99) : 80);
    c.realTime.lockMemory = r.booleanOr("lock_memory", true);
    c.realTime.cpu = static_cast<int>(r.has("cpu") ? r.integer("cpu", -1, 1023) : -1);
    c.statsPublishEvery =
        static_cast<std::uint32_t>(r.has("stats_publish_every") ? r.integer("stats_publish_every", 0, 1000000) : 100);
    return c;
}

void parseTeleopConfig(const JsonReader& r, TeleopConfig& t, MasterHapticsConfig& h)
{
    allowOnlyKeys(r, {"orientation_scale", "insertion_scale", "engage_tolerance_deg", "align_rate_deg_per_s",
                      "steer_rate_deg_per_s", "insertion_rate_mm_per_s", "retract_speed_mm_per_s", "haptics"});
    t.orientationScale = num(r, "orientation_scale", t.orientationScale, 0.1, 10);
    t.insertionScale = num(r, "insertion_scale", t.insertionScale, 0.1, 10);
    t.engageTolerance = num(r, "engage_tolerance_deg", t.engageTolerance / kDeg, 0.1, 45) * kDeg;
    t.alignAngularRate = num(r, "align_rate_deg_per_s", t.alignAngularRate / kDeg, 0.1, 360) * kDeg;
    t.steerAngularRate = num(r, "steer_rate_deg_per_s", t.steerAngularRate / kDeg, 0.1, 360) * kDeg;
    if (t.steerAngularRate > t.alignAngularRate)
        r.fail("steer_rate_deg_per_s", "value " + fmt(t.steerAngularRate / kDeg) +
                                           " must not exceed align_rate_deg_per_s (" + fmt(t.alignAngularRate / kDeg) +
                                           "): steering moves the needle inside the body");
    t.insertionRate = num(r, "insertion_rate_mm_per_s", t.insertionRate * 1e3, 0.1, 100) * 1e-3;
    t.retractSpeed = num(r, "retract_speed_mm_per_s", t.retractSpeed * 1e3, 0.1, 100) * 1e-3;
    if (t.retractSpeed > t.insertionRate)
        r.fail("retract_speed_mm_per_s", "value " + fmt(t.retractSpeed * 1e3) +
                                             " must not exceed insertion_rate_mm_per_s (" + fmt(t.insertionRate * 1e3) +
                                             ")");
    const Json empty = Json::object();
    const JsonReader hr = sub(r, "haptics", empty);
    allowOnlyKeys(hr, {"hold_stiffness_nm_per_rad", "hold_damping_nm_s_per_rad", "wall_stiffness_nm_per_rad",
                       "wall_damping_nm_s_per_rad", "max_joint_torque_nm", "velocity_cutoff_hz"});
    h.holdStiffness = num(hr, "hold_stiffness_nm_per_rad", h.holdStiffness, 0, 100);
    h.holdDamping = num(hr, "hold_damping_nm_s_per_rad", h.holdDamping, 0, 10);
    h.wallStiffness = num(hr, "wall_stiffness_nm_per_rad", h.wallStiffness, 0, 100);
    h.wallDamping = num(hr, "wall_damping_nm_s_per_rad", h.wallDamping, 0, 10);
    h.maxJointTorque = num(hr, "max_joint_torque_nm", h.maxJointTorque, 0, 10);
    h.velocityCutoffHz = num(hr, "velocity_cutoff_hz", h.velocityCutoffHz, 0, 2000);
}

ForceSettings parseForceConfig(const JsonReader& r)
{
    allowOnlyKeys(r, {"tare_samples", "cutoff_hz", "reflection_cutoff_hz", "scale", "handle_saturation_n",
                      "rate_limit_n_per_s", "damping_n_s_per_m", "velocity_cutoff_hz", "design_skin_stiffness_n_per_mm",
                      "slave_lag_ms"});
    ForceSettings s;
    ForcePathConfig& c = s.path;
    c.tareSamples = static_cast<int>(r.has("tare_samples") ? r.integer("tare_samples", 1, 100000) : c.tareSamples);
    c.cutoffHz = num(r, "cutoff_hz", c.cutoffHz, 0.1, 2000);
    c.reflectionCutoffHz = num(r, "reflection_cutoff_hz", c.reflectionCutoffHz, 0.1, 2000);
    c.scale = num(r, "scale", c.scale, 0, 10);
    c.handleSaturation = num(r, "handle_saturation_n", c.handleSaturation, 0, 50);
    c.rateLimit = num(r, "rate_limit_n_per_s", c.rateLimit, 0.1, 1e5);
    c.damping = num(r, "damping_n_s_per_m", c.damping, 0, 200);
    c.velocityCutoffHz = num(r, "velocity_cutoff_hz", c.velocityCutoffHz, 0, 2000);
    s.designSkinStiffness = num(r, "design_skin_stiffness_n_per_mm", s.designSkinStiffness * 1e-3, 0, 100) * 1e3;
    s.slaveLag = num(r, "slave_lag_ms", s.slaveLag * 1e3, 0, 1000) * 1e-3;
    return s;
}

/// The watchdog against the loop period and the drives' own timeout on the console: the drives
/// stop on their own when the console's heartbeat is missing for heartbeat_timeout_factor x
/// console_heartbeat_ms (their consumer heartbeat time, hardware/rig/canopen_rig); a console
/// that hangs for good never sees its own late cycle, so that timeout must not be longer than
/// what the console tolerates of a late cycle.
static void checkWatchdog(const JsonReader& top, const ControlConfig& c)
{
    const double period = 1.0 / c.loop.rateHz;
    if (c.safety.watchdogLimit < 2 * period)
        throw ConfigError("safety.loop_watchdog_ms", "value " + fmt(c.safety.watchdogLimit * 1e3) +
                                                         " is shorter than two control periods (" +
                                                         fmt(2 * period * 1e3) + " ms)");
    if (!top.has("can")) return;
    const JsonReader can = top.object("can");
    if (!can.has("console_heartbeat_ms") || !can.has("heartbeat_timeout_factor")) return;
    const double hb = can.number("console_heartbeat_ms", 1, 65535);
    const double factor = can.number("heartbeat_timeout_factor", 1.5, 20);
    if (factor * hb > c.safety.watchdogLimit * 1e3 + 1e-9)
        throw ConfigError("can.console_heartbeat_ms",
                          "value " + fmt(hb) + ": the drives stop on a missing console heartbeat after " + fmt(factor) +
                              " x " + fmt(hb) + " = " + fmt(factor * hb) +
                              " ms, longer than the console's watchdog safety.loop_watchdog_ms (" +
                              fmt(c.safety.watchdogLimit * 1e3) + " ms)");
}

SafetyConfig parseSafetyConfig(const JsonReader& r)
{
    allowOnlyKeys(r, {"force_limit_n", "residual_limit_deg", "tracking_error_mm", "overrun_streak",
                      "force_stale_cycles", "handle_ramp_n_per_s", "retracted_depth_mm", "fault_reset_cycles",
                      "unmonitored_nodes", "loop_watchdog_ms", "frozen_encoder_deg", "encoder_probe_torque_nm",
                      "encoder_probe_pulse_ms", "encoder_probe_settle_ms", "encoder_probe_min_motion_deg"});
    SafetyConfig c;
    c.forceLimit = num(r, "force_limit_n", c.forceLimit, 0.1, 100);
    c.residualLimit = num(r, "residual_limit_deg", c.residualLimit / kDeg, 0.001, 10) * kDeg;
    c.trackingErrorLimit = num(r, "tracking_error_mm", c.trackingErrorLimit * 1e3, 0.01, 100) * 1e-3;
    c.overrunStreak =
        static_cast<std::uint32_t>(r.has("overrun_streak") ? r.integer("overrun_streak", 1, 100000) : c.overrunStreak);
    c.forceStaleCycles = static_cast<std::uint32_t>(
        r.has("force_stale_cycles") ? r.integer("force_stale_cycles", 1, 100000) : c.forceStaleCycles);
    c.handleRampRate = num(r, "handle_ramp_n_per_s", c.handleRampRate, 0.1, 1e5);
    c.watchdogLimit = num(r, "loop_watchdog_ms", c.watchdogLimit * 1e3, 1, 1000) * 1e-3;
    c.frozenEncoderLimit = num(r, "frozen_encoder_deg", c.frozenEncoderLimit / kDeg, 0.01, 10) * kDeg;
    EncoderProbeConfig& probe = c.encoderProbe;
    probe.torque = num(r, "encoder_probe_torque_nm", probe.torque, 0, 0.5);
    probe.pulse = num(r, "encoder_probe_pulse_ms", probe.pulse * 1e3, 1, 100) * 1e-3;
    probe.settle = num(r, "encoder_probe_settle_ms", probe.settle * 1e3, 1, 100) * 1e-3;
    probe.minMotion = num(r, "encoder_probe_min_motion_deg", probe.minMotion / kDeg, 0.001, 1) * kDeg;
    c.retractedDepth = num(r, "retracted_depth_mm", c.retractedDepth * 1e3, 0, 10) * 1e-3;
    c.faultResetCycles = static_cast<std::uint32_t>(
        r.has("fault_reset_cycles") ? r.integer("fault_reset_cycles", 1, 1000) : c.faultResetCycles);
    if (r.has("unmonitored_nodes")) {
        const Json& a = r.array("unmonitored_nodes");
        for (std::size_t i = 0; i < a.size(); ++i) {
            const std::string field = "unmonitored_nodes[" + std::to_string(i) + "]";
            if (!a[i].is_string()) r.fail(field, "expected a node name");
            const std::string name = a[i].get<std::string>();
            bool found = false;
            std::string names;
            for (std::size_t n = 0; n < kRigNodeCount; ++n) {
                const char* nn = toString(static_cast<RigNode>(n));
                names += (n ? ", " : "") + std::string(nn);
                if (name == nn) {
                    c.monitored[n] = false;
                    found = true;
                }
            }
            if (!found) r.fail(field, "unknown node \"" + name + "\" (known: " + names + ")");
        }
    }
    return c;
}

ProcedureSettings parseProcedureConfig(const JsonReader& r, const SlaveGeometry& slave)
{
    allowOnlyKeys(r, {"alignment_tolerance_deg", "target_tolerance_mm", "retracted_depth_mm", "clearance_margin_mm",
                      "breach_warning_mm", "breach_hold_mm", "puncture", "force_controlled_insertion"});
    ProcedureSettings s;
    ProcedureConfig& p = s.steps;
    p.alignmentTolerance = num(r, "alignment_tolerance_deg", p.alignmentTolerance / kDeg, 0.01, 30) * kDeg;
    p.targetTolerance = num(r, "target_tolerance_mm", p.targetTolerance * 1e3, 0.01, 50) * 1e-3;
    p.retractedDepth = num(r, "retracted_depth_mm", p.retractedDepth * 1e3, 0, 10) * 1e-3;
    p.clearanceMargin = num(r, "clearance_margin_mm", p.clearanceMargin * 1e3, 0, 50) * 1e-3;
    p.breachWarning = num(r, "breach_warning_mm", p.breachWarning * 1e3, 0, 50) * 1e-3;
    p.breachHold = num(r, "breach_hold_mm", p.breachHold * 1e3, 0, 50) * 1e-3;
    if (!(p.breachHold < p.breachWarning))
        r.fail("breach_hold_mm", "value " + fmt(p.breachHold * 1e3) + " must be below breach_warning_mm (" +
                                     fmt(p.breachWarning * 1e3) + ")");
    p.needleStroke = slave.needleStroke;
    p.tiltLimit = slave.tiltLimit;

    const Json empty = Json::object();
    const JsonReader pr = sub(r, "puncture", empty);
    allowOnlyKeys(pr, {"min_peak_n", "min_drop_n", "drop_fraction", "window_ms", "refractory_ms", "max_retreat_mm"});
    PunctureDetectorConfig& d = s.puncture;
    d.minPeak = num(pr, "min_peak_n", d.minPeak, 0.01, 100);
    d.minDrop = num(pr, "min_drop_n", d.minDrop, 0.01, 100);
    d.dropFraction = num(pr, "drop_fraction", d.dropFraction, 0, 1);
    d.window = num(pr, "window_ms", d.window * 1e3, 1, 500) * 1e-3;
    d.refractory = num(pr, "refractory_ms", d.refractory * 1e3, 0, 10000) * 1e-3;
    d.maxRetreat = num(pr, "max_retreat_mm", d.maxRetreat * 1e3, 0, 100) * 1e-3;

    const JsonReader ir = sub(r, "force_controlled_insertion", empty);
    allowOnlyKeys(ir, {"speed_mm_per_s", "force_limit_n", "band_n", "hold_margin_n", "backoff_speed_mm_per_s",
                       "acceleration_mm_per_s2"});
    ForceControlledInsertionConfig& f = s.insertion;
    f.speed = num(ir, "speed_mm_per_s", f.speed * 1e3, 0.01, 50) * 1e-3;
    f.forceLimit = num(ir, "force_limit_n", f.forceLimit, 0.05, 100);
    f.band = num(ir, "band_n", f.band, 0.001, 100);
    f.holdMargin = num(ir, "hold_margin_n", f.holdMargin, 0, 100);
    if (f.holdMargin >= f.forceLimit)
        ir.fail("hold_margin_n",
                "value " + fmt(f.holdMargin) + " must be below force_limit_n (" + fmt(f.forceLimit) + ")");
    f.backoffSpeed = num(ir, "backoff_speed_mm_per_s", f.backoffSpeed * 1e3, 0, 50) * 1e-3;
    f.acceleration = num(ir, "acceleration_mm_per_s2", f.acceleration * 1e3, 0.1, 10000) * 1e-3;
    f.maxDepth = slave.needleStroke;
    return s;
}

ControlConfig ControlConfig::fromJson(const Json& root)
{
    const JsonReader top(root, "");
    const Json empty = Json::object();
    ControlConfig c;
    c.loop = parseLoopConfig(sub(top, "loop", empty));
    parseTeleopConfig(sub(top, "teleop", empty), c.teleop, c.haptics);
    c.force = parseForceConfig(sub(top, "force", empty));
    c.safety = parseSafetyConfig(sub(top, "safety", empty));
    const SlaveGeometry slave =
        top.has("slave") ? SlaveGeometry::fromJson(top.object("slave")) : SlaveGeometry::defaults();
    c.procedure = parseProcedureConfig(sub(top, "procedure", empty), slave);

    // Checks across sections.
    const double nyquist = 0.5 * c.loop.rateHz;
    if (c.force.path.cutoffHz >= nyquist)
        throw ConfigError("force.cutoff_hz", "value " + fmt(c.force.path.cutoffHz) +
                                                 " must be below half the loop rate (" + fmt(nyquist) +
                                                 " Hz at loop.rate_hz " + fmt(c.loop.rateHz) + ")");
    if (c.force.path.reflectionCutoffHz >= nyquist)
        throw ConfigError("force.reflection_cutoff_hz", "value " + fmt(c.force.path.reflectionCutoffHz) +
                                                            " must be below half the loop rate (" + fmt(nyquist) +
                                                            " Hz at loop.rate_hz " + fmt(c.loop.rateHz) + ")");
    const double bound = requiredHandleDamping(c.force.designSkinStiffness, c.teleop.insertionScale, c.force.path.scale,
                                               c.loop.period(), c.force.path.reflectionCutoffHz, c.force.slaveLag);
    if (c.force.path.damping < bound)
        throw ConfigError(
            "force.damping_n_s_per_m",
            "value " + fmt(c.force.path.damping) + " is below the stability bound " + fmt(bound) +
                " N s/m for a contact stiffness of " + fmt(c.force.designSkinStiffness * 1e-3) +
                " N/mm at this loop rate, reflection filter cut-off, scaling and slave lag (see force_path.hpp)");
    if (c.procedure.insertion.forceLimit >= c.safety.forceLimit)
        throw ConfigError("procedure.force_controlled_insertion.force_limit_n",
                          "value " + fmt(c.procedure.insertion.forceLimit) + " must be below safety.force_limit_n (" +
                              fmt(c.safety.forceLimit) + ")");
    checkWatchdog(top, c);
    if (top.has("can")) {
        const JsonReader can = top.object("can");
        if (can.has("period_us")) {
            const double canPeriod = can.number("period_us", 1, 1e6);
            const double loopPeriodUs = 1e6 / c.loop.rateHz;
            if (std::abs(canPeriod - loopPeriodUs) > 1e-6 * loopPeriodUs)
                throw ConfigError("loop.rate_hz", "value " + fmt(c.loop.rateHz) + " gives a " + fmt(loopPeriodUs) +
                                                      " us period but can.period_us is " + fmt(canPeriod) +
                                                      " (SYNC runs at the loop period)");
        }
    }
    return c;
}

} // namespace ns
