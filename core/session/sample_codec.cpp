#include "core/session/sample_codec.hpp"

#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <zlib.h>

namespace ns {

namespace {

/// Why uncompress() did not give the payload the header announced; never empty.
std::string inflateProblem(int zrc, unsigned long got, std::uint32_t expected)
{
    switch (zrc) {
    case Z_OK: return "it inflates to " + std::to_string(got) + " bytes, the header says " + std::to_string(expected);
    case Z_DATA_ERROR: return "data damaged or truncated";
    case Z_BUF_ERROR: return "it inflates to more than the " + std::to_string(expected) + " bytes the header says";
    case Z_MEM_ERROR: return "out of memory";
    default: {
        const char* z = zError(zrc);
        return "zlib error " + std::to_string(zrc) + (z && *z ? std::string(": ") + z : std::string());
    }
    }
}

// Quanta: angles 1e-7 rad (encoders resolve 4.8e-5 rad), lengths 0.1 um (encoders 1 um),
// forces 10 uN (sensor ~0.3 mN), torques 1 uN m, time 1 ns, loop timings 10 ns.
constexpr double kAngleQ = 1e-7;
constexpr double kLengthQ = 1e-7;
constexpr double kForceQ = 1e-5;
constexpr double kTorqueQ = 1e-6;
constexpr double kTimeQ = 1e-9;
constexpr double kDurationQ = 1e-8;
constexpr double kResidualQ = 1e-10;

#define NS_CH(NAME, KIND, Q, FIELD)                                                                                    \
    SampleChannel                                                                                                      \
    {                                                                                                                  \
        NAME, KIND, Q, [](const ControlSample& s) { return static_cast<double>(s.FIELD); },                            \
            [](ControlSample& s, double v) { s.FIELD = v; }                                                            \
    }
#define NS_CHI(NAME, FIELD, TYPE)                                                                                      \
    SampleChannel                                                                                                      \
    {                                                                                                                  \
        NAME, ChannelKind::Integer, 1.0, [](const ControlSample& s) { return static_cast<double>(s.FIELD); },          \
            [](ControlSample& s, double v) { s.FIELD = static_cast<TYPE>(static_cast<long long>(v)); }                 \
    }
#define NS_CHE(NAME, FIELD, TYPE)                                                                                      \
    SampleChannel                                                                                                      \
    {                                                                                                                  \
        NAME, ChannelKind::Integer, 1.0, [](const ControlSample& s) { return static_cast<double>(s.FIELD); },          \
            [](ControlSample& s, double v) { s.FIELD = static_cast<TYPE>(static_cast<std::uint8_t>(v)); }              \
    }

const std::array<SampleChannel, 42> kChannels = {
    NS_CH("time", ChannelKind::Time, kTimeQ, time),
    NS_CH("master_joint1", ChannelKind::Angle, kAngleQ, masterJoint[0]),
    NS_CH("master_joint2", ChannelKind::Angle, kAngleQ, masterJoint[1]),
    NS_CH("master_joint3", ChannelKind::Angle, kAngleQ, masterJoint[2]),
    NS_CH("master_joint4", ChannelKind::Angle, kAngleQ, masterJoint[3]),
    NS_CH("master_mu1", ChannelKind::Angle, kAngleQ, masterMu[0]),
    NS_CH("master_mu2", ChannelKind::Angle, kAngleQ, masterMu[1]),
    NS_CH("master_mu3", ChannelKind::Angle, kAngleQ, masterMu[2]),
    NS_CH("master_residual", ChannelKind::Residual, kResidualQ, masterResidual),
    NS_CHI("fk_iterations", fkIterations, std::uint8_t),
    NS_CHI("fk_status", fkStatus, std::uint8_t),
    NS_CH("handle_position", ChannelKind::Length, kLengthQ, handlePosition),
    NS_CH("slave_mu1", ChannelKind::Angle, kAngleQ, slaveMu[0]),
    NS_CH("slave_mu2", ChannelKind::Angle, kAngleQ, slaveMu[1]),
    NS_CH("slave_mu3", ChannelKind::Angle, kAngleQ, slaveMu[2]),
    NS_CH("slave_plate_distance", ChannelKind::Length, kLengthQ, slavePlateDistance),
    NS_CH("leg_length1", ChannelKind::Length, kLengthQ, legLength[0]),
    NS_CH("leg_length2", ChannelKind::Length, kLengthQ, legLength[1]),
    NS_CH("leg_length3", ChannelKind::Length, kLengthQ, legLength[2]),
    NS_CH("leg_length4", ChannelKind::Length, kLengthQ, legLength[3]),
    NS_CH("leg_target1", ChannelKind::Length, kLengthQ, legTarget[0]),
    NS_CH("leg_target2", ChannelKind::Length, kLengthQ, legTarget[1]),
    NS_CH("leg_target3", ChannelKind::Length, kLengthQ, legTarget[2]),
    NS_CH("leg_target4", ChannelKind::Length, kLengthQ, legTarget[3]),
    NS_CH("needle_depth", ChannelKind::Length, kLengthQ, needleDepth),
    NS_CH("needle_depth_target", ChannelKind::Length, kLengthQ, needleDepthTarget),
    NS_CH("force_raw", ChannelKind::Force, kForceQ, forceRaw),
    NS_CH("force_filtered", ChannelKind::Force, kForceQ, forceFiltered),
    NS_CH("handle_force_command", ChannelKind::Force, kForceQ, handleForceCommand),
    NS_CH("master_torque_command1", ChannelKind::Torque, kTorqueQ, masterTorqueCommand[0]),
    NS_CH("master_torque_command2", ChannelKind::Torque, kTorqueQ, masterTorqueCommand[1]),
    NS_CH("master_torque_command3", ChannelKind::Torque, kTorqueQ, masterTorqueCommand[2]),
    NS_CH("master_torque_command4", ChannelKind::Torque, kTorqueQ, masterTorqueCommand[3]),
    NS_CH("tip_x", ChannelKind::Length, kLengthQ, tipPosition[0]),
    NS_CH("tip_y", ChannelKind::Length, kLengthQ, tipPosition[1]),
    NS_CH("tip_z", ChannelKind::Length, kLengthQ, tipPosition[2]),
    NS_CHE("mode", mode, SafetyState),
    NS_CHI("teleop_mode", teleopMode, std::uint8_t),
    NS_CHE("step", step, ProcedureStep),
    NS_CHI("clamp_flags", clampFlags, std::uint16_t),
    NS_CH("period_error", ChannelKind::Duration, kDurationQ, periodError),
    NS_CH("compute_time", ChannelKind::Duration, kDurationQ, computeTime),
};
#undef NS_CH
#undef NS_CHI
#undef NS_CHE

constexpr std::int64_t kNonFinite = std::numeric_limits<std::int64_t>::min();

std::int64_t quantise(double v, double inverseQuantum)
{
    if (!std::isfinite(v)) return kNonFinite;
    const double x = v * inverseQuantum;
    if (x >= 9.2e18) return std::numeric_limits<std::int64_t>::max();
    if (x <= -9.2e18) return kNonFinite + 1;
    return std::llround(x);
}

// Wrap-around arithmetic keeps any residual exactly reversible.
std::uint64_t residual(const std::int64_t* q, std::size_t i, int order)
{
    const auto u = [&](std::size_t k) { return static_cast<std::uint64_t>(q[k]); };
    if (order == 0 || i == 0) return u(i);
    if (order == 1 || i == 1) return u(i) - u(i - 1);
    return u(i) - 2 * u(i - 1) + u(i - 2);
}

std::uint64_t zigzag(std::uint64_t r)
{
    const auto s = static_cast<std::int64_t>(r);
    return (static_cast<std::uint64_t>(s) << 1) ^ static_cast<std::uint64_t>(s >> 63);
}

std::size_t varintSize(std::uint64_t z)
{
    std::size_t n = 1;
    while (z >= 0x80) {
        z >>= 7;
        ++n;
    }
    return n;
}

void putVarint(std::vector<std::uint8_t>& out, std::uint64_t z)
{
    while (z >= 0x80) {
        out.push_back(static_cast<std::uint8_t>(z | 0x80));
        z >>= 7;
    }
    out.push_back(static_cast<std::uint8_t>(z));
}

void putU32(std::uint8_t* p, std::uint32_t v)
{
    for (int i = 0; i < 4; ++i)
        p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}

std::uint32_t getU32(const std::uint8_t* p)
{
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i)
        v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
    return v;
}

constexpr std::size_t kBlobHeader = 8;

/// The payload of a blob: its NSB header checked, inflated to exactly the size the header says.
bool inflateBlock(std::span<const std::uint8_t> blob, std::vector<std::uint8_t>& payload, std::string& error)
{
    if (blob.size() < kBlobHeader || blob[0] != 'N' || blob[1] != 'S' || blob[2] != 'B') {
        error = "sample block has no NSB header";
        return false;
    }
    if (blob[3] != kSampleCodecVersion) {
        error = "sample block codec version " + std::to_string(blob[3]) + " is not supported (this software reads " +
                std::to_string(kSampleCodecVersion) + ")";
        return false;
    }
    const std::uint32_t payloadBytes = getU32(blob.data() + 4);
    if (payloadBytes < 4 || payloadBytes > (64u << 20)) {
        error = "sample block payload size " + std::to_string(payloadBytes) + " is implausible";
        return false;
    }
    payload.resize(payloadBytes);
    uLongf got = payloadBytes;
    const int zrc =
        uncompress(payload.data(), &got, blob.data() + kBlobHeader, static_cast<uLong>(blob.size() - kBlobHeader));
    if (zrc != Z_OK || got != payloadBytes) {
        error = "sample block does not inflate (" + inflateProblem(zrc, got, payloadBytes) + ")";
        return false;
    }
    return true;
}

/// Reads one varint at `pos` (advanced past it); false when the payload ends inside it or it is
/// longer than 64 bits.
bool getVarint(std::span<const std::uint8_t> payload, std::size_t& pos, std::uint64_t& z)
{
    z = 0;
    for (int shift = 0;; shift += 7) {
        if (pos >= payload.size() || shift > 63) return false;
        const std::uint8_t b = payload[pos++];
        z |= static_cast<std::uint64_t>(b & 0x7f) << shift;
        if ((b & 0x80) == 0) return true;
    }
}

/// The inverse of residual(): value i from its zigzag-coded residual and the values before it.
std::int64_t predicted(std::uint64_t z, const std::int64_t* q, std::size_t i, int order)
{
    const std::uint64_t r = (z >> 1) ^ (~(z & 1) + 1);
    std::uint64_t v = r;
    if (order >= 1 && i >= 1) {
        if (order == 1 || i == 1) {
            v = r + static_cast<std::uint64_t>(q[i - 1]);
        } else {
            v = r + 2 * static_cast<std::uint64_t>(q[i - 1]) - static_cast<std::uint64_t>(q[i - 2]);
        }
    }
    return static_cast<std::int64_t>(v);
}

/// One channel at `pos`: its predictor order, then a residual per sample into `samples`
/// (q: scratch of one value per sample).
bool decodeChannel(const SampleChannel& ch, std::span<const std::uint8_t> payload, std::size_t& pos,
                   std::vector<std::int64_t>& q, std::span<ControlSample> samples, std::string& error)
{
    if (pos >= payload.size()) {
        error = std::string("sample block truncated at channel ") + ch.name;
        return false;
    }
    const int order = payload[pos++];
    if (order > 2) {
        error = std::string("sample block channel ") + ch.name + " has unknown predictor " + std::to_string(order);
        return false;
    }
    for (std::size_t i = 0; i < samples.size(); ++i) {
        std::uint64_t z = 0;
        if (!getVarint(payload, pos, z)) {
            error = std::string("sample block channel ") + ch.name + " has a truncated value";
            return false;
        }
        q[i] = predicted(z, q.data(), i, order);
        const double value =
            q[i] == kNonFinite ? std::numeric_limits<double>::quiet_NaN() : static_cast<double>(q[i]) * ch.quantum;
        ch.set(samples[i], value);
    }
    return true;
}

} // namespace

