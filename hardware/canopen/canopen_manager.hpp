#pragma once
// The console's CANopen manager over one or more buses: NMT master, SYNC producer, heartbeat
// producer (console node id) and consumer (per-node timeouts), EMCY history, one SDO client per
// node, the CiA 402 view of each drive, and the latest TPDO of each node.
//
// processInput() drains every bus and dispatches each frame by COB-ID. A frame that is not what
// the configured nodes may send (wrong DLC, unknown COB-ID, an SDO that answers no pending
// transfer of ours, a PDO from a node that is not Operational, bad content, RTR/extended ids) is
// counted per kind and never decoded as data. Real-time safe after construction: fixed tables,
// no allocation, no exceptions.
#include "core/rig/rig_types.hpp"
#include "hardware/can/transport.hpp"
#include "hardware/canopen/canopen_codec.hpp"
#include "hardware/canopen/cia402_drive.hpp"
#include "hardware/canopen/cob_id.hpp"
#include "hardware/canopen/emcy.hpp"
#include "hardware/canopen/heartbeat.hpp"
#include "hardware/canopen/sdo_client.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace ns::canopen {

enum class TpdoLayout : std::uint8_t { None, Drive, Force };

/// A configured node as the manager sees it.
struct NodeSpec {
    std::string name;
    std::uint8_t id = 0;
    int bus = 0;
    TpdoLayout tpdo = TpdoLayout::Drive;
    std::int64_t heartbeatTimeoutNs = 60'000'000; ///< consumer timeout of this node's heartbeat
};

enum class MalformedKind : std::uint8_t {
    WrongDlc,          ///< a known COB-ID with the wrong payload length
    UnknownCobId,      ///< no configured node / service uses that COB-ID on that bus
    SdoNotForUs,       ///< SDO that answers no transfer of ours (other node, other object, other client)
    PdoNotOperational, ///< PDO from a node the manager does not hold Operational
    InvalidContent,    ///< right length, invalid content (heartbeat state, SDO command specifier)
    Unsupported,       ///< RTR or 29-bit frames (not used by this protocol)
    Count
};
constexpr std::size_t kMalformedKindCount = static_cast<std::size_t>(MalformedKind::Count);
const char* toString(MalformedKind k);

struct ManagerStatistics {
    std::uint64_t framesIn = 0;
    std::uint64_t framesOut = 0;
    std::uint64_t sendFailures = 0;
    std::uint64_t errorFrames = 0;
    std::uint64_t busOffEvents = 0;
    std::array<std::uint64_t, kMalformedKindCount> malformed{};
    std::uint64_t sdoAborts = 0; ///< transfers aborted by a server (or by us on a protocol error)
    std::uint64_t sdoTimeouts = 0;
    std::uint64_t emcyFrames = 0;
    std::uint64_t syncsSent = 0;
    std::uint64_t heartbeatLosses = 0;
    std::uint64_t pdosIn = 0;
    std::uint64_t malformedTotal() const
    {
        std::uint64_t t = 0;
        for (auto m : malformed)
            t += m;
        return t;
    }
};

/// What the manager knows about one node.
struct NodeRuntime {
    NodeSpec spec;
    HeartbeatConsumer heartbeat;
    SdoClient sdo;
    Cia402Drive drive;
    NmtState nmt = NmtState::Unknown; ///< the console's view: last command, corrected by heartbeats
    std::int64_t nmtCommandNs = 0;
    bool nmtCommanded = false;
    DriveFeedback feedback{};
    ForceSample force{};
    bool pdoSeen = false;
    std::int64_t lastPdoNs = 0;
    std::uint64_t pdoCount = 0;
    std::uint16_t lastEmcyCode = 0; ///< 0 after an EMCY "error reset" or none yet
    std::uint32_t emcyCount = 0;
    bool bootUpSeen = false; ///< boot-up message since the last markBootUpsUnseen()
};

class CanopenManager {
public:
    /// buses[i] is the transport of bus i (not owned; must outlive the manager).
    CanopenManager(std::vector<NodeSpec> nodes, std::vector<can::CanTransport*> buses, std::uint8_t consoleNodeId,
                   std::int64_t consoleHeartbeatPeriodNs, std::uint16_t syncCobId = kSyncCobId);

    /// Drains every bus (at most maxFramesPerBus each) and dispatches; polls SDO and heartbeat
    /// timeouts. Returns the number of frames taken. Real-time safe.
    std::size_t processInput(std::int64_t nowNs, std::size_t maxFramesPerBus = 4096);

    /// Sends on one bus, counting the frame (and a failure, noting bus-off). Real-time safe.
    bool send(int bus, const CanFrame& frame);
    /// NMT command to one node (index) or to all nodes on every bus (index < 0, node id 0).
    void sendNmt(NmtCommand cmd, int nodeIndex, std::int64_t nowNs);
    /// SYNC on every bus.
    void sendSync();
    /// The console heartbeat on every bus when due.
    void produceHeartbeat(std::int64_t nowNs);
    void restartHeartbeat() { producer_.restart(); }

    std::size_t nodeCount() const { return nodes_.size(); }
    NodeRuntime& node(std::size_t i) { return nodes_[i]; }
    const NodeRuntime& node(std::size_t i) const { return nodes_[i]; }
    /// Index of the node with that id on that bus, -1 if none.
    int indexOf(int bus, std::uint8_t id) const;
    std::size_t busCount() const { return buses_.size(); }
    can::CanTransport& bus(int i) { return *buses_[static_cast<std::size_t>(i)]; }
    can::CanTransport& busOf(std::size_t nodeIndex) { return bus(nodes_[nodeIndex].spec.bus); }
    bool busOff(int bus) const { return busOff_[static_cast<std::size_t>(bus)] != 0; }
    bool anyBusOff() const;
    std::uint8_t consoleNodeId() const { return producer_.nodeId(); }

    void markBootUpsUnseen();
    const ManagerStatistics& statistics() const { return stats_; }
    const EmcyHistory& emcyHistory() const { return emcy_; }
    /// Node name with its id, for messages: "node 0x13 (slave-leg-3)".
    std::string describeNode(std::size_t nodeIndex) const;

private:
    void dispatch(int bus, const CanFrame& f, std::int64_t nowNs);
    void malformed(MalformedKind k) { ++stats_.malformed[static_cast<std::size_t>(k)]; }
    void onHeartbeat(NodeRuntime& n, NmtWireState s, std::int64_t nowNs);

    std::vector<NodeRuntime> nodes_;
    std::vector<can::CanTransport*> buses_;
    std::vector<std::array<std::int16_t, 128>> lookup_; ///< per bus: node id -> index
    std::vector<std::uint8_t> busOff_;
    HeartbeatProducer producer_;
    std::uint16_t syncCobId_;
    EmcyHistory emcy_;
    ManagerStatistics stats_;
};

/// NMT state from a heartbeat state byte.
NmtState toNmtState(NmtWireState s);

} // namespace ns::canopen
