#include "hardware/canopen/canopen_codec.hpp"

namespace ns::canopen {
namespace {

void put16(CanFrame& f, int at, std::uint16_t v)
{
    f.data[at] = static_cast<std::uint8_t>(v & 0xFF);
    f.data[at + 1] = static_cast<std::uint8_t>(v >> 8);
}
void put32(CanFrame& f, int at, std::uint32_t v)
{
    for (int i = 0; i < 4; ++i)
        f.data[at + i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF);
}
std::uint16_t get16(const CanFrame& f, int at)
{
    return static_cast<std::uint16_t>(f.data[at] | (f.data[at + 1] << 8));
}
std::uint32_t get32(const CanFrame& f, int at)
{
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i)
        v |= static_cast<std::uint32_t>(f.data[at + i]) << (8 * i);
    return v;
}
CanFrame frame(std::uint32_t id, std::uint8_t len)
{
    CanFrame f;
    f.id = id;
    f.len = len;
    return f;
}
bool plain(const CanFrame& f)
{
    return !f.error && !f.rtr && !f.extended;
}
bool validNode(std::uint32_t id)
{
    return id >= 1 && id <= 127;
}

} // namespace

CanFrame encodeNmt(NmtCommand cmd, std::uint8_t nodeId)
{
    CanFrame f = frame(kNmtCobId, 2);
    f.data[0] = static_cast<std::uint8_t>(cmd);
    f.data[1] = nodeId;
    return f;
}

bool decodeNmt(const CanFrame& f, NmtCommand& cmd, std::uint8_t& nodeId)
{
    if (!plain(f) || f.id != kNmtCobId || f.len != 2) return false;
    switch (f.data[0]) {
    case 0x01:
    case 0x02:
    case 0x80:
    case 0x81:
    case 0x82: break;
    default: return false;
    }
    if (f.data[1] > 127) return false;
    cmd = static_cast<NmtCommand>(f.data[0]);
    nodeId = f.data[1];
    return true;
}

const char* toString(NmtWireState s)
{
    switch (s) {
    case NmtWireState::BootUp: return "boot-up";
    case NmtWireState::Stopped: return "stopped";
    case NmtWireState::Operational: return "operational";
    case NmtWireState::PreOperational: return "pre-operational";
    }
    return "unknown";
}

CanFrame encodeSync()
{
    return frame(kSyncCobId, 0);
}

CanFrame encodeHeartbeat(std::uint8_t nodeId, NmtWireState state)
{
    CanFrame f = frame(kHeartbeatBase + nodeId, 1);
    f.data[0] = static_cast<std::uint8_t>(state);
    return f;
}

bool decodeHeartbeat(const CanFrame& f, std::uint8_t& nodeId, NmtWireState& state)
{
    if (!plain(f) || f.len != 1 || f.id < kHeartbeatBase + 1 || f.id > kHeartbeatBase + 127) return false;
    const std::uint8_t s = f.data[0] & 0x7F; // bit 7 is the toggle bit of node guarding
    if (s != 0x00 && s != 0x04 && s != 0x05 && s != 0x7F) return false;
    nodeId = static_cast<std::uint8_t>(f.id - kHeartbeatBase);
    state = static_cast<NmtWireState>(s);
    return true;
}

CanFrame encodeEmcy(std::uint8_t nodeId, const Emcy& e)
{
    CanFrame f = frame(kEmcyBase + nodeId, 8);
    put16(f, 0, e.errorCode);
    f.data[2] = e.errorRegister;
    for (int i = 0; i < 5; ++i)
        f.data[3 + i] = e.vendor[i];
    return f;
}

bool decodeEmcy(const CanFrame& f, std::uint8_t& nodeId, Emcy& e)
{
    if (!plain(f) || f.len != 8 || !validNode(f.id - kEmcyBase) || f.id <= kEmcyBase) return false;
    nodeId = static_cast<std::uint8_t>(f.id - kEmcyBase);
    e.errorCode = get16(f, 0);
    e.errorRegister = f.data[2];
    for (int i = 0; i < 5; ++i)
        e.vendor[i] = f.data[3 + i];
    return true;
}