std::span<const SampleChannel> sampleChannels()
{
    return kChannels;
}

double storedValue(const SampleChannel& channel, double value)
{
    const std::int64_t q = quantise(value, 1.0 / channel.quantum);
    return q == kNonFinite ? std::numeric_limits<double>::quiet_NaN() : static_cast<double>(q) * channel.quantum;
}

double storedTime(double time)
{
    return storedValue(kChannels[0], time);
}

const char* siUnit(ChannelKind kind)
{
    switch (kind) {
    case ChannelKind::Time: return "s";
    case ChannelKind::Angle: return "rad";
    case ChannelKind::Length: return "m";
    case ChannelKind::Force: return "N";
    case ChannelKind::Torque: return "N m";
    case ChannelKind::Duration: return "s";
    case ChannelKind::Residual: return "rad";
    case ChannelKind::Integer: return "";
    }
    return "";
}

void encodeSampleBlock(std::span<const ControlSample> samples, std::vector<std::uint8_t>& blob, int zlibLevel)
{
    const std::size_t n = samples.size();
    std::vector<std::uint8_t> payload;
    payload.reserve(4 + kChannels.size() * (1 + 2 * n));
    payload.push_back(static_cast<std::uint8_t>(n & 0xff));
    payload.push_back(static_cast<std::uint8_t>((n >> 8) & 0xff));
    payload.push_back(static_cast<std::uint8_t>(kChannels.size()));
    payload.push_back(0);
    std::vector<std::int64_t> q(n);
    for (const SampleChannel& ch : kChannels) {
        const double inv = 1.0 / ch.quantum;
        for (std::size_t i = 0; i < n; ++i)
            q[i] = quantise(ch.get(samples[i]), inv);
        int bestOrder = 0;
        std::size_t bestCost = std::numeric_limits<std::size_t>::max();
        for (int order = 0; order <= 2; ++order) {
            std::size_t cost = 0;
            for (std::size_t i = 0; i < n; ++i)
                cost += varintSize(zigzag(residual(q.data(), i, order)));
            if (cost < bestCost) {
                bestCost = cost;
                bestOrder = order;
            }
        }
        payload.push_back(static_cast<std::uint8_t>(bestOrder));
        for (std::size_t i = 0; i < n; ++i)
            putVarint(payload, zigzag(residual(q.data(), i, bestOrder)));
    }
    uLongf packed = compressBound(static_cast<uLong>(payload.size()));
    blob.resize(kBlobHeader + packed);
    blob[0] = 'N';
    blob[1] = 'S';
    blob[2] = 'B';
    blob[3] = kSampleCodecVersion;
    putU32(blob.data() + 4, static_cast<std::uint32_t>(payload.size()));
    compress2(blob.data() + kBlobHeader, &packed, payload.data(), static_cast<uLong>(payload.size()), zlibLevel);
    blob.resize(kBlobHeader + packed);
}

bool decodeSampleBlock(std::span<const std::uint8_t> blob, std::vector<ControlSample>& out, std::string& error)
{
    std::vector<std::uint8_t> payload;
    if (!inflateBlock(blob, payload, error)) return false;
    const std::size_t n = payload[0] | (static_cast<std::size_t>(payload[1]) << 8);
    const std::size_t channels = payload[2];
    if (channels != kChannels.size()) {
        error = "sample block has " + std::to_string(channels) + " channels, format 1 has " +
                std::to_string(kChannels.size());
        return false;
    }
    const std::size_t base = out.size();
    out.resize(base + n);
    std::vector<std::int64_t> q(n);
    std::size_t pos = 4;
    for (const SampleChannel& ch : kChannels) {
        if (!decodeChannel(ch, payload, pos, q, std::span(out).subspan(base), error)) {
            out.resize(base);
            return false;
        }
    }
    if (pos != payload.size()) {
        error = "sample block has " + std::to_string(payload.size() - pos) + " trailing bytes";
        out.resize(base);
        return false;
    }
    return true;
}

} // namespace ns
