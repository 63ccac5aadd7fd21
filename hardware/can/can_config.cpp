#include "hardware/can/can_config.hpp"

#include "core/config/json_checks.hpp"

#include <cstdio>
#include <initializer_list>

namespace ns::can {
namespace {

std::string hex(unsigned v, int digits)
{
    char buf[16];
    std::snprintf(buf, sizeof buf, "0x%0*X", digits, v);
    return buf;
}

/// Every key of the object must be in `allowed` (catches typos and values of another kind).
void checkKeys(const JsonReader& r, std::initializer_list<const char*> allowed, const std::string& context)
{
    for (auto it = r.json().begin(); it != r.json().end(); ++it) {
        bool ok = false;
        for (const char* a : allowed)
            ok = ok || it.key() == a;
        if (ok) continue;
        std::string list;
        for (const char* a : allowed)
            list += (list.empty() ? "" : ", ") + std::string(a);
        r.fail(it.key(), "unknown field" + context + " (allowed: " + list + ")");
    }
}

double numberMm(const JsonReader& r, const char* key, double min, double max)
{
    return r.number(key, min, max) * 1e-3;
}

CanBusConfig parseBus(const JsonReader& b)
{
    CanBusConfig bus;
    bus.name = b.string("name");
    if (bus.name.empty()) b.fail("name", "must not be empty");
    bus.interface = b.string("interface");
    if (bus.interface.empty() || bus.interface.size() > 15) b.fail("interface", "must have 1 to 15 characters");
    bus.fd = b.boolean("fd");
    bus.nominalBitrateBps = b.number("nominal_bitrate_bps", 10000, 1000000);
    if (bus.fd) {
        checkKeys(b, {"name", "interface", "fd", "nominal_bitrate_bps", "data_bitrate_bps"}, " of a bus");
        // The data phase is never slower than arbitration; 10 Mbit/s is beyond today's transceivers.
        bus.dataBitrateBps = b.number("data_bitrate_bps", bus.nominalBitrateBps, 10000000);
    } else {
        if (b.has("data_bitrate_bps")) {
            b.fail("data_bitrate_bps", "only valid with \"fd\": true (classic CAN has a single bit rate)");
        }
        checkKeys(b, {"name", "interface", "fd", "nominal_bitrate_bps"}, " of a classic CAN bus");
    }
    return bus;
}

CanNodeConfig parseNode(const JsonReader& n)
{
    CanNodeConfig node;
    node.name = n.string("name");
    if (node.name.empty()) n.fail("name", "must not be empty");
    node.id = static_cast<std::uint8_t>(n.integer("id", 1, 127));
    node.bus = n.string("bus");
    const std::string kindText = n.string("kind");
    const auto kind = parseNodeKind(kindText);
    if (!kind) {
        n.fail("kind",
               "unknown kind \"" + kindText + "\" (known: joint-cst, handle-cst, leg-csp, needle-csp, force-sensor)");
    }
    node.kind = *kind;
    const std::string context = " for kind \"" + kindText + "\"";
    switch (node.kind) {
    case NodeKind::JointCst:
        checkKeys(n, {"name", "id", "bus", "kind", "counts_per_rev", "rated_torque_nm"}, context);
        node.countsPerRev = n.number("counts_per_rev", 1, 1e9);
        node.ratedTorqueNm = n.number("rated_torque_nm", 1e-3, 1000);
        break;
    case NodeKind::HandleCst:
        checkKeys(n, {"name", "id", "bus", "kind", "counts_per_mm", "rated_torque_nm", "pinion_radius_mm"}, context);
        node.countsPerMetre = n.number("counts_per_mm", 1e-3, 1e7) * 1e3;
        node.ratedTorqueNm = n.number("rated_torque_nm", 1e-3, 1000);
        node.pinionRadiusM = n.lengthMm("pinion_radius_mm", 0.1, 1000);
        break;
    case NodeKind::LegCsp:
    case NodeKind::NeedleCsp:
        checkKeys(n,
                  {"name", "id", "bus", "kind", "counts_per_mm", "max_velocity_mm_per_s", "max_acceleration_mm_per_s2",
                   "lag_time_constant_ms", "following_error_mm"},
                  context);
        node.countsPerMetre = n.number("counts_per_mm", 1e-3, 1e7) * 1e3;
        node.maxVelocityMPerS = numberMm(n, "max_velocity_mm_per_s", 1e-3, 10000);
        node.maxAccelerationMPerS2 = numberMm(n, "max_acceleration_mm_per_s2", 1e-3, 1e6);
        node.lagTimeConstantS = n.number("lag_time_constant_ms", 0, 1000) * 1e-3;
        node.followingErrorM = n.lengthMm("following_error_mm", 1e-3, 1000);
        break;
    case NodeKind::ForceSensor:
        checkKeys(n, {"name", "id", "bus", "kind", "range_n"}, context);
        node.rangeN = n.number("range_n", 0.01, 10000);
        break;
    }
    return node;
}

/// The cycle, the heartbeats, the timeouts and the console's node id.
void readTiming(const JsonReader& can, CanConfig& c)
{
    c.periodS = static_cast<double>(can.integer("period_us", 100, 100000)) * 1e-6;
    c.syncCobId = static_cast<std::uint16_t>(can.integer("sync_cob_id", 1, 0x7FF));
    c.consoleNodeId = static_cast<std::uint8_t>(can.integer("console_node_id", 1, 127));
    c.consoleHeartbeatS = can.number("console_heartbeat_ms", 1, 65535) * 1e-3;
    c.nodeHeartbeatS = can.number("node_heartbeat_ms", 1, 65535) * 1e-3;
    c.heartbeatTimeoutFactor = can.number("heartbeat_timeout_factor", 1.5, 20);
    c.sdoTimeoutS = can.number("sdo_timeout_ms", 1, 10000) * 1e-3;
    c.bootTimeoutS = can.number("boot_timeout_ms", 10, 600000) * 1e-3;
    c.bootRetries = static_cast<int>(can.integer("boot_retries", 0, 100));
    c.pdoStaleCycles = static_cast<int>(can.integer("pdo_stale_cycles", 1, 10000));
    if (c.consoleHeartbeatS < c.periodS - 1e-12) {
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      "the console sends at most one heartbeat per control cycle: %g ms is shorter than period_us %g",
                      c.consoleHeartbeatS * 1e3, c.periodS * 1e6);
        can.fail("console_heartbeat_ms", buf);
    }
}

/// The buses: at least one, names and interfaces unique.
void readBuses(const JsonReader& can, CanConfig& c)
{
    const Json& buses = can.array("buses");
    if (buses.empty()) can.fail("buses", "needs at least one bus");
    for (std::size_t i = 0; i < buses.size(); ++i) {
        const JsonReader b = can.element("buses", i);
        CanBusConfig bus = parseBus(b);
        for (const auto& other : c.buses) {
            if (other.name == bus.name) b.fail("name", "bus name \"" + bus.name + "\" is used twice");
            if (other.interface == bus.interface) {
                b.fail("interface",
                       "interface \"" + bus.interface + "\" is already used by bus \"" + other.name + "\"");
            }
        }
        c.buses.push_back(std::move(bus));
    }
}

/// The nodes (after the buses): at least one, each on a configured bus, names unique, ids unique
/// per bus and not the console's.
void readNodes(const JsonReader& can, CanConfig& c)
{
    const Json& nodes = can.array("nodes");
    if (nodes.empty()) can.fail("nodes", "needs at least one node");
    for (std::size_t i = 0; i < nodes.size(); ++i) {
        const JsonReader n = can.element("nodes", i);
        CanNodeConfig node = parseNode(n);
        if (!c.findBus(node.bus)) {
            std::string known;
            for (const auto& b : c.buses)
                known += (known.empty() ? "" : ", ") + b.name;
            n.fail("bus", "no bus named \"" + node.bus + "\" (buses: " + known + ")");
        }
        if (node.id == c.consoleNodeId) {
            n.fail("id", "node id " + hex(node.id, 2) + " is the console's own (console_node_id)");
        }
        for (const auto& other : c.nodes) {
            if (other.name == node.name) n.fail("name", "node name \"" + node.name + "\" is used twice");
            if (other.bus == node.bus && other.id == node.id) {
                n.fail("id", "node id " + hex(node.id, 2) + " is already used by \"" + other.name + "\" on bus \"" +
                                 node.bus + "\"");
            }
        }
        c.nodes.push_back(std::move(node));
    }
}

/// The SYNC COB-ID must not be one of the predefined connection set's identifiers in use.
void checkSyncCobId(const JsonReader& can, const CanConfig& c)
{
    struct Obj {
        unsigned base;
        const char* what;
    };
    for (const auto& node : c.nodes) {
        for (Obj o : {Obj{0x080, "EMCY"}, Obj{0x180, "TPDO1"}, Obj{0x200, "RPDO1"}, Obj{0x580, "SDO response"},
                      Obj{0x600, "SDO request"}, Obj{0x700, "heartbeat"}}) {
            if (c.syncCobId == o.base + node.id) {
                can.fail("sync_cob_id", hex(c.syncCobId, 3) + " collides with the " + o.what + " of node \"" +
                                            node.name + "\" (id " + hex(node.id, 2) + ")");
            }
        }
    }
    if (c.syncCobId == 0x700u + c.consoleNodeId) {
        can.fail("sync_cob_id", hex(c.syncCobId, 3) + " collides with the console's heartbeat");
    }
}

} // namespace

