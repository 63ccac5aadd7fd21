#include "hardware/rig/rig_layout.hpp"

#include "hardware/canopen/canopen_codec.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>

namespace ns::rig {
namespace {

NodeKind parseKind(const JsonReader& r)
{
    const std::string k = r.string("kind");
    if (k == "joint-cst") return NodeKind::JointCst;
    if (k == "handle-cst") return NodeKind::HandleCst;
    if (k == "leg-csp") return NodeKind::LegCsp;
    if (k == "needle-csp") return NodeKind::NeedleCsp;
    if (k == "force-sensor") return NodeKind::ForceSensor;
    r.fail("kind", "unknown kind \"" + k + "\" (expected joint-cst, handle-cst, leg-csp, needle-csp or force-sensor)");
}

NodeKind kindForRole(RigNode n)
{
    switch (n) {
    case RigNode::MasterJoint1:
    case RigNode::MasterJoint2:
    case RigNode::MasterJoint3:
    case RigNode::MasterJoint4: return NodeKind::JointCst;
    case RigNode::MasterHandle: return NodeKind::HandleCst;
    case RigNode::SlaveLeg1:
    case RigNode::SlaveLeg2:
    case RigNode::SlaveLeg3:
    case RigNode::SlaveLeg4: return NodeKind::LegCsp;
    case RigNode::NeedleDrive: return NodeKind::NeedleCsp;
    default: return NodeKind::ForceSensor;
    }
}

RigNode roleByName(const std::string& name)
{
    for (std::size_t i = 0; i < kRigNodeCount; ++i) {
        if (name == toString(static_cast<RigNode>(i))) return static_cast<RigNode>(i);
    }
    return RigNode::Count;
}

std::string hex(unsigned v)
{
    char buf[16];
    std::snprintf(buf, sizeof buf, "0x%02X", v);
    return buf;
}

} // namespace

const char* toString(NodeKind k)
{
    switch (k) {
    case NodeKind::JointCst: return "joint-cst";
    case NodeKind::HandleCst: return "handle-cst";
    case NodeKind::LegCsp: return "leg-csp";
    case NodeKind::NeedleCsp: return "needle-csp";
    case NodeKind::ForceSensor: return "force-sensor";
    }
    return "unknown";
}

std::int8_t NodeLayout::modeOfOperation() const
{
    return isCsp() ? canopen::kModeCsp : canopen::kModeCst;
}

std::uint32_t expectedDeviceType(NodeKind k)
{
    return k == NodeKind::ForceSensor ? 0x00000194u : 0x00020192u;
}

int RigLayout::busIndex(const std::string& name) const
{
    for (std::size_t i = 0; i < buses.size(); ++i)
        if (buses[i].name == name) return static_cast<int>(i);
    return -1;
}

RigNode RigLayout::roleOf(int bus, std::uint8_t id) const
{
    for (const auto& n : nodes)
        if (n.bus == bus && n.id == id) return n.role;
    return RigNode::Count;
}

RigLayout RigLayout::fromJson(const Json& root)
{
    const JsonReader top(root, "");
    const JsonReader can = top.object("can");
    RigLayout l;
    l.period = can.number("period_us", 100, 100000) * 1e-6;
    l.syncCobId = static_cast<std::uint16_t>(can.integer("sync_cob_id", 0x001, 0x7FF));
    l.consoleNodeId = static_cast<std::uint8_t>(can.integer("console_node_id", 1, 127));
    l.consoleHeartbeatPeriod = can.number("console_heartbeat_ms", 1, 10000) * 1e-3;
    l.nodeHeartbeatPeriod = can.number("node_heartbeat_ms", 1, 10000) * 1e-3;
    l.heartbeatTimeoutFactor = can.number("heartbeat_timeout_factor", 1.5, 100);
    l.sdoTimeout = can.number("sdo_timeout_ms", 1, 10000) * 1e-3;
    l.bootTimeout = can.number("boot_timeout_ms", 10, 600000) * 1e-3;
    l.bootRetries = static_cast<int>(can.integer("boot_retries", 0, 100));
    l.pdoStaleCycles = static_cast<int>(can.integer("pdo_stale_cycles", 1, 10000));
    if (l.consoleHeartbeatPeriod < l.period) {
        can.fail("console_heartbeat_ms", "must not be shorter than the control period (" +
                                             std::to_string(l.period * 1e3) + " ms)");
    }

    const Json& buses = can.array("buses");
    if (buses.empty()) can.fail("buses", "at least one bus is required");
    for (std::size_t i = 0; i < buses.size(); ++i) {
        const JsonReader b = can.element("buses", i);
        BusLayout bl;
        bl.name = b.string("name");
        if (bl.name.empty()) b.fail("name", "must not be empty");
        if (l.busIndex(bl.name) >= 0) b.fail("name", "duplicate bus name \"" + bl.name + "\"");
        bl.interface = b.stringOr("interface", bl.name);
        bl.fd = b.booleanOr("fd", false);
        bl.nominalBitrate = b.number("nominal_bitrate_bps", 10e3, 1e6);
        bl.dataBitrate = bl.fd ? b.number("data_bitrate_bps", bl.nominalBitrate, 12e6) : bl.nominalBitrate;
        l.buses.push_back(bl);
    }

    const JsonReader slave = top.object("slave");
    const JsonReader master = top.object("master");
    const double legMin = slave.lengthMm("leg_min_mm", 1, 1000);
    const double legMax = slave.lengthMm("leg_max_mm", 1, 1000);
    const double needleStroke = slave.lengthMm("needle_stroke_mm", 1, 1000);
    const double handleStroke = master.lengthMm("handle_stroke_mm", 1, 1000);

    const Json& nodes = can.array("nodes");
    std::array<bool, kRigNodeCount> seen{};
    for (std::size_t i = 0; i < nodes.size(); ++i) {
        const JsonReader r = can.element("nodes", i);
        NodeLayout n;
        n.name = r.string("name");
        n.role = roleByName(n.name);
        if (n.role == RigNode::Count) {
            r.fail("name", "unknown node \"" + n.name +
                               "\" (expected master-joint-1..4, master-handle, slave-leg-1..4, needle-drive, "
                               "force-sensor)");
        }
        const auto idx = static_cast<std::size_t>(n.role);
        if (seen[idx]) r.fail("name", "node \"" + n.name + "\" is configured twice");
        seen[idx] = true;
        n.id = static_cast<std::uint8_t>(r.integer("id", 1, 127));
        if (n.id == l.consoleNodeId) r.fail("id", "id " + hex(n.id) + " is the console's own node id");
        const std::string busName = r.string("bus");
        n.bus = l.busIndex(busName);
        if (n.bus < 0) r.fail("bus", "unknown bus \"" + busName + "\"");
        for (const auto& other : l.nodes) {
            if (other.role != RigNode::Count && other.bus == n.bus && other.id == n.id) {
                r.fail("id", "id " + hex(n.id) + " is already used by " + other.name + " on bus " + busName);
            }
        }
        n.kind = parseKind(r);
        if (n.kind != kindForRole(n.role)) {
            r.fail("kind", std::string("node ") + n.name + " must be of kind " + toString(kindForRole(n.role)));
        }
        switch (n.kind) {
        case NodeKind::JointCst:
            n.countsPerUnit = r.number("counts_per_rev", 16, 1 << 30) / (2.0 * std::numbers::pi);
            n.ratedTorque = r.number("rated_torque_nm", 1e-4, 1000);
            n.positionMin = -std::numbers::pi;
            n.positionMax = std::numbers::pi;
            break;
        case NodeKind::HandleCst:
            n.countsPerUnit = r.number("counts_per_mm", 1, 1e7) * 1e3;
            n.ratedTorque = r.number("rated_torque_nm", 1e-4, 1000);
            n.pinionRadius = r.lengthMm("pinion_radius_mm", 0.1, 1000);
            n.positionMin = 0;
            n.positionMax = handleStroke;
            break;
        case NodeKind::LegCsp:
        case NodeKind::NeedleCsp:
            n.countsPerUnit = r.number("counts_per_mm", 1, 1e7) * 1e3;
            n.maxVelocity = r.number("max_velocity_mm_per_s", 0.01, 10000) * 1e-3;
            n.maxAcceleration = r.number("max_acceleration_mm_per_s2", 0.01, 1e6) * 1e-3;
            n.lagTimeConstant = r.number("lag_time_constant_ms", 0.01, 10000) * 1e-3;
            n.followingError = r.lengthMm("following_error_mm", 0.001, 1000);
            n.positionMin = n.kind == NodeKind::LegCsp ? legMin : 0.0;
            n.positionMax = n.kind == NodeKind::LegCsp ? legMax : needleStroke;
            break;
        case NodeKind::ForceSensor: n.rangeN = r.number("range_n", 0.01, 10000); break;
        }
        // Position limits must be representable as i32 counts.
        if (std::abs(n.positionMax * n.countsPerUnit) > 2.0e9 || std::abs(n.positionMin * n.countsPerUnit) > 2.0e9) {
            r.fail(n.kind == NodeKind::JointCst ? "counts_per_rev" : "counts_per_mm",
                   "the position range does not fit 32-bit encoder counts");
        }
        l.nodes[idx] = n;
    }
    for (std::size_t i = 0; i < kRigNodeCount; ++i) {
        if (!seen[i]) {
            can.fail("nodes", std::string("node \"") + toString(static_cast<RigNode>(i)) + "\" is not configured");
        }
    }
    return l;
}

} // namespace ns::rig
