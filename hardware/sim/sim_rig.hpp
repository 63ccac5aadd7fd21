#pragma once
// The simulated rig: the eleven CANopen nodes of the configuration (four master joint drives and
// the handle drive on the simulated master, four leg drives and the needle drive of the slave,
// the force sensor) on their buses, with the physics behind them:
//   legs -> slave forward kinematics -> needle axis; needle drive -> depth; the phantom model
//   -> axial force -> force sensor; the virtual operator's hand and the CST torques -> master
//   pose -> master IK -> encoders.
// In-process it creates one VirtualBus per configured bus (bit-rate model from the config) and
// hands the console its endpoints; between processes it runs on given transports (loopback).
// step(dt) takes the frames that arrived, runs the nodes' timers and integrates dt seconds of
// physics: call it from a sim thread (MonotonicClock) or, faster than real time, from the loop
// with a ManualClock that the caller advances.
#include "core/kinematics/master_geometry.hpp"
#include "core/kinematics/slave_geometry.hpp"
#include "core/kinematics/slave_kinematics.hpp"
#include "core/text/result.hpp"
#include "hardware/can/virtual_bus.hpp"
#include "hardware/rig/rig_layout.hpp"
#include "hardware/sim/sim_drive.hpp"
#include "hardware/sim/sim_force_sensor.hpp"
#include "hardware/sim/sim_master.hpp"
#include "hardware/sim/tissue_model.hpp"

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace ns::sim {

/// An injectable fault, parsed (SimRig::parseFault) and checked against the configuration once.
enum class SimFaultType {
    HeartbeatLoss,
    DriveFault,
    SdoSilent,
    SdoIgnore,
    PowerOff,
    PdoSilent,
    BusOff,
    BusRecover,
    FrameLoss,
    FrameDelay,
    EncoderStuck,
    EncoderJump,
    ForceOverload,
    ForceNan,
    ForceStale,
    ForceSilent
};
struct SimFault {
    SimFaultType type = SimFaultType::ForceNan;
    int target = -1;         ///< node index, bus index or chain 0..3
    double value = 0;        ///< frame-loss %, frame-delay ms, encoder-jump degrees
    std::int32_t index = -1; ///< sdo-ignore's object index
    std::string text;        ///< the spec as given
};

struct SimRigOptions {
    /// Time base of the buses and nodes; default CLOCK_MONOTONIC. Use a ManualClock for tests.
    std::shared_ptr<can::BusClock> clock;
    bool modelBitTiming = true; ///< frames take their wire time at the configured bit rates
    std::uint64_t seed = 1;     ///< sensor noise
    std::size_t busQueueCapacity = 4096;
};

/// What really happened in the simulation, for tests and the GUI's "truth" overlay.
struct SimGroundTruth {
    SlavePose slavePose{}; ///< from slave FK of the true leg lengths
    SlaveStatus slaveFkStatus = SlaveStatus::InvalidInput;
    Vec4 legLengths = Vec4::Zero();   ///< m
    double needleDepth = 0;           ///< m past the RCM
    double needleVelocity = 0;        ///< m/s
    Vec3 tip = Vec3::Zero();          ///< m, base frame
    TissueLayerInfo tissue{};         ///< region, layer, forces of the phantom model
    double needleForce = 0;           ///< N, true axial force (no noise, no bias)
    Vec3 masterMu = Vec3::Zero();     ///< rad
    double handlePosition = 0;        ///< m
    Vec4 masterJoints = Vec4::Zero(); ///< rad, true phi1 (core convention)
};

class SimRig {
public:
    /// In-process rig on new virtual buses, or an Error{field, reason} for a bad configuration
    /// (e.g. {"slave", "the home pose is not reachable: ..."}).
    static Result<std::unique_ptr<SimRig>> create(const Json& config, SimRigOptions options = {});
    /// Rig on external transports, one per configured bus in order (not owned); an Error
    /// {"can.buses", "the simulated rig got N transports for M buses"} when they do not match.
    static Result<std::unique_ptr<SimRig>> create(const Json& config, std::vector<can::CanTransport*> buses,
                                                  SimRigOptions options = {});
    ~SimRig();
    SimRig(const SimRig&) = delete;
    SimRig& operator=(const SimRig&) = delete;

    /// Console endpoints, one per bus in configuration order (in-process rig only).
    std::vector<std::unique_ptr<can::VirtualEndpoint>> connectConsole(const std::string& name = "console");
    /// The virtual bus i (nullptr for a rig on external transports).
    std::shared_ptr<can::VirtualBus> virtualBus(int i) const;

    /// Processes received frames, node timers and dt seconds of physics.
    void step(double dt);

    VirtualOperator& virtualOperator() { return master_->op(); }
    SimMaster& master() { return *master_; }
    SimNode& node(RigNode n) { return *nodes_[static_cast<std::size_t>(n)]; }
    /// A leg or the needle drive; precondition (asserted): `n` is one of them.
    SimCspDrive& cspDrive(RigNode n);
    /// A master joint or the handle; precondition (asserted): `n` is one of them.
    SimCstDrive& cstDrive(RigNode n);
    SimForceSensor& forceSensor() { return *sensor_; }
    TissueModel& tissue() { return tissue_; }
    const rig::RigLayout& layout() const { return layout_; }
    const SlaveGeometry& slaveGeometry() const { return slaveGeometry_; }
    const MasterGeometry& masterGeometry() const { return masterGeometry_; }
    can::BusClock& clock() { return *clock_; }
    std::shared_ptr<can::BusClock> clockPtr() const { return clock_; }
    SimGroundTruth groundTruth() const { return truth_; }
    double simTime() const { return time_; }

    /// Fault injection by name:
    ///   heartbeat-loss:NODE, drive-fault:NODE, sdo-silent:NODE, sdo-ignore:NODE:INDEX, power-off:NODE,
    ///   pdo-silent:NODE, bus-off:BUS, bus-recover:BUS, frame-loss:PERCENT, frame-delay:MS,
    ///   encoder-stuck:CHAIN, encoder-jump:CHAIN:DEG, force-overload, force-nan, force-stale,
    ///   force-silent. NODE is a name (slave-leg-3) or an id (0x13), CHAIN 1..4.
    /// parseFault() then apply(); the parser's Error for an unknown or malformed spec.
    Status inject(const std::string& spec);
    /// The spec as a value, parsed once and checked against the configuration (whole decimal
    /// tokens, in range: frame-loss 0..100 %, frame-delay 0..1000 ms, encoder-jump -360..360 deg,
    /// chain 1..4); else an Error naming the spec (what) and the token and why (why).
    Result<SimFault> parseFault(const std::string& spec) const;
    /// Injects a parsed fault (never fails: parseFault checked it).
    void apply(const SimFault& fault);
    /// Clears every injected fault (buses back on, no loss, devices' hooks off; drive faults stay
    /// latched in the drives until the console resets them).
    void clearFaults();

private:
    // Throw ConfigError for a bad configuration (the section readers'); create() converts it.
    SimRig(const Json& config, SimRigOptions options);
    SimRig(const Json& config, rig::RigLayout layout, std::vector<can::CanTransport*> buses, SimRigOptions options);
    void build(const Json& config);
    void updatePhysics(double dt);
    int findNode(const std::string& token) const;

    rig::RigLayout layout_;
    SlaveGeometry slaveGeometry_;
    MasterGeometry masterGeometry_;
    SimRigOptions options_;
    std::shared_ptr<can::BusClock> clock_;
    std::vector<std::shared_ptr<can::VirtualBus>> vbuses_;
    std::vector<std::unique_ptr<can::VirtualEndpoint>> simEndpoints_;
    std::vector<can::CanTransport*> transports_;
    std::unique_ptr<SimMaster> master_;
    std::array<std::unique_ptr<SimNode>, kRigNodeCount> nodes_{};
    SimForceSensor* sensor_ = nullptr;
    std::vector<std::vector<SimNode*>> nodesOnBus_;
    TissueModel tissue_;
    SlaveFkState fkState_{};
    SimGroundTruth truth_{};
    double time_ = 0;
};

} // namespace ns::sim
