#pragma once
// The one place that splits an 11-bit COB-ID into the CANopen function and the node id
// (CiA 301 predefined connection set: COB-ID = function code (bits 10..7) + node id (bits 6..0)),
// for the manager's dispatch, the trace decoder and the frame decoder. constexpr, no allocation.
#include "hardware/canopen/canopen_codec.hpp"

#include <cstdint>

namespace ns::canopen {

enum class CobFunction : std::uint8_t {
    Nmt,       ///< 0x000
    Sync,      ///< the SYNC COB-ID (0x080 unless configured otherwise)
    Emcy,      ///< 0x080 + node
    Tpdo1,     ///< 0x180 + node, node -> console
    Rpdo1,     ///< 0x200 + node, console -> node
    SdoTx,     ///< 0x580 + node, server (node) -> client (console)
    SdoRx,     ///< 0x600 + node, client (console) -> server (node)
    Heartbeat, ///< 0x700 + node (NMT error control)
    Other      ///< none of the above: node id 0 under a node function, another function code
               ///< (TIME, PDO 2..4, LSS, ...) or more than 11 bits
};
constexpr const char* toString(CobFunction f)
{
    switch (f) {
    case CobFunction::Nmt: return "NMT";
    case CobFunction::Sync: return "SYNC";
    case CobFunction::Emcy: return "EMCY";
    case CobFunction::Tpdo1: return "TPDO1";
    case CobFunction::Rpdo1: return "RPDO1";
    case CobFunction::SdoTx: return "SDO tx";
    case CobFunction::SdoRx: return "SDO rx";
    case CobFunction::Heartbeat: return "heartbeat";
    case CobFunction::Other: return "other";
    }
    return "?";
}

struct CobId {
    CobFunction function = CobFunction::Other;
    std::uint8_t node = 0;  ///< the node-id bits (id & 0x7F; 1..127 for a node function); 0 for NMT,
                            ///< SYNC and ids of more than 11 bits
    std::uint32_t base = 0; ///< the function-code bits (id & 0x780)
    friend constexpr bool operator==(const CobId&, const CobId&) = default;
};

constexpr std::uint32_t kCobFunctionMask = 0x780;
constexpr std::uint32_t kCobNodeMask = 0x07F;
constexpr std::uint32_t kCobIdMax = 0x7FF;

/// The function and node of COB-ID `id` of an 11-bit frame; `syncCobId` is the SYNC COB-ID the
/// configuration uses (it takes precedence over the function of its bits).
constexpr CobId classifyCobId(std::uint32_t id, std::uint32_t syncCobId = kSyncCobId)
{
    CobId c;
    if (id > kCobIdMax) return c;
    c.base = id & kCobFunctionMask;
    if (id == kNmtCobId) {
        c.function = CobFunction::Nmt;
        return c;
    }
    if (id == syncCobId) {
        c.function = CobFunction::Sync;
        return c;
    }
    c.node = static_cast<std::uint8_t>(id & kCobNodeMask);
    if (c.node == 0) return c;
    switch (c.base) {
    case kEmcyBase: c.function = CobFunction::Emcy; break;
    case kTpdo1Base: c.function = CobFunction::Tpdo1; break;
    case kRpdo1Base: c.function = CobFunction::Rpdo1; break;
    case kSdoTxBase: c.function = CobFunction::SdoTx; break;
    case kSdoRxBase: c.function = CobFunction::SdoRx; break;
    case kHeartbeatBase: c.function = CobFunction::Heartbeat; break;
    default: break;
    }
    return c;
}

/// The COB-ID of `function` for `node` (NMT and SYNC: node ignored; Other: 0).
constexpr std::uint32_t cobIdOf(CobFunction function, std::uint8_t node, std::uint32_t syncCobId = kSyncCobId)
{
    switch (function) {
    case CobFunction::Nmt: return kNmtCobId;
    case CobFunction::Sync: return syncCobId;
    case CobFunction::Emcy: return kEmcyBase + node;
    case CobFunction::Tpdo1: return kTpdo1Base + node;
    case CobFunction::Rpdo1: return kRpdo1Base + node;
    case CobFunction::SdoTx: return kSdoTxBase + node;
    case CobFunction::SdoRx: return kSdoRxBase + node;
    case CobFunction::Heartbeat: return kHeartbeatBase + node;
    case CobFunction::Other: return 0;
    }
    return 0;
}

} // namespace ns::canopen
