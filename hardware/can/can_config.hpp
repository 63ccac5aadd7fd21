#pragma once
// The "can" section of the rig configuration: buses, nodes, the control period, heartbeat and
// timeout settings. Parsed and validated once at start-up (errors name the field, the value
// and the allowed range), then const. SI units inside: s, m, N·m, N; counts per rev / per m.
#include "core/config/json_reader.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace ns::can {

/// Device kinds of the protocol (docs: CAN_PROTOCOL.md).
enum class NodeKind : std::uint8_t {
    JointCst,    ///< "joint-cst": master base-joint drive + encoder, cyclic synchronous torque
    HandleCst,   ///< "handle-cst": master insertion handle (rack and pinion), CST force reflection
    LegCsp,      ///< "leg-csp": slave UPS leg linear actuator, cyclic synchronous position
    NeedleCsp,   ///< "needle-csp": needle lead-screw drive, CSP
    ForceSensor, ///< "force-sensor": 1-DOF needle force sensor, TPDO only
};
const char* toString(NodeKind kind);
std::optional<NodeKind> parseNodeKind(const std::string& text);
/// The console sends this node an RPDO every cycle (every kind except the force sensor).
bool hasRpdo(NodeKind kind);
/// The node sends a TPDO every cycle (all kinds).
bool hasTpdo(NodeKind kind);

struct CanBusConfig {
    std::string name;      ///< "master", "slave"
    std::string interface; ///< SocketCAN interface (or loopback bus) name
    bool fd = false;
    double nominalBitrateBps = 0; ///< arbitration (classic: the only) bit rate
    double dataBitrateBps = 0;    ///< FD data-phase bit rate; 0 on classic buses
};

struct CanNodeConfig {
    std::string name;
    std::uint8_t id = 0; ///< CANopen node id 1..127
    std::string bus;
    NodeKind kind = NodeKind::JointCst;
    // Per-kind figures; 0 where the kind has none.
    double countsPerRev = 0;          ///< joint-cst: encoder counts per revolution
    double countsPerMetre = 0;        ///< handle-cst, *-csp: counts per metre (file: counts_per_mm)
    double ratedTorqueNm = 0;         ///< *-cst: rated torque (CiA 402 torque unit = 1/1000 of it)
    double pinionRadiusM = 0;         ///< handle-cst
    double maxVelocityMPerS = 0;      ///< *-csp
    double maxAccelerationMPerS2 = 0; ///< *-csp
    double lagTimeConstantS = 0;      ///< *-csp: first-order position lag of the drive
    double followingErrorM = 0;       ///< *-csp: following-error window (0x6065)
    double rangeN = 0;                ///< force-sensor: measuring range
};

struct CanConfig {
    double periodS = 0.001; ///< control cycle = SYNC period (file: period_us)
    std::uint16_t syncCobId = 0x080;
    std::uint8_t consoleNodeId = 0x7F;
    double consoleHeartbeatS = 0.010;
    double nodeHeartbeatS = 0.020;
    double heartbeatTimeoutFactor = 3; ///< consumer timeout = factor x producer period
    double sdoTimeoutS = 0.050;
    double bootTimeoutS = 2.0;
    int bootRetries = 3;
    int pdoStaleCycles = 5;
    std::vector<CanBusConfig> buses;
    std::vector<CanNodeConfig> nodes;

    /// Parses and validates the section (reader positioned on the "can" object); throws
    /// ns::ConfigError naming the field, e.g. "can.nodes[3].id: ...".
    static CanConfig fromJson(const JsonReader& can);

    const CanBusConfig* findBus(const std::string& name) const;
    const CanNodeConfig* findNode(const std::string& name) const;
    std::vector<const CanNodeConfig*> nodesOnBus(const std::string& bus) const;
};

} // namespace ns::can
