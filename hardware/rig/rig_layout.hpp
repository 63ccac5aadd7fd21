#pragma once
// The rig's CAN layout as CanopenRig and SimRig need it: buses, the eleven nodes with their ids,
// kinds and conversion factors, the control period and the heartbeat / SDO / boot settings.
// Built from the "can" section as hardware/can/can_config parses and validates it (CanConfig),
// plus what the rig needs beyond it: each node's role (RigNode, by its name), the stroke limits
// of "slave" and "master" for 0x607D, and the conversion factors per SI unit. SI units: s, m,
// rad, N m, N.
#include "core/config/json_reader.hpp"
#include "core/rig/rig_types.hpp"
#include "hardware/can/can_config.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace ns::rig {

using NodeKind = can::NodeKind;

struct BusLayout {
    std::string name;      ///< "master", "slave"
    std::string interface; ///< e.g. "vcan-master", "can0"
    bool fd = false;
    double nominalBitrate = 1e6; ///< bit/s
    double dataBitrate = 5e6;    ///< bit/s (FD data phase)
};

struct NodeLayout {
    RigNode role = RigNode::Count;
    std::string name;
    std::uint8_t id = 0;
    int bus = 0; ///< index into RigLayout::buses
    NodeKind kind = NodeKind::JointCst;
    /// Encoder counts per SI unit: per rad (joints), per m (handle, legs, needle).
    double countsPerUnit = 1;
    double ratedTorque = 0;                  ///< N m (CST drives)
    double pinionRadius = 0;                 ///< m (handle)
    double maxVelocity = 0;                  ///< m/s (CSP drives)
    double maxAcceleration = 0;              ///< m/s^2 (CSP drives)
    double lagTimeConstant = 0;              ///< s (CSP drives)
    double followingError = 0;               ///< m (CSP drives)
    double positionMin = 0, positionMax = 0; ///< m, software position limits written to 0x607D (CSP drives, handle)
    double rangeN = 0;                       ///< force sensor range, N
    bool isDrive() const { return kind != NodeKind::ForceSensor; }
    bool isCsp() const { return kind == NodeKind::LegCsp || kind == NodeKind::NeedleCsp; }
    std::int8_t modeOfOperation() const;
};

struct RigLayout {
    double period = 1e-3; ///< s, control period = SYNC period = 0x1006
    std::uint16_t syncCobId = 0x080;
    std::uint8_t consoleNodeId = 0x7F;
    double consoleHeartbeatPeriod = 0.010; ///< s
    double nodeHeartbeatPeriod = 0.020;    ///< s, written to 0x1017 of every node
    double heartbeatTimeoutFactor = 3;     ///< consumer timeout = factor x producer period
    double sdoTimeout = 0.050;             ///< s
    double bootTimeout = 2.0;              ///< s, per boot attempt
    int bootRetries = 3;                   ///< attempts after the first failed one
    int pdoStaleCycles = 5;
    std::vector<BusLayout> buses;
    std::array<NodeLayout, kRigNodeCount> nodes{}; ///< indexed by RigNode

    const NodeLayout& node(RigNode n) const { return nodes[static_cast<std::size_t>(n)]; }
    /// Index of the bus named `name`, -1 if none.
    int busIndex(const std::string& name) const;
    /// Role of the node with that id on that bus, RigNode::Count if none.
    RigNode roleOf(int bus, std::uint8_t id) const;

    /// Reads the rig configuration's "can" section (CanConfig) and the limits in "slave" and
    /// "master"; every RigNode must be configured once, with the kind its role needs. Throws
    /// ConfigError naming the field (e.g. "can.nodes[3].name") and the reason.
    static RigLayout fromJson(const Json& root);
    /// The same from an already parsed CanConfig (`can` names the section in messages).
    static RigLayout fromCanConfig(const can::CanConfig& config, const JsonReader& root);
};

/// Device type (object 0x1000) a node of that kind must report: CiA 402 servo drive
/// (0x00020192) for drives, CiA 404 measuring device (0x00000194) for the force sensor.
std::uint32_t expectedDeviceType(NodeKind k);

} // namespace ns::rig
