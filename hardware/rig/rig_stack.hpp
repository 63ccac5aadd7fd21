#pragma once
// The console's side of the rig over any transports: for each configured bus the chain
//   CanopenRig -> TracingTransport (armable candump trace) -> MonitorTransport (counters, bus load,
//   frame monitor ring) -> the bus's transport (SocketCAN, loopback, virtual endpoint),
// the ControlCycle and the ControlLoop. SimStack builds one over the simulated rig's virtual
// endpoints; the console's hardware backend over SocketCAN or loopback transports.
#include "core/control/control_cycle.hpp"
#include "core/rt/control_loop.hpp"
#include "core/text/result.hpp"
#include "hardware/can/monitor_transport.hpp"
#include "hardware/can/tracing_transport.hpp"
#include "hardware/rig/canopen_rig.hpp"

#include <memory>
#include <string>
#include <vector>

namespace ns::rig {

struct RigStackOptions {
    LoopTimeMode timeMode = LoopTimeMode::RealTime;
    double speed = 1.0;    ///< RealTime: loop rate = configured rate x speed
    std::string tracePath; ///< armed from the start when not empty (tracePathFor per bus)
    /// The traces' time stamps for sent frames (and received ones without a stamp): a simulated
    /// clock keeps both directions on one time line (nullptr: CLOCK_MONOTONIC).
    const can::BusClock* traceClock = nullptr;
    /// In simulated time the loop outruns the trace writer: wait for it rather than lose lines.
    bool traceWaitsForWriter = false;
    bool realTimeScheduling = true;
    double spinMargin = -1; ///< s; < 0: the configured loop.spin_margin_us
    CanopenRigOptions rig;  ///< idle hook of the boot
};

/// The trace file of bus `index` for `--trace path`: bus 0 writes `path`, the others `path` with
/// the bus name before the extension (trace.log -> trace.slave.log).
std::string tracePathFor(const std::string& path, const std::string& bus, std::size_t index);

/// Where a trace stands, for the diagnostics panel.
struct TraceStatus {
    bool armed = false;
    std::vector<std::string> files; ///< one per bus (the current or the last trace)
    std::uint64_t written = 0;      ///< lines in the files
    std::uint64_t overflow = 0;     ///< entries lost (ring full), all traces
    std::uint64_t writeErrors = 0;
};

class RigStack {
public:
    /// transports[i] is the bus of layout.buses[i] (not owned; must outlive the stack); clock is
    /// their time base. An Error{field, reason} for a bad configuration (the control cycle's
    /// sections), the trace's Error naming the file when it cannot be created, an Error "speed" /
    /// "spin margin" when the options make a loop rate outside (0, 4000] Hz or a spin margin
    /// outside [0, period).
    static Result<std::unique_ptr<RigStack>> create(const Json& config, RigLayout layout,
                                                    std::vector<can::CanTransport*> transports,
                                                    const can::BusClock& clock, RigStackOptions options = {});
    ~RigStack();
    RigStack(const RigStack&) = delete;
    RigStack& operator=(const RigStack&) = delete;

    /// Boots the rig over CANopen and enables the drives, or an Error "boot failed" with the rig's
    /// reason (the node, the step, the SDO abort or time-out).
    Status boot();
    RtSetupStatus start();
    void stop();

    /// Not real-time (the GUI): arms every bus's trace (files from tracePathFor(path, ...)).
    /// An Error naming the file when one cannot be created (nothing is armed then).
    Status startTrace(const std::string& path);
    void stopTrace();
    TraceStatus traceStatus() const;

    CanopenRig& rig() { return *rig_; }
    ControlCycle& cycle() { return *cycle_; }
    ControlLoop& loop() { return *loop_; }
    const RigLayout& layout() const { return rig_->layout(); }
    double period() const { return rig_->layout().period; }
    /// Frames in and out of every bus, drained by one consumer (the GUI) at display rate.
    can::FrameMonitorRing& frameMonitor() { return *monitorRing_; }
    std::vector<can::TracingTransport*> traces() const;
    std::vector<can::MonitorTransport*> monitors() const;

private:
    /// From validated parts (create): the chains, the rig and the cycle; makeLoop() after the
    /// trace is armed (memory locked, the loop made with checked options).
    RigStack(const ControlCycleConfig& cycle, RigLayout layout, std::vector<can::CanTransport*> transports,
             const can::BusClock& clock, RigStackOptions options);
    void makeLoop(PeriodicThreadOptions po);

    RigStackOptions options_;
    std::unique_ptr<can::FrameMonitorRing> monitorRing_;
    std::vector<std::unique_ptr<can::MonitorTransport>> monitors_;
    std::vector<std::unique_ptr<can::TracingTransport>> tracing_;
    std::unique_ptr<CanopenRig> rig_;
    std::unique_ptr<ControlCycle> cycle_;
    std::unique_ptr<ControlLoop> loop_;
};

} // namespace ns::rig