const char* describeEmcy(std::uint16_t code)
{
    if (code == 0x0000) return "error reset or no error";
    switch (code) {
    case 0x2310: return "continuous over-current";
    case 0x3210: return "DC link over-voltage";
    case 0x4310: return "drive over-temperature";
    case 0x5441: return "quick stop on heartbeat loss of the console";
    case 0x7305: return "incremental encoder fault";
    case 0x8130: return "life guard or heartbeat error";
    case 0x8140: return "recovered from bus-off, or PDO communication stopped";
    case 0x8611: return "following error";
    case 0x8612: return "reference limit (position limit)";
    case 0xFF01: return "force sensor overload";
    case 0xFF02: return "force sensor fault";
    default: break;
    }
    switch (code & 0xF000) {
    case 0x1000: return "generic error";
    case 0x2000: return "current error";
    case 0x3000: return "voltage error";
    case 0x4000: return "temperature error";
    case 0x5000: return "device hardware error";
    case 0x6000: return "device software error";
    case 0x7000: return "additional modules error";
    case 0x8000: return "monitoring error (communication or control)";
    case 0x9000: return "external error";
    case 0xF000: return "additional functions / device specific error";
    default: return "unknown error code";
    }
}

namespace {
// Command specifier bytes (expedited, size indicated): ccs/scs in the top 3 bits.
constexpr std::uint8_t kCcsDownload = 1, kCcsUpload = 2, kScsUpload = 2, kScsDownload = 3, kAbort = 4;

CanFrame encodeSdo(std::uint32_t cobId, const Sdo& s)
{
    CanFrame f = frame(cobId, 8);
    const std::uint8_t n = static_cast<std::uint8_t>(4 - (s.size < 1 ? 1 : (s.size > 4 ? 4 : s.size)));
    switch (s.kind) {
    case SdoKind::InitiateDownload: f.data[0] = static_cast<std::uint8_t>((kCcsDownload << 5) | (n << 2) | 0x3); break;
    case SdoKind::DownloadResponse: f.data[0] = static_cast<std::uint8_t>(kScsDownload << 5); break;
    case SdoKind::InitiateUpload: f.data[0] = static_cast<std::uint8_t>(kCcsUpload << 5); break;
    case SdoKind::UploadResponse: f.data[0] = static_cast<std::uint8_t>((kScsUpload << 5) | (n << 2) | 0x3); break;
    case SdoKind::Abort: f.data[0] = static_cast<std::uint8_t>(kAbort << 5); break;
    }
    put16(f, 1, s.index);
    f.data[3] = s.subIndex;
    if (s.kind == SdoKind::InitiateDownload || s.kind == SdoKind::UploadResponse || s.kind == SdoKind::Abort) {
        put32(f, 4, s.data);
    }
    return f;
}
} // namespace

CanFrame encodeSdoRequest(std::uint8_t nodeId, const Sdo& s)
{
    return encodeSdo(kSdoRxBase + nodeId, s);
}
CanFrame encodeSdoResponse(std::uint8_t nodeId, const Sdo& s)
{
    return encodeSdo(kSdoTxBase + nodeId, s);
}

