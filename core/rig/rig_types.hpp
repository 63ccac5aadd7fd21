#pragma once
// The plain data that crosses the hardware boundary every cycle, in SI units.
// hardware/ converts counts, per-mille torque and mN to and from these.
#include <array>
#include <cstdint>

namespace ns {

/// Nodes of the rig, in a fixed order used by RigState::nodes and RigCommand::driveRequest.
enum class RigNode : std::uint8_t {
    MasterJoint1,
    MasterJoint2,
    MasterJoint3,
    MasterJoint4,
    MasterHandle,
    SlaveLeg1,
    SlaveLeg2,
    SlaveLeg3,
    SlaveLeg4,
    NeedleDrive,
    ForceSensor,
    Count
};
constexpr std::size_t kRigNodeCount = static_cast<std::size_t>(RigNode::Count);
const char* toString(RigNode n);

/// CiA 402 state as decoded from the statusword (sensor: Operational or Fault only).
enum class DriveState : std::uint8_t {
    Unknown,
    NotReadyToSwitchOn,
    SwitchOnDisabled,
    ReadyToSwitchOn,
    SwitchedOn,
    OperationEnabled,
    QuickStopActive,
    FaultReactionActive,
    Fault
};
const char* toString(DriveState s);

enum class NmtState : std::uint8_t { Unknown, Initialising, PreOperational, Operational, Stopped };
const char* toString(NmtState s);

struct NodeHealth {
    NmtState nmt = NmtState::Unknown;
    DriveState drive = DriveState::Unknown;
    bool heartbeatOk = false;       ///< heartbeat seen within its timeout
    double heartbeatAge = 0;        ///< s since the last heartbeat
    double pdoAge = 0;              ///< s since the last TPDO
    bool pdoStale = false;          ///< no TPDO in the configured staleness window
    std::uint16_t lastEmcyCode = 0; ///< 0 = none since the last fault reset
    std::uint32_t emcyCount = 0;
};

struct RigState {
    double time = 0; ///< s, monotonic, at the read
    /// Encoder angle of chains 1..4, rad (counts / counts_per_rev x 2 pi). The hardware does NOT
    /// apply encoder offsets and directions: MasterGeometry::jointFromEncoder gives phi1.
    std::array<double, 4> masterJoint{};
    double handlePosition = 0;         ///< m along the handle stroke
    std::array<double, 4> legLength{}; ///< m
    double needleDepth = 0;            ///< m past the RCM, positive into the body
    double needleForce = 0;            ///< N, axial, positive resisting insertion (sensor raw, SI)
    bool forceOverload = false;
    bool forceSensorFault = false;
    std::uint8_t forceCounter = 0; ///< rolling counter from the sensor
    std::array<NodeHealth, kRigNodeCount> nodes{};
    bool busOff = false;               ///< any bus in bus-off
    std::uint32_t malformedFrames = 0; ///< total counted and discarded since activate
};

enum class DriveRequest : std::uint8_t {
    Hold,      ///< keep the current state (no transition requested)
    Enable,    ///< bring up to Operation enabled
    QuickStop, ///< controlword quick stop
    Disable,   ///< switch off
    FaultReset ///< rising edge of controlword bit 7 (only on explicit operator re-arm)
};

struct RigCommand {
    std::array<double, 4> masterJointTorque{}; ///< N m at the motor (encoder frame), CST on the four master joints
    /// N on the operator's hand, positive towards increasing handle position (CST on the handle drive).
    double handleForce = 0;
    std::array<double, 4> legTarget{};                      ///< m, CSP targets
    double needleDepthTarget = 0;                           ///< m, CSP target of the needle drive
    std::array<DriveRequest, kRigNodeCount> driveRequest{}; ///< per node
};

} // namespace ns