const char* toString(NodeKind kind)
{
    switch (kind) {
    case NodeKind::JointCst: return "joint-cst";
    case NodeKind::HandleCst: return "handle-cst";
    case NodeKind::LegCsp: return "leg-csp";
    case NodeKind::NeedleCsp: return "needle-csp";
    case NodeKind::ForceSensor: return "force-sensor";
    }
    return "unknown";
}

std::optional<NodeKind> parseNodeKind(const std::string& text)
{
    for (NodeKind k :
         {NodeKind::JointCst, NodeKind::HandleCst, NodeKind::LegCsp, NodeKind::NeedleCsp, NodeKind::ForceSensor}) {
        if (text == toString(k)) return k;
    }
    return std::nullopt;
}

bool hasRpdo(NodeKind kind)
{
    return kind != NodeKind::ForceSensor;
}
bool hasTpdo(NodeKind)
{
    return true;
}

CanConfig CanConfig::fromJson(const JsonReader& can)
{
    CanConfig c;
    allowOnlyKeys(can, {"period_us", "sync_cob_id", "console_node_id", "console_heartbeat_ms", "node_heartbeat_ms",
                        "heartbeat_timeout_factor", "sdo_timeout_ms", "boot_timeout_ms", "boot_retries",
                        "pdo_stale_cycles", "buses", "nodes"});
    readTiming(can, c);
    readBuses(can, c);
    readNodes(can, c);
    checkSyncCobId(can, c);
    return c;
}

const CanBusConfig* CanConfig::findBus(const std::string& name) const
{
    for (const auto& b : buses)
        if (b.name == name) return &b;
    return nullptr;
}

const CanNodeConfig* CanConfig::findNode(const std::string& name) const
{
    for (const auto& n : nodes)
        if (n.name == name) return &n;
    return nullptr;
}

std::vector<const CanNodeConfig*> CanConfig::nodesOnBus(const std::string& bus) const
{
    std::vector<const CanNodeConfig*> out;
    for (const auto& n : nodes)
        if (n.bus == bus) out.push_back(&n);
    return out;
}

} // namespace ns::can