bool decodeSdo(const CanFrame& f, Sdo& s)
{
    if (!plain(f) || f.len != 8) return false;
    const bool request = f.id > kSdoRxBase && f.id <= kSdoRxBase + 127;
    const bool response = f.id > kSdoTxBase && f.id <= kSdoTxBase + 127;
    if (!request && !response) return false;
    const std::uint8_t cs = f.data[0] >> 5;
    Sdo out;
    out.index = get16(f, 1);
    out.subIndex = f.data[3];
    out.data = get32(f, 4);
    out.size = 4;
    const bool expedited = (f.data[0] & 0x2) != 0;
    const bool sized = (f.data[0] & 0x1) != 0;
    // Bits 0-4 of an abort, an upload request and a download response are reserved (always 0):
    // a frame with them set is not one of ours, whatever else it looks like.
    const bool reservedClear = (f.data[0] & 0x1F) == 0;
    if (cs == kAbort) {
        if (!reservedClear) return false;
        out.kind = SdoKind::Abort;
    } else if (request && cs == kCcsDownload) {
        if (!expedited) return false; // segmented transfers are not part of this subset
        out.kind = SdoKind::InitiateDownload;
        if (sized) out.size = static_cast<std::uint8_t>(4 - ((f.data[0] >> 2) & 0x3));
    } else if (request && cs == kCcsUpload) {
        if (!reservedClear) return false;
        out.kind = SdoKind::InitiateUpload;
        out.data = 0;
    } else if (response && cs == kScsUpload) {
        if (!expedited) return false;
        out.kind = SdoKind::UploadResponse;
        if (sized) out.size = static_cast<std::uint8_t>(4 - ((f.data[0] >> 2) & 0x3));
    } else if (response && cs == kScsDownload) {
        if (!reservedClear) return false;
        out.kind = SdoKind::DownloadResponse;
        out.data = 0;
    } else {
        return false;
    }
    if (out.size < 4 && out.kind != SdoKind::Abort) out.data &= (1u << (8 * out.size)) - 1u;
    s = out;
    return true;
}

const char* describeSdoAbort(std::uint32_t code)
{
    switch (code) {
    case 0x05030000: return "toggle bit not alternated";
    case 0x05040000: return "SDO protocol timed out";
    case 0x05040001: return "client/server command specifier not valid or unknown";
    case 0x05040005: return "out of memory";
    case 0x06010000: return "unsupported access to an object";
    case 0x06010001: return "attempt to read a write only object";
    case 0x06010002: return "attempt to write a read only object";
    case 0x06020000: return "object does not exist in the object dictionary";
    case 0x06040041: return "object cannot be mapped to the PDO";
    case 0x06040043: return "general parameter incompatibility";
    case 0x06060000: return "access failed due to a hardware error";
    case 0x06070010: return "data type does not match, length of service parameter does not match";
    case 0x06090011: return "sub-index does not exist";
    case 0x06090030: return "invalid value for parameter";
    case 0x06090031: return "value of parameter written too high";
    case 0x06090032: return "value of parameter written too low";
    case 0x08000000: return "general error";
    case 0x08000020: return "data cannot be transferred or stored to the application";
    case 0x08000021: return "data cannot be transferred because of local control";
    case 0x08000022: return "data cannot be transferred because of the present device state";
    default: return "unknown abort code";
    }
}

CanFrame encodeCspRpdo(std::uint8_t nodeId, const CspCommand& c)
{
    CanFrame f = frame(kRpdo1Base + nodeId, 6);
    put16(f, 0, c.controlword);
    put32(f, 2, static_cast<std::uint32_t>(c.targetPosition));
    return f;
}

CanFrame encodeCstRpdo(std::uint8_t nodeId, const CstCommand& c)
{
    CanFrame f = frame(kRpdo1Base + nodeId, 6);
    put16(f, 0, c.controlword);
    put16(f, 2, static_cast<std::uint16_t>(c.targetTorquePerMille));
    return f;
}

bool decodeCspRpdo(const CanFrame& f, CspCommand& c)
{
    if (!plain(f) || f.len != 6 || f.id <= kRpdo1Base || f.id > kRpdo1Base + 127) return false;
    c.controlword = get16(f, 0);
    c.targetPosition = static_cast<std::int32_t>(get32(f, 2));
    return true;
}

bool decodeCstRpdo(const CanFrame& f, CstCommand& c)
{
    if (!plain(f) || f.len != 6 || f.id <= kRpdo1Base || f.id > kRpdo1Base + 127) return false;
    if (f.data[4] != 0 || f.data[5] != 0) return false; // the two padding bytes are zero by the mapping
    c.controlword = get16(f, 0);
    c.targetTorquePerMille = static_cast<std::int16_t>(get16(f, 2));
    return true;
}

