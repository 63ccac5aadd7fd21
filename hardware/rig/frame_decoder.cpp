#include "hardware/rig/frame_decoder.hpp"

#include "hardware/can/can_error.hpp"
#include "hardware/canopen/canopen_codec.hpp"
#include "hardware/canopen/cob_id.hpp"

#include <cmath>
#include <cstdio>

namespace ns::rig {
namespace {

namespace co = canopen;

RigNode findNode(const RigLayout& l, int bus, std::uint8_t id)
{
    const RigNode r = l.roleOf(bus, id);
    if (r != RigNode::Count) return r;
    for (const auto& n : l.nodes)
        if (n.id == id) return n.role;
    return RigNode::Count;
}

std::string nodeName(const RigLayout& l, RigNode r, std::uint8_t id)
{
    if (r != RigNode::Count) return l.node(r).name;
    if (id == l.consoleNodeId) return "console";
    char b[24];
    std::snprintf(b, sizeof b, "node 0x%02X", id);
    return b;
}

std::string format(const char* fmt, auto... args)
{
    char b[256];
    std::snprintf(b, sizeof b, fmt, args...);
    return b;
}

/// Position in the node's display unit (deg for master joints, mm otherwise).
std::string position(const NodeLayout& n, std::int32_t counts)
{
    const double si = static_cast<double>(counts) / (n.countsPerUnit != 0 ? n.countsPerUnit : 1.0);
    if (n.kind == NodeKind::JointCst) return format("%.3f deg", si * 180.0 / M_PI);
    return format("%.3f mm", si * 1e3);
}

const char* nmtCommandName(co::NmtCommand c)
{
    switch (c) {
    case co::NmtCommand::Start: return "start";
    case co::NmtCommand::Stop: return "stop";
    case co::NmtCommand::EnterPreOperational: return "enter pre-operational";
    case co::NmtCommand::ResetNode: return "reset node";
    case co::NmtCommand::ResetCommunication: return "reset communication";
    }
    return "?";
}

std::string sdoText(const co::Sdo& s)
{
    switch (s.kind) {
    case co::SdoKind::InitiateDownload:
        return format("write 0x%04X:%u = %u (0x%X, %u bytes)", s.index, s.subIndex, s.data, s.data, s.size);
    case co::SdoKind::DownloadResponse: return format("write 0x%04X:%u acknowledged", s.index, s.subIndex);
    case co::SdoKind::InitiateUpload: return format("read 0x%04X:%u", s.index, s.subIndex);
    case co::SdoKind::UploadResponse:
        return format("0x%04X:%u = %u (0x%X, %u bytes)", s.index, s.subIndex, s.data, s.data, s.size);
    case co::SdoKind::Abort:
        return format("abort 0x%04X:%u, code 0x%08X: %s", s.index, s.subIndex, s.data, co::describeSdoAbort(s.data));
    }
    return "?";
}

void refuse(DecodedFrame& d, const can::CanFrame& f, const char* kindName)
{
    d.malformed = true;
    d.meaning = format("malformed %s (%u bytes%s)", kindName, f.len, f.rtr ? ", remote request" : "");
}

void notOurs(DecodedFrame& d, const can::CanFrame& f)
{
    d.what = format("0x%03X", f.id);
    d.meaning = "not part of the rig's protocol";
}

void decodeNmtFrame(DecodedFrame& d, const RigLayout& l, int bus, const can::CanFrame& f)
{
    d.kind = FrameKind::Nmt;
    d.what = "NMT";
    co::NmtCommand c{};
    std::uint8_t target = 0;
    if (!co::decodeNmt(f, c, target)) return refuse(d, f, "NMT command");
    d.nodeId = target;
    d.node = target ? findNode(l, bus, target) : RigNode::Count;
    d.meaning = std::string(nmtCommandName(c)) + " " + (target ? nodeName(l, d.node, target) : "all nodes");
}

void decodeSyncFrame(DecodedFrame& d, const can::CanFrame& f)
{
    d.kind = FrameKind::Sync;
    d.what = "SYNC";
    if (f.len > 1) return refuse(d, f, "SYNC");
    d.meaning = f.len == 1 ? format("counter %u", f.data[0]) : "";
}

void decodeEmcyFrame(DecodedFrame& d, const std::string& name, const can::CanFrame& f)
{
    d.kind = FrameKind::Emcy;
    d.what = "EMCY " + name;
    std::uint8_t n = 0;
    co::Emcy e;
    if (!co::decodeEmcy(f, n, e)) return refuse(d, f, "EMCY");
    d.meaning = e.errorCode == 0
                    ? format("error reset (register 0x%02X)", e.errorRegister)
                    : format("0x%04X %s, register 0x%02X", e.errorCode, co::describeEmcy(e.errorCode), e.errorRegister);
}

void decodeHeartbeatFrame(DecodedFrame& d, const std::string& name, const can::CanFrame& f)
{
    d.kind = FrameKind::Heartbeat;
    d.what = "heartbeat " + name;
    std::uint8_t n = 0;
    co::NmtWireState s{};
    if (!co::decodeHeartbeat(f, n, s)) return refuse(d, f, "heartbeat");
    d.meaning = co::toString(s);
}

void decodeSdoFrame(DecodedFrame& d, bool request, const std::string& name, const can::CanFrame& f)
{
    d.kind = request ? FrameKind::SdoRequest : FrameKind::SdoResponse;
    d.what = std::string(request ? "SDO to " : "SDO from ") + name;
    co::Sdo s;
    if (!co::decodeSdo(f, s)) return refuse(d, f, "SDO");
    d.meaning = sdoText(s);
}

/// Kind and name of a PDO frame; its node in the layout, or nullptr (said in the meaning).
const NodeLayout* pdoNode(DecodedFrame& d, const RigLayout& l, FrameKind kind, const char* label,
                          const std::string& name)
{
    d.kind = kind;
    d.what = label + name;
    if (d.node == RigNode::Count) {
        d.meaning = "no such node in the layout";
        return nullptr;
    }
    return &l.node(d.node);
}

void decodeTpdoFrame(DecodedFrame& d, const RigLayout& l, const std::string& name, const can::CanFrame& f)
{
    const NodeLayout* node = pdoNode(d, l, FrameKind::Tpdo, "TPDO1 ", name);
    if (!node) return;
    const NodeLayout& n = *node;
    if (n.kind == NodeKind::ForceSensor) {
        co::ForceSample s;
        if (!co::decodeForceTpdo(f, s)) return refuse(d, f, "force TPDO");
        d.meaning = format("%.3f N%s%s, counter %u", s.forceMilliNewton * 1e-3,
                           (s.status & co::kForceOverloadBit) ? ", OVERLOAD" : "",
                           (s.status & co::kForceFaultBit) ? ", SENSOR FAULT" : "", co::forceCounter(s.status));
        return;
    }
    co::DriveFeedback fb;
    if (!co::decodeDriveTpdo(f, fb)) return refuse(d, f, "drive TPDO");
    d.meaning = format("status 0x%04X %s, ", fb.statusword, co::toString(co::decodeStatusword(fb.statusword))) +
                position(n, fb.positionActual);
}

void decodeRpdoFrame(DecodedFrame& d, const RigLayout& l, const std::string& name, const can::CanFrame& f)
{
    const NodeLayout* node = pdoNode(d, l, FrameKind::Rpdo, "RPDO1 ", name);
    if (!node) return;
    const NodeLayout& n = *node;
    if (n.isCsp()) {
        co::CspCommand c;
        if (!co::decodeCspRpdo(f, c)) return refuse(d, f, "CSP RPDO");
        d.meaning = format("control 0x%04X, target ", c.controlword) + position(n, c.targetPosition);
        return;
    }
    if (!n.isDrive()) return refuse(d, f, "RPDO (the force sensor takes none)");
    co::CstCommand c;
    if (!co::decodeCstRpdo(f, c)) return refuse(d, f, "CST RPDO");
    const double torque = c.targetTorquePerMille * 1e-3 * n.ratedTorque;
    d.meaning = format("control 0x%04X, torque %d per mille (%.4f N m", c.controlword, c.targetTorquePerMille, torque);
    if (n.kind == NodeKind::HandleCst && n.pinionRadius > 0)
        d.meaning += format(", %.3f N on the handle", torque / n.pinionRadius);
    d.meaning += ")";
}

} // namespace

const char* toString(FrameKind k)
{
    switch (k) {
    case FrameKind::Nmt: return "NMT";
    case FrameKind::Sync: return "SYNC";
    case FrameKind::Emcy: return "EMCY";
    case FrameKind::Tpdo: return "TPDO";
    case FrameKind::Rpdo: return "RPDO";
    case FrameKind::SdoRequest: return "SDO request";
    case FrameKind::SdoResponse: return "SDO response";
    case FrameKind::Heartbeat: return "heartbeat";
    case FrameKind::ErrorFrame: return "error frame";
    case FrameKind::Unknown: return "unknown";
    }
    return "?";
}

DecodedFrame decodeFrame(const RigLayout& l, int bus, const can::CanFrame& f)
{
    DecodedFrame d;
    if (f.error) {
        d.kind = FrameKind::ErrorFrame;
        d.what = "error frame";
        d.meaning = can::describeError(can::decodeErrorFrame(f));
        return d;
    }
    if (f.extended) {
        d.what = "29-bit id";
        d.meaning = "not part of the rig's protocol";
        return d;
    }
    const co::CobId c = co::classifyCobId(f.id, l.syncCobId);
    if (c.function == co::CobFunction::Nmt) {
        decodeNmtFrame(d, l, bus, f);
        return d;
    }
    if (c.function == co::CobFunction::Sync) {
        decodeSyncFrame(d, f);
        return d;
    }
    d.nodeId = c.node;
    d.node = c.node ? findNode(l, bus, c.node) : RigNode::Count;
    const std::string name = nodeName(l, d.node, c.node);
    switch (c.function) {
    case co::CobFunction::Emcy: decodeEmcyFrame(d, name, f); break;
    case co::CobFunction::Heartbeat: decodeHeartbeatFrame(d, name, f); break;
    case co::CobFunction::SdoRx: decodeSdoFrame(d, true, name, f); break;
    case co::CobFunction::SdoTx: decodeSdoFrame(d, false, name, f); break;
    case co::CobFunction::Tpdo1: decodeTpdoFrame(d, l, name, f); break;
    case co::CobFunction::Rpdo1: decodeRpdoFrame(d, l, name, f); break;
    default: notOurs(d, f); break;
    }
    return d;
}

} // namespace ns::rig
