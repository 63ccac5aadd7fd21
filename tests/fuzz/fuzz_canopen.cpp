// Every CANopen decoder on any frame: the rig's frame decoder (NMT, SYNC, EMCY, TPDO/RPDO of
// every node, SDO requests and answers, heartbeats, error frames) and the codec's own decoders,
// the EMCY history and the heartbeat consumer. Input: byte 0 flags and bus, bytes 1-4 the
// identifier, byte 5 the length, then the payload.
#include "fuzz_support.hpp"
#include "hardware/canopen/canopen_codec.hpp"
#include "hardware/canopen/emcy.hpp"
#include "hardware/canopen/heartbeat.hpp"
#include "hardware/rig/frame_decoder.hpp"

#include <algorithm>
#include <cstring>

using namespace ns;
using namespace ns::canopen;

namespace {

const rig::RigLayout& layout()
{
    static const rig::RigLayout l = rig::RigLayout::fromJson(fuzz::shippedConfig());
    return l;
}

void decodeAll(const can::CanFrame& f, int bus)
{
    const rig::DecodedFrame d = rig::decodeFrame(layout(), bus, f);
    NS_FUZZ_CHECK(d.what.size() < 4096 && d.meaning.size() < 4096);
    NmtCommand cmd{};
    std::uint8_t id = 0;
    (void)decodeNmt(f, cmd, id);
    NmtWireState state{};
    if (decodeHeartbeat(f, id, state)) {
        (void)toString(state);
        static HeartbeatConsumer hb;
        hb.setTimeout(30'000'000);
        hb.onHeartbeat(state, f.timestampNs);
        (void)hb.poll(f.timestampNs + 1);
    }
    Emcy e{};
    if (decodeEmcy(f, id, e)) {
        (void)describeEmcy(e.errorCode);
        static EmcyHistory history;
        history.push(EmcyRecord{f.timestampNs, bus, id, e});
        NS_FUZZ_CHECK(history.latest() != nullptr);
    }
    Sdo s{};
    if (decodeSdo(f, s)) (void)describeSdoAbort(s.data);
    CspCommand csp{};
    (void)decodeCspRpdo(f, csp);
    CstCommand cst{};
    (void)decodeCstRpdo(f, cst);
    DriveFeedback fb{};
    if (decodeDriveTpdo(f, fb)) (void)toString(decodeStatusword(fb.statusword));
    ForceSample fs{};
    (void)decodeForceTpdo(f, fs);
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    if (size < 6) return 0;
    can::CanFrame f;
    const std::uint8_t flags = data[0];
    f.extended = flags & 0x01;
    f.rtr = flags & 0x02;
    f.fd = flags & 0x04;
    f.brs = flags & 0x08;
    f.error = flags & 0x10;
    const int bus = (flags >> 5) & 0x07; // 0..7: beyond the two configured buses too
    std::uint32_t id = 0;
    std::memcpy(&id, data + 1, 4);
    f.id = f.extended || f.error ? (id & 0x1FFFFFFF) : (id & 0x7FF);
    f.len = static_cast<std::uint8_t>(std::min<std::size_t>({data[5], 64, size - 6}));
    std::memcpy(f.data.data(), data + 6, f.len);
    f.timestampNs = static_cast<std::int64_t>(id) * 1000;
    decodeAll(f, bus);
    return 0;
}