CanFrame encodeDriveTpdo(std::uint8_t nodeId, const DriveFeedback& fb)
{
    CanFrame f = frame(kTpdo1Base + nodeId, 6);
    put16(f, 0, fb.statusword);
    put32(f, 2, static_cast<std::uint32_t>(fb.positionActual));
    return f;
}

bool decodeDriveTpdo(const CanFrame& f, DriveFeedback& fb)
{
    if (!plain(f) || f.len != 6 || f.id <= kTpdo1Base || f.id > kTpdo1Base + 127) return false;
    fb.statusword = get16(f, 0);
    fb.positionActual = static_cast<std::int32_t>(get32(f, 2));
    return true;
}

CanFrame encodeForceTpdo(std::uint8_t nodeId, const ForceSample& s)
{
    CanFrame f = frame(kTpdo1Base + nodeId, 6);
    put32(f, 0, static_cast<std::uint32_t>(s.forceMilliNewton));
    put16(f, 4, s.status);
    return f;
}

bool decodeForceTpdo(const CanFrame& f, ForceSample& s)
{
    if (!plain(f) || f.len != 6 || f.id <= kTpdo1Base || f.id > kTpdo1Base + 127) return false;
    s.forceMilliNewton = static_cast<std::int32_t>(get32(f, 0));
    s.status = get16(f, 4);
    return true;
}

Cia402State decodeStatusword(std::uint16_t sw)
{
    // CiA 402 table: bits 0-3, 5, 6 (rdy, on, op-enabled, fault, quick stop, switch-on disabled).
    if ((sw & 0x004F) == 0x0000) return Cia402State::NotReadyToSwitchOn;
    if ((sw & 0x004F) == 0x0040) return Cia402State::SwitchOnDisabled;
    if ((sw & 0x006F) == 0x0021) return Cia402State::ReadyToSwitchOn;
    if ((sw & 0x006F) == 0x0023) return Cia402State::SwitchedOn;
    if ((sw & 0x006F) == 0x0027) return Cia402State::OperationEnabled;
    if ((sw & 0x006F) == 0x0007) return Cia402State::QuickStopActive;
    if ((sw & 0x004F) == 0x000F) return Cia402State::FaultReactionActive;
    if ((sw & 0x004F) == 0x0008) return Cia402State::Fault;
    return Cia402State::Unknown;
}

std::uint16_t statuswordFor(Cia402State s)
{
    switch (s) {
    case Cia402State::NotReadyToSwitchOn: return 0x0000;
    case Cia402State::SwitchOnDisabled: return 0x0040;
    case Cia402State::ReadyToSwitchOn: return 0x0021;
    case Cia402State::SwitchedOn: return 0x0023;
    case Cia402State::OperationEnabled: return 0x0027;
    case Cia402State::QuickStopActive: return 0x0007;
    case Cia402State::FaultReactionActive: return 0x000F;
    case Cia402State::Fault: return 0x0008;
    case Cia402State::Unknown: break;
    }
    return 0x0000;
}

const char* toString(Cia402State s)
{
    switch (s) {
    case Cia402State::NotReadyToSwitchOn: return "not-ready-to-switch-on";
    case Cia402State::SwitchOnDisabled: return "switch-on-disabled";
    case Cia402State::ReadyToSwitchOn: return "ready-to-switch-on";
    case Cia402State::SwitchedOn: return "switched-on";
    case Cia402State::OperationEnabled: return "operation-enabled";
    case Cia402State::QuickStopActive: return "quick-stop-active";
    case Cia402State::FaultReactionActive: return "fault-reaction-active";
    case Cia402State::Fault: return "fault";
    case Cia402State::Unknown: break;
    }
    return "unknown";
}

} // namespace ns::canopen
