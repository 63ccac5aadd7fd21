#include "hardware/igtl/igtl_codec.hpp"

#include "hardware/igtl/igtl_wire.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

namespace ns::igtl {

namespace {

constexpr std::uint64_t kCrcPolynomial = 0x42F0E1EBA9EA3693ULL;

constexpr std::array<std::uint64_t, 256> makeCrcTable()
{
    std::array<std::uint64_t, 256> table{};
    for (std::uint64_t i = 0; i < 256; ++i) {
        std::uint64_t c = i << 56;
        for (int bit = 0; bit < 8; ++bit)
            c = (c & (1ULL << 63)) ? (c << 1) ^ kCrcPolynomial : c << 1;
        table[i] = c;
    }
    return table;
}
constexpr std::array<std::uint64_t, 256> kCrcTable = makeCrcTable();

constexpr double kMmPerM = 1000.0;

std::string describe(const Message& m)
{
    return m.header.type + " '" + m.header.device + "'";
}

Error wrongType(const Message& m, std::string_view expected)
{
    return {describe(m), "is not a " + std::string(expected) + " message"};
}

bool allFinite(std::span<const double> v)
{
    return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

} // namespace

std::uint64_t crc64(std::span<const std::uint8_t> bytes, std::uint64_t crc)
{
    for (std::uint8_t b : bytes)
        crc = kCrcTable[((crc >> 56) ^ b) & 0xFF] ^ (crc << 8);
    return crc;
}

std::uint64_t timestampFromSeconds(double seconds)
{
    if (!(seconds > 0)) return 0;
    if (seconds >= 4294967296.0) return ~0ULL;
    const double whole = std::floor(seconds);
    auto frac = static_cast<std::uint64_t>(std::llround((seconds - whole) * 4294967296.0));
    auto sec = static_cast<std::uint64_t>(whole);
    if (frac >= (1ULL << 32)) { // rounding carried into the next second
        frac = 0;
        ++sec;
    }
    return (sec << 32) | frac;
}

double secondsFromTimestamp(std::uint64_t stamp)
{
    return static_cast<double>(stamp >> 32) + static_cast<double>(stamp & 0xFFFFFFFFULL) / 4294967296.0;
}

std::uint64_t SensorUnit::pack() const
{
    std::uint64_t v = static_cast<std::uint64_t>(prefix & 0x0F) << 60;
    for (int i = 0; i < 6; ++i) {
        const std::uint64_t field =
            (static_cast<std::uint64_t>(unit[i] & 0x3F) << 4) | (static_cast<std::uint64_t>(exponent[i]) & 0x0F);
        v |= field << (50 - 10 * i);
    }
    return v;
}

SensorUnit SensorUnit::unpack(std::uint64_t packed)
{
    SensorUnit u;
    u.prefix = static_cast<std::uint8_t>(packed >> 60);
    for (int i = 0; i < 6; ++i) {
        const auto field = static_cast<unsigned>((packed >> (50 - 10 * i)) & 0x3FF);
        u.unit[i] = static_cast<std::uint8_t>(field >> 4);
        const int e = static_cast<int>(field & 0x0F);
        u.exponent[i] = static_cast<std::int8_t>(e >= 8 ? e - 16 : e);
    }
    return u;
}

SensorUnit newtons()
{
    SensorUnit u;
    u.unit[0] = kUnitNewton;
    u.exponent[0] = 1;
    return u;
}

SensorUnit millimetres()
{
    SensorUnit u;
    u.prefix = kUnitPrefixMilli;
    u.unit[0] = kUnitMetre;
    u.exponent[0] = 1;
    return u;
}

void encodeMessage(std::vector<std::uint8_t>& out, std::string_view type, std::string_view device, double timeS,
                   std::span<const std::uint8_t> content, const EncodeOptions& options)
{
    std::vector<std::uint8_t> body;
    if (options.headerVersion >= 2) {
        std::vector<std::uint8_t> metaHeader, metaData;
        if (!options.metadata.empty()) {
            putU16(metaHeader, static_cast<std::uint16_t>(options.metadata.size()));
            for (const auto& [key, value] : options.metadata) {
                putU16(metaHeader, static_cast<std::uint16_t>(key.size()));
                putU16(metaHeader, 3); // US-ASCII
                putU32(metaHeader, static_cast<std::uint32_t>(value.size()));
                metaData.insert(metaData.end(), key.begin(), key.end());
                metaData.insert(metaData.end(), value.begin(), value.end());
            }
        }
        putU16(body, kExtendedHeaderSize);
        putU16(body, static_cast<std::uint16_t>(metaHeader.size()));
        putU32(body, static_cast<std::uint32_t>(metaData.size()));
        putU32(body, options.messageId);
        body.insert(body.end(), content.begin(), content.end());
        body.insert(body.end(), metaHeader.begin(), metaHeader.end());
        body.insert(body.end(), metaData.begin(), metaData.end());
        content = body;
    }
    putU16(out, options.headerVersion);
    putFixedText(out, type, kTypeSize);
    putFixedText(out, device, kDeviceSize);
    putU64(out, timestampFromSeconds(timeS));
    putU64(out, content.size());
    putU64(out, crc64(content));
    out.insert(out.end(), content.begin(), content.end());
}

void encodeTransform(std::vector<std::uint8_t>& out, std::string_view device, double timeS, const Transform& t)
{
    std::vector<std::uint8_t> c;
    c.reserve(kTransformSize);
    // Column by column: R11 R21 R31 R12 R22 R32 R13 R23 R33, then the translation in mm.
    for (int col = 0; col < 3; ++col)
        for (int row = 0; row < 3; ++row)
            putF32(c, static_cast<float>(t.rotation[static_cast<std::size_t>(row * 3 + col)]));
    for (double v : t.translationM)
        putF32(c, static_cast<float>(v * kMmPerM));
    encodeMessage(out, "TRANSFORM", device, timeS, c);
}

void encodePoints(std::vector<std::uint8_t>& out, std::string_view device, double timeS,
                  std::span<const PointElement> points)
{
    std::vector<std::uint8_t> c;
    c.reserve(points.size() * kPointElementSize);
    for (const PointElement& p : points) {
        putFixedText(c, p.name, 64);
        putFixedText(c, p.group, 32);
        c.insert(c.end(), p.rgba.begin(), p.rgba.end());
        for (double v : p.positionM)
            putF32(c, static_cast<float>(v * kMmPerM));
        putF32(c, static_cast<float>(p.radiusM * kMmPerM));
        putFixedText(c, p.owner, 20);
    }
    encodeMessage(out, "POINT", device, timeS, c);
}

void encodeStatus(std::vector<std::uint8_t>& out, std::string_view device, double timeS, const StatusMessage& s)
{
    std::vector<std::uint8_t> c;
    putU16(c, s.code);
    putU64(c, static_cast<std::uint64_t>(s.subcode));
    putFixedText(c, s.errorName, 20);
    const std::string_view text(s.message.data(), std::min(s.message.size(), std::strlen(s.message.c_str())));
    c.insert(c.end(), text.begin(), text.end());
    c.push_back(0);
    encodeMessage(out, "STATUS", device, timeS, c);
}

void encodeString(std::vector<std::uint8_t>& out, std::string_view device, double timeS, std::string_view text)
{
    text = text.substr(0, 0xFFFF);
    std::vector<std::uint8_t> c;
    putU16(c, 3);
    putU16(c, static_cast<std::uint16_t>(text.size()));
    c.insert(c.end(), text.begin(), text.end());
    encodeMessage(out, "STRING", device, timeS, c);
}

void encodeSensor(std::vector<std::uint8_t>& out, std::string_view device, double timeS, std::span<const double> values,
                  const SensorUnit& unit)
{
    values = values.first(std::min<std::size_t>(values.size(), 255));
    std::vector<std::uint8_t> c;
    c.push_back(static_cast<std::uint8_t>(values.size()));
    c.push_back(0);
    putU64(c, unit.pack());
    for (double v : values)
        putU64(c, std::bit_cast<std::uint64_t>(v));
    encodeMessage(out, "SENSOR", device, timeS, c);
}

Result<Transform> decodeTransform(const Message& m)
{
    if (m.header.type != "TRANSFORM") return wrongType(m, "TRANSFORM");
    if (m.content.size() != kTransformSize)
        return Error{describe(m), "content is " + std::to_string(m.content.size()) + " bytes, not 48"};
    WireReader r(m.content);
    std::array<double, 12> v{};
    for (double& x : v)
        x = r.f32();
    if (!allFinite(v)) return Error{describe(m), "a matrix element is not finite"};
    Transform t;
    for (int col = 0; col < 3; ++col)
        for (int row = 0; row < 3; ++row)
            t.rotation[static_cast<std::size_t>(row * 3 + col)] = v[static_cast<std::size_t>(col * 3 + row)];
    for (int i = 0; i < 3; ++i)
        t.translationM[static_cast<std::size_t>(i)] = v[static_cast<std::size_t>(9 + i)] / kMmPerM;
    return t;
}

Result<std::vector<PointElement>> decodePoints(const Message& m)
{
    if (m.header.type != "POINT") return wrongType(m, "POINT");
    if (m.content.empty() || m.content.size() % kPointElementSize != 0)
        return Error{describe(m),
                     "content is " + std::to_string(m.content.size()) + " bytes, not a positive multiple of 136"};
    std::vector<PointElement> points(m.content.size() / kPointElementSize);
    WireReader r(m.content);
    for (PointElement& p : points) {
        p.name = r.fixedText(64);
        p.group = r.fixedText(32);
        for (auto& c : p.rgba)
            c = r.u8();
        std::array<double, 4> v{};
        for (double& x : v)
            x = r.f32();
        if (!allFinite(v)) return Error{describe(m), "point '" + p.name + "' has a coordinate that is not finite"};
        for (int i = 0; i < 3; ++i)
            p.positionM[static_cast<std::size_t>(i)] = v[static_cast<std::size_t>(i)] / kMmPerM;
        p.radiusM = v[3] / kMmPerM;
        p.owner = r.fixedText(20);
    }
    return points;
}

Result<StatusMessage> decodeStatus(const Message& m)
{
    if (m.header.type != "STATUS") return wrongType(m, "STATUS");
    if (m.content.size() < kStatusFixedSize)
        return Error{describe(m), "content is " + std::to_string(m.content.size()) + " bytes, under 30"};
    WireReader r(m.content);
    StatusMessage s;
    s.code = r.u16();
    s.subcode = static_cast<std::int64_t>(r.u64());
    s.errorName = r.fixedText(20);
    s.message = r.fixedText(m.content.size() - kStatusFixedSize); // to the first NUL, if any
    return s;
}

Result<StringMessage> decodeString(const Message& m)
{
    if (m.header.type != "STRING") return wrongType(m, "STRING");
    if (m.content.size() < 4)
        return Error{describe(m), "content is " + std::to_string(m.content.size()) + " bytes, under 4"};
    WireReader r(m.content);
    StringMessage s;
    s.encoding = r.u16();
    const std::uint16_t length = r.u16();
    if (m.content.size() != 4u + length)
        return Error{describe(m), "announces " + std::to_string(length) + " characters in " +
                                      std::to_string(m.content.size() - 4) + " bytes"};
    s.text.assign(reinterpret_cast<const char*>(m.content.data()) + 4, length);
    return s;
}

Result<SensorMessage> decodeSensor(const Message& m)
{
    if (m.header.type != "SENSOR") return wrongType(m, "SENSOR");
    if (m.content.size() < 10)
        return Error{describe(m), "content is " + std::to_string(m.content.size()) + " bytes, under 10"};
    WireReader r(m.content);
    SensorMessage s;
    const std::uint8_t n = r.u8();
    s.status = r.u8();
    s.unit = r.u64();
    if (m.content.size() != 10u + 8u * n)
        return Error{describe(m), "announces " + std::to_string(n) + " values in " +
                                      std::to_string(m.content.size() - 10) + " bytes"};
    s.values.resize(n);
    for (double& v : s.values)
        v = std::bit_cast<double>(r.u64());
    return s;
}

double rotationError(const Transform& t)
{
    const auto& R = t.rotation;
    double worst = 0;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            double dot = 0;
            for (int k = 0; k < 3; ++k)
                dot += R[static_cast<std::size_t>(k * 3 + i)] * R[static_cast<std::size_t>(k * 3 + j)];
            worst = std::max(worst, std::abs(dot - (i == j ? 1.0 : 0.0)));
        }
    const double det =
        R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) + R[2] * (R[3] * R[7] - R[4] * R[6]);
    return std::max(worst, std::abs(det - 1.0));
}

} // namespace ns::igtl
