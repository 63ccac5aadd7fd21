#pragma once
// The whole console stack on the simulated rig, in one process: simulated nodes on virtual
// buses (ManualClock: the simulated world advances one control period per cycle), the console's
// CanopenRig on its own endpoints, the ControlCycle and the ControlLoop (the console side is a
// rig::RigStack, shared with the hardware backend). Used by the headless scenarios, the GUI
// console's default backend and the integration tests.
#include "core/control/control_cycle.hpp"
#include "core/rt/control_loop.hpp"
#include "hardware/can/tracing_transport.hpp"
#include "hardware/can/virtual_bus.hpp"
#include "hardware/rig/canopen_rig.hpp"
#include "hardware/rig/rig_stack.hpp"
#include "hardware/sim/sim_rig.hpp"

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace ns::sim {

struct SimStackOptions {
    LoopTimeMode timeMode = LoopTimeMode::Simulated; ///< Simulated: as fast as possible
    double speed = 1.0; ///< RealTime: loop rate = configured rate x speed (sim time per cycle unchanged)
    std::uint64_t seed = 1;
    std::string tracePath; ///< candump log of every console frame in and out ("" = none)
    bool realTimeScheduling = true;
    double spinMargin = -1; ///< s; < 0: the configured loop.spin_margin_us
    /// The simulated rig's own (physical) configuration when it differs from the console's, e.g.
    /// true encoder offsets against a mis-calibrated console configuration (calibration tests).
    /// Null: the console's. Must have the console configuration's CAN layout.
    Json rigConfig;
};

using rig::tracePathFor;

class SimStack {
public:
    /// Builds everything from the configuration, or the Error of SimRig::create /
    /// rig::RigStack::create (a bad configuration's field and reason, a trace file, the options).
    static Result<std::unique_ptr<SimStack>> create(const Json& config, SimStackOptions options = {});
    ~SimStack();
    SimStack(const SimStack&) = delete;
    SimStack& operator=(const SimStack&) = delete;

    /// Boots the rig over CANopen (NMT, SDO, start, SYNC) and enables the drives, or an Error
    /// "boot failed" with the reason.
    Status boot();

    /// The world's hook, called on the loop thread before each cycle after the sim has stepped.
    void setWorldHook(std::function<void(double simTime)> hook) { world_ = std::move(hook); }
    RtSetupStatus start();
    void stop();

    SimRig& simRig() { return *sim_; }
    rig::CanopenRig& rig() { return stack_->rig(); }
    ControlCycle& cycle() { return stack_->cycle(); }
    ControlLoop& loop() { return stack_->loop(); }
    /// The console's side: monitors, the armable traces, the frame monitor ring.
    rig::RigStack& consoleStack() { return *stack_; }
    double period() const { return period_; }
    const Json& config() const { return config_; }
    /// Every bus's trace decorator (armed from the start when tracePath is set).
    std::vector<can::TracingTransport*> traces() const { return stack_->traces(); }

    /// One control period of the simulated world (clock and nodes). The stack's loop does this
    /// before each cycle; a test that runs cycles of its own loop over this rig calls it.
    void advanceWorld();

private:
    SimStack(const Json& config, SimStackOptions options); ///< empty: create() builds the parts

    Json config_;
    SimStackOptions options_;
    double period_ = 1e-3;
    std::shared_ptr<can::ManualClock> clock_;
    std::unique_ptr<SimRig> sim_;
    std::vector<std::unique_ptr<can::VirtualEndpoint>> endpoints_;
    std::unique_ptr<rig::RigStack> stack_;
    std::function<void(double)> world_;
};

} // namespace ns::sim
