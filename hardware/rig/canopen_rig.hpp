#pragma once
// THE implementation of ns::RigInterface: the rig over CANopen, whatever the transport (one
// CanTransport per configured bus, in the order of RigLayout::buses: SocketCAN, the in-process
// virtual bus of the simulated rig, or a loopback between processes).
//
//   configure(): boot (hardware/canopen/boot_sequence.hpp): reset communication, boot-ups,
//                SDO configuration of every node, NMT start; fails naming the node and object.
//   activate():  SYNC running, drives brought to Operation enabled, CSP targets held at the
//                actual positions; fails naming a drive that does not enable (or is in fault).
//   read():      decodes everything received since the last call into RigState (SI units) with
//                per-node health. Non-blocking, no allocation, no exceptions.
//   write():     RPDOs (CSP targets of legs and needle, CST torques of the master joints and
//                the handle), drive requests per node, SYNC, the console heartbeat when due.
//
// Units: joint counts / counts_per_rev -> rad and handle, leg and needle counts / counts_per_mm
// -> m (encoder offsets and directions are NOT applied here: MasterGeometry does that in core);
// torque N m -> per-mille of rated_torque_nm; handle force N -> torque = F x pinion radius,
// positive towards increasing handle position; sensor mN -> N.
// After activate() the first write() must hold the positions read (legTarget = legLength ...):
// a CSP drive faults on a following error if the target jumps.
#include "core/rig/rig_interface.hpp"
#include "hardware/can/monitor_transport.hpp"
#include "hardware/can/transport.hpp"
#include "hardware/can/virtual_bus.hpp"
#include "hardware/canopen/boot_sequence.hpp"
#include "hardware/canopen/canopen_manager.hpp"
#include "hardware/rig/rig_layout.hpp"

#include <array>
#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace ns::rig {

struct RigStatistics {
    std::uint64_t framesIn = 0;
    std::uint64_t framesOut = 0;
    std::uint64_t sendFailures = 0;
    std::uint64_t errorFrames = 0;
    std::uint64_t busOffEvents = 0;
    std::array<std::uint64_t, canopen::kMalformedKindCount> malformed{}; ///< per canopen::MalformedKind
    std::uint64_t malformedTotal = 0;
    std::uint64_t sdoAborts = 0;
    std::uint64_t sdoTimeouts = 0;
    std::uint64_t bootAttempts = 0;
    std::uint64_t emcyFrames = 0;
    std::uint64_t syncsSent = 0;
    std::uint64_t heartbeatLosses = 0;
    std::uint64_t invalidCommands = 0; ///< non-finite command values replaced by a hold
    std::uint64_t cycles = 0;          ///< write() calls since activate()
    std::uint64_t malformedOf(canopen::MalformedKind k) const { return malformed[static_cast<std::size_t>(k)]; }
};

struct CanopenRigOptions {
    /// Called while configure(), activate() and deactivate() wait for the network. Default:
    /// sleep one control period. With a ManualClock, advance the clock and step the simulation here.
    std::function<void()> idle;
    double activateTimeout = 1.0;   ///< s
    double deactivateTimeout = 0.2; ///< s
};

class CanopenRig final : public RigInterface {
public:
    /// buses[i] is the transport of layout.buses[i] (not owned); clock is the buses' time base.
    CanopenRig(RigLayout layout, std::vector<can::CanTransport*> buses, const can::BusClock& clock,
               CanopenRigOptions options = {});

    RigResult configure() override;
    RigResult activate() override;
    RigResult read(RigState& state) override;
    RigResult write(const RigCommand& command) override;
    RigResult deactivate() override;
    /// The read()/write() failure of the latest cycle when there is one, else the last
    /// configure/activate/deactivate error.
    std::string lastError() const override;
    std::size_t lastErrorText(char* out, std::size_t size) const override; ///< real-time: no allocation

    /// The boot as a non-blocking pair (configure() loops over these).
    void startConfigure();
    canopen::BootPhase pollConfigure();

    RigStatistics statistics() const;
    /// The monitors in the chain of each bus (monitors[i] watches layout.buses[i]; null: none),
    /// whose counters fillDiagnostics() publishes. Not real-time; before the loop starts.
    void setMonitors(std::vector<can::MonitorTransport*> monitors) { monitors_ = std::move(monitors); }
    /// Real-time: bus counters (from the monitors, else from the transports), the decoder's
    /// malformed count, SDO failures and the latest EMCY messages.
    void fillDiagnostics(RigDiagnostics& out) override;
    const canopen::EmcyHistory& emcyHistory() const { return manager_.emcyHistory(); }
    const canopen::CanopenManager& manager() const { return manager_; }
    const RigLayout& layout() const { return layout_; }
    bool configured() const { return configured_; }
    bool active() const { return active_; }

private:
    void sendCommands(const RigCommand& command, bool holdTargets);
    void idle();
    std::size_t index(RigNode n) const { return static_cast<std::size_t>(n); }

    RigLayout layout_;
    const can::BusClock& clock_;
    CanopenRigOptions options_;
    canopen::CanopenManager manager_;
    std::unique_ptr<canopen::BootSequence> boot_;
    bool configured_ = false;
    bool active_ = false;
    std::int64_t activatedNs_ = 0;
    std::uint64_t malformedBaseline_ = 0;
    std::uint64_t invalidCommands_ = 0;
    std::uint64_t cycles_ = 0;
    std::string lastError_;
    /// Why the latest read()/write() returned Error (a literal; null: it did not), set on the loop thread.
    std::atomic<const char*> ioError_{nullptr};
    std::vector<can::MonitorTransport*> monitors_;
    std::int64_t lastSyncNs_ = 0;    ///< the last SYNC write() sent
    std::int64_t syncResumedNs_ = 0; ///< when the console's SYNCs last resumed after a pause
};

/// The SDO configuration the boot writes to a node (exposed for tests and the diagnostics view).
std::vector<canopen::SdoStep> bootPlan(const RigLayout& layout, const NodeLayout& node);

/// The manager's node table of a layout (what CanopenRig builds its CanopenManager with; the
/// offline trace rebuild uses the same, hardware/rig/trace_session.hpp).
std::vector<canopen::NodeSpec> managerNodeSpecs(const RigLayout& layout);

/// What CanopenRig::read() reports, from a manager's view of the nodes at nowNs: counts -> SI,
/// per-node health. A node without a PDO yet has its PDO age counted from noPdoSinceNs; the
/// malformed count is relative to malformedBaseline; a PDO counts as stale only once the
/// staleness window has passed since both its last frame and staleSinceNs (the console's SYNCs
/// resuming after a pause). Real-time safe (no allocation).
void fillRigState(const RigLayout& layout, const canopen::CanopenManager& manager, std::int64_t nowNs,
                  std::int64_t noPdoSinceNs, std::uint64_t malformedBaseline, RigState& state,
                  std::int64_t staleSinceNs = 0);

/// The inverse of what write() sends to node `nodeIndex` (a RigNode index): a CSP RPDO's target
/// (counts -> m) into legTarget / needleDepthTarget, a CST RPDO's torque (per-mille of the rated
/// torque -> N m) into masterJointTorque, or for the handle the force (torque / pinion radius, N)
/// into handleForce; the controlword into `controlword`. False (command untouched) for a frame
/// that is not that node's RPDO of the right length, or for the force sensor (it has no RPDO).
bool decodeRigCommand(const RigLayout& layout, std::size_t nodeIndex, const can::CanFrame& frame, RigCommand& command,
                      std::uint16_t& controlword);

} // namespace ns::rig
