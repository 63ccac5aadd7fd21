#include "hardware/canopen/canopen_manager.hpp"

#include <cstdio>
#include <linux/can/error.h>

namespace ns::canopen {

const char* toString(MalformedKind k)
{
    switch (k) {
    case MalformedKind::WrongDlc: return "wrong-dlc";
    case MalformedKind::UnknownCobId: return "unknown-cob-id";
    case MalformedKind::SdoNotForUs: return "sdo-not-for-us";
    case MalformedKind::PdoNotOperational: return "pdo-not-operational";
    case MalformedKind::InvalidContent: return "invalid-content";
    case MalformedKind::Unsupported: return "unsupported-frame";
    case MalformedKind::Count: break;
    }
    return "unknown";
}

NmtState toNmtState(NmtWireState s)
{
    switch (s) {
    case NmtWireState::BootUp: return NmtState::PreOperational; // a node enters pre-operational after boot-up
    case NmtWireState::Stopped: return NmtState::Stopped;
    case NmtWireState::Operational: return NmtState::Operational;
    case NmtWireState::PreOperational: return NmtState::PreOperational;
    }
    return NmtState::Unknown;
}

CanopenManager::CanopenManager(std::vector<NodeSpec> nodes, std::vector<can::CanTransport*> buses,
                               std::uint8_t consoleNodeId, std::int64_t consoleHeartbeatPeriodNs,
                               std::uint16_t syncCobId)
    : buses_(std::move(buses)), lookup_(buses_.size()), busOff_(buses_.size(), 0), syncCobId_(syncCobId)
{
    for (auto& table : lookup_)
        table.fill(-1);
    nodes_.reserve(nodes.size());
    for (auto& spec : nodes) {
        NodeRuntime rt;
        rt.spec = std::move(spec);
        rt.heartbeat.setTimeout(rt.spec.heartbeatTimeoutNs);
        rt.sdo.setNode(rt.spec.id);
        if (rt.spec.bus >= 0 && static_cast<std::size_t>(rt.spec.bus) < lookup_.size() && rt.spec.id < 128) {
            lookup_[static_cast<std::size_t>(rt.spec.bus)][rt.spec.id] = static_cast<std::int16_t>(nodes_.size());
        }
        nodes_.push_back(std::move(rt));
    }
    producer_.configure(consoleNodeId, consoleHeartbeatPeriodNs);
    for (auto* b : buses_)
        b->setErrorMask(CAN_ERR_BUSOFF | CAN_ERR_RESTARTED | CAN_ERR_CRTL);
}

int CanopenManager::indexOf(int bus, std::uint8_t id) const
{
    if (bus < 0 || static_cast<std::size_t>(bus) >= lookup_.size() || id > 127) return -1;
    return lookup_[static_cast<std::size_t>(bus)][id];
}

bool CanopenManager::anyBusOff() const
{
    for (auto b : busOff_)
        if (b) return true;
    return false;
}

std::string CanopenManager::describeNode(std::size_t i) const
{
    char buf[96];
    std::snprintf(buf, sizeof buf, "node 0x%02X (%s)", nodes_[i].spec.id, nodes_[i].spec.name.c_str());
    return buf;
}

void CanopenManager::markBootUpsUnseen()
{
    for (auto& n : nodes_)
        n.bootUpSeen = false;
}

bool CanopenManager::send(int bus, const CanFrame& frame)
{
    const can::SendResult r = buses_[static_cast<std::size_t>(bus)]->send(frame);
    if (r == can::SendResult::Ok) {
        ++stats_.framesOut;
        return true;
    }
    ++stats_.sendFailures;
    if (r == can::SendResult::BusOff && !busOff_[static_cast<std::size_t>(bus)]) {
        busOff_[static_cast<std::size_t>(bus)] = 1;
        ++stats_.busOffEvents;
    }
    return false;
}

void CanopenManager::sendNmt(NmtCommand cmd, int nodeIndex, std::int64_t nowNs)
{
    NmtState expected = NmtState::Unknown;
    switch (cmd) {
    case NmtCommand::Start: expected = NmtState::Operational; break;
    case NmtCommand::Stop: expected = NmtState::Stopped; break;
    case NmtCommand::EnterPreOperational: expected = NmtState::PreOperational; break;
    case NmtCommand::ResetNode:
    case NmtCommand::ResetCommunication: expected = NmtState::Initialising; break;
    }
    auto note = [&](NodeRuntime& n) {
        n.nmt = expected;
        n.nmtCommandNs = nowNs;
        n.nmtCommanded = true;
        if (expected == NmtState::Initialising) n.heartbeat.forget();
    };
    if (nodeIndex < 0) {
        for (std::size_t b = 0; b < buses_.size(); ++b)
            send(static_cast<int>(b), encodeNmt(cmd, 0));
        for (auto& n : nodes_)
            note(n);
        return;
    }
    NodeRuntime& n = nodes_[static_cast<std::size_t>(nodeIndex)];
    send(n.spec.bus, encodeNmt(cmd, n.spec.id));
    note(n);
}

void CanopenManager::sendSync()
{
    CanFrame f = encodeSync();
    f.id = syncCobId_;
    for (std::size_t b = 0; b < buses_.size(); ++b)
        send(static_cast<int>(b), f);
    ++stats_.syncsSent;
}

void CanopenManager::produceHeartbeat(std::int64_t nowNs)
{
    if (!producer_.due(nowNs)) return;
    const CanFrame f = producer_.frame(NmtWireState::Operational);
    for (std::size_t b = 0; b < buses_.size(); ++b)
        send(static_cast<int>(b), f);
}

std::size_t CanopenManager::processInput(std::int64_t nowNs, std::size_t maxFramesPerBus)
{
    std::size_t taken = 0;
    CanFrame f;
    for (std::size_t b = 0; b < buses_.size(); ++b) {
        for (std::size_t k = 0; k < maxFramesPerBus && buses_[b]->receive(f); ++k) {
            ++taken;
            dispatch(static_cast<int>(b), f, nowNs);
        }
    }
    for (auto& n : nodes_) {
        if (n.heartbeat.poll(nowNs)) ++stats_.heartbeatLosses;
        const bool wasPending = n.sdo.busy();
        if (wasPending && n.sdo.poll(*buses_[static_cast<std::size_t>(n.spec.bus)], nowNs) == SdoStatus::TimedOut) {
            ++stats_.sdoTimeouts;
        }
    }
    return taken;
}

void CanopenManager::onHeartbeat(NodeRuntime& n, NmtWireState s, std::int64_t nowNs)
{
    n.heartbeat.onHeartbeat(s, nowNs);
    if (s == NmtWireState::BootUp) {
        n.bootUpSeen = true;
        n.nmt = NmtState::PreOperational;
        n.nmtCommanded = false;
        n.pdoSeen = false;
        return;
    }
    const NmtState reported = toNmtState(s);
    // A heartbeat sent before the node saw our last command may still arrive: within half a
    // timeout after the command, a contradicting state is not taken as the node's answer.
    if (n.nmtCommanded && reported != n.nmt && nowNs - n.nmtCommandNs < n.spec.heartbeatTimeoutNs / 2) return;
    n.nmtCommanded = false;
    n.nmt = reported;
}

void CanopenManager::dispatch(int bus, const CanFrame& f, std::int64_t nowNs)
{
    if (f.error) {
        ++stats_.errorFrames;
        if (f.id & CAN_ERR_BUSOFF) {
            if (!busOff_[static_cast<std::size_t>(bus)]) ++stats_.busOffEvents;
            busOff_[static_cast<std::size_t>(bus)] = 1;
        }
        if (f.id & CAN_ERR_RESTARTED) busOff_[static_cast<std::size_t>(bus)] = 0;
        return;
    }
    ++stats_.framesIn;
    if (f.rtr || f.extended) {
        malformed(MalformedKind::Unsupported);
        return;
    }
    const std::uint32_t id = f.id;
    const CobId cob = classifyCobId(id, syncCobId_);
    const int idx = cob.node == 0 ? -1 : indexOf(bus, cob.node);
    // NMT or SYNC from another master, a COB-ID of no configured node on this bus, or a function
    // the rig does not use.
    if (idx < 0) return malformed(MalformedKind::UnknownCobId);
    NodeRuntime& n = nodes_[static_cast<std::size_t>(idx)];
    switch (cob.function) {
    case CobFunction::Heartbeat: {
        if (f.len != 1) return malformed(MalformedKind::WrongDlc);
        std::uint8_t nid = 0;
        NmtWireState s{};
        if (!decodeHeartbeat(f, nid, s)) return malformed(MalformedKind::InvalidContent);
        onHeartbeat(n, s, nowNs);
        return;
    }
    case CobFunction::Emcy: {
        if (f.len != 8) return malformed(MalformedKind::WrongDlc);
        EmcyRecord r;
        if (!decodeEmcy(f, r.nodeId, r.emcy)) return malformed(MalformedKind::InvalidContent);
        r.timeNs = nowNs;
        r.bus = bus;
        emcy_.push(r);
        ++stats_.emcyFrames;
        n.lastEmcyCode = r.emcy.errorCode;
        if (r.emcy.errorCode != 0) ++n.emcyCount;
        return;
    }
    case CobFunction::Tpdo1: {
        if (n.spec.tpdo == TpdoLayout::None) return malformed(MalformedKind::UnknownCobId);
        if (f.len != 6) return malformed(MalformedKind::WrongDlc);
        if (n.nmt != NmtState::Operational) return malformed(MalformedKind::PdoNotOperational);
        if (n.spec.tpdo == TpdoLayout::Drive) {
            DriveFeedback fb;
            if (!decodeDriveTpdo(f, fb)) return malformed(MalformedKind::InvalidContent);
            n.feedback = fb;
            n.drive.onStatusword(fb.statusword);
        } else {
            ForceSample s;
            if (!decodeForceTpdo(f, s)) return malformed(MalformedKind::InvalidContent);
            n.force = s;
        }
        n.pdoSeen = true;
        n.lastPdoNs = nowNs;
        ++n.pdoCount;
        ++stats_.pdosIn;
        return;
    }
    case CobFunction::SdoTx: {
        if (f.len != 8) return malformed(MalformedKind::WrongDlc);
        Sdo s;
        if (!decodeSdo(f, s)) return malformed(MalformedKind::InvalidContent);
        const auto accept = n.sdo.handleResponse(*buses_[static_cast<std::size_t>(bus)], id, s);
        if (accept != SdoClient::Accept::Consumed) return malformed(MalformedKind::SdoNotForUs);
        if (n.sdo.status() == SdoStatus::Aborted) ++stats_.sdoAborts;
        return;
    }
    // An SDO request of another client to a node of ours is "not for us" rather than unknown.
    case CobFunction::SdoRx: malformed(MalformedKind::SdoNotForUs); return;
    default: malformed(MalformedKind::UnknownCobId); return;
    }
}

} // namespace ns::canopen
