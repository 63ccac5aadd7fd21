#include "hardware/rig/rig_layout.hpp"

#include "core/config/config_schema.hpp"
#include "hardware/canopen/canopen_codec.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>

namespace ns::rig {
namespace {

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

/// The position ranges of the axes (SI), from the slave's and the master's sections.
struct PositionRanges {
    double legMin = 0, legMax = 0; ///< m
    double needleStroke = 0;       ///< m
    double handleStroke = 0;       ///< m
};

PositionRanges positionRanges(const JsonReader& top)
{
    const JsonReader slave = top.object("slave");
    const JsonReader master = top.object("master");
    PositionRanges p;
    p.legMin = slave.lengthMm("leg_min_mm", 1, 1000);
    p.legMax = slave.lengthMm("leg_max_mm", 1, 1000);
    p.needleStroke = slave.lengthMm("needle_stroke_mm", 1, 1000);
    p.handleStroke = master.lengthMm("handle_stroke_mm", 1, 1000);
    return p;
}

void copyTiming(const can::CanConfig& c, RigLayout& l)
{
    l.period = c.periodS;
    l.syncCobId = c.syncCobId;
    l.consoleNodeId = c.consoleNodeId;
    l.consoleHeartbeatPeriod = c.consoleHeartbeatS;
    l.nodeHeartbeatPeriod = c.nodeHeartbeatS;
    l.heartbeatTimeoutFactor = c.heartbeatTimeoutFactor;
    l.sdoTimeout = c.sdoTimeoutS;
    l.bootTimeout = c.bootTimeoutS;
    l.bootRetries = c.bootRetries;
    l.pdoStaleCycles = c.pdoStaleCycles;
}

BusLayout busLayout(const can::CanBusConfig& b)
{
    BusLayout bl;
    bl.name = b.name;
    bl.interface = b.interface;
    bl.fd = b.fd;
    bl.nominalBitrate = b.nominalBitrateBps;
    bl.dataBitrate = b.fd && b.dataBitrateBps > 0 ? b.dataBitrateBps : b.nominalBitrateBps;
    return bl;
}

/// Encoder scale and position range by kind; refuses a range that does not fit 32-bit counts.
void setEncoderRange(NodeLayout& n, const can::CanNodeConfig& cn, const PositionRanges& ranges, const JsonReader& r)
{
    switch (n.kind) {
    case NodeKind::JointCst:
        n.countsPerUnit = cn.countsPerRev / (2.0 * std::numbers::pi);
        n.positionMin = -std::numbers::pi;
        n.positionMax = std::numbers::pi;
        break;
    case NodeKind::HandleCst:
        n.countsPerUnit = cn.countsPerMetre;
        n.positionMin = 0;
        n.positionMax = ranges.handleStroke;
        break;
    case NodeKind::LegCsp:
        n.countsPerUnit = cn.countsPerMetre;
        n.positionMin = ranges.legMin;
        n.positionMax = ranges.legMax;
        break;
    case NodeKind::NeedleCsp:
        n.countsPerUnit = cn.countsPerMetre;
        n.positionMin = 0;
        n.positionMax = ranges.needleStroke;
        break;
    case NodeKind::ForceSensor: n.countsPerUnit = 1; break;
    }
    // Positions must be representable as 32-bit encoder counts.
    if (std::abs(n.positionMax * n.countsPerUnit) > 2.0e9 || std::abs(n.positionMin * n.countsPerUnit) > 2.0e9) {
        r.fail(n.kind == NodeKind::JointCst ? "counts_per_rev" : "counts_per_mm",
               "the position range does not fit 32-bit encoder counts");
    }
}

/// The node's role, from its name (unknown names refused).
RigNode nodeRole(const can::CanNodeConfig& cn, const JsonReader& r)
{
    const RigNode role = roleByName(cn.name);
    if (role == RigNode::Count) {
        r.fail("name", "unknown node \"" + cn.name +
                           "\" (the rig has master-joint-1..4, master-handle, slave-leg-1..4, needle-drive, "
                           "force-sensor)");
    }
    return role;
}

/// One node's layout in its role (all but its bus index); refuses a kind other than the role's.
NodeLayout nodeLayout(const can::CanNodeConfig& cn, RigNode role, const JsonReader& r, const PositionRanges& ranges)
{
    NodeLayout n;
    n.name = cn.name;
    n.role = role;
    n.id = cn.id;
    n.kind = cn.kind;
    if (n.kind != kindForRole(n.role)) {
        r.fail("kind", "node \"" + n.name + "\" must be of kind \"" + can::toString(kindForRole(n.role)) + "\"");
    }
    n.ratedTorque = cn.ratedTorqueNm;
    n.pinionRadius = cn.pinionRadiusM;
    n.maxVelocity = cn.maxVelocityMPerS;
    n.maxAcceleration = cn.maxAccelerationMPerS2;
    n.lagTimeConstant = cn.lagTimeConstantS;
    n.followingError = cn.followingErrorM;
    n.rangeN = cn.rangeN;
    setEncoderRange(n, cn, ranges, r);
    return n;
}

} // namespace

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
    checkConfigRoot(root); // a whole configuration: refuse unknown sections and other schemas
    const JsonReader top(root, "");
    return fromCanConfig(can::CanConfig::fromJson(top.object("can")), top);
}

RigLayout RigLayout::fromCanConfig(const can::CanConfig& c, const JsonReader& top)
{
    const JsonReader can = top.object("can");
    RigLayout l;
    copyTiming(c, l);
    for (const auto& b : c.buses)
        l.buses.push_back(busLayout(b));

    const PositionRanges ranges = positionRanges(top);
    std::array<bool, kRigNodeCount> seen{};
    for (std::size_t i = 0; i < c.nodes.size(); ++i) {
        const JsonReader r = can.element("nodes", i);
        const RigNode role = nodeRole(c.nodes[i], r);
        const auto idx = static_cast<std::size_t>(role);
        if (seen[idx]) r.fail("name", "node \"" + c.nodes[i].name + "\" is configured twice");
        seen[idx] = true;
        l.nodes[idx] = nodeLayout(c.nodes[i], role, r, ranges);
        l.nodes[idx].bus = l.busIndex(c.nodes[i].bus);
    }
    for (std::size_t i = 0; i < kRigNodeCount; ++i) {
        if (!seen[i]) {
            can.fail("nodes", std::string("node \"") + toString(static_cast<RigNode>(i)) + "\" is not configured");
        }
    }
    return l;
}

} // namespace ns::rig
