// The OpenIGTLink codec and framer (hardware/igtl) against libopenigtlink 1.11's own message
// classes: packed by the library and parsed by ours, packed by ours and unpacked by the library
// (CRC checked there too); the framer on split reads, several messages per read, header version 2
// (as 3D Slicer sends), bad CRCs, absurd sizes, unknown types and garbage.
#include "hardware/igtl/igtl_codec.hpp"
#include "hardware/igtl/igtl_framer.hpp"

#include <QtTest>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <igtlMessageHeader.h>
#include <igtlPointMessage.h>
#include <igtlSensorMessage.h>
#include <igtlStatusMessage.h>
#include <igtlStringMessage.h>
#include <igtlTransformMessage.h>
#include <igtlUnit.h>
#include <igtl_unit.h>
#include <igtl_util.h>
#include <random>
#include <string_view>

namespace nig = ns::igtl;
using Bytes = std::vector<std::uint8_t>;

namespace {

Bytes packed(::igtl::MessageBase* m)
{
    m->Pack();
    const auto* p = static_cast<const std::uint8_t*>(m->GetPackPointer());
    return Bytes(p, p + m->GetPackSize());
}

/// All whole messages of `bytes` (fed at once) through our framer; fails on anything else.
std::vector<nig::Message> frameAll(const Bytes& bytes)
{
    nig::StreamFramer f;
    f.feed(bytes);
    std::vector<nig::Message> out;
    nig::Message m;
    for (;;) {
        const nig::FrameStatus s = f.next(m);
        if (s == nig::FrameStatus::NeedMore) break;
        if (s != nig::FrameStatus::Message) {
            qWarning("framer: %s", f.reason().c_str());
            return {};
        }
        out.push_back(m);
    }
    return out;
}

/// Our bytes into the library: header, then the body into a message of type T (CRC checked).
template <class T> typename T::Pointer unpackWithLibrary(const Bytes& bytes, bool* ok)
{
    *ok = false;
    auto header = ::igtl::MessageHeader::New();
    header->InitPack();
    if (bytes.size() < static_cast<std::size_t>(header->GetPackSize())) return T::New();
    std::memcpy(header->GetPackPointer(), bytes.data(), static_cast<std::size_t>(header->GetPackSize()));
    header->Unpack();
    auto msg = T::New();
    msg->SetMessageHeader(header);
    msg->AllocatePack();
    if (bytes.size() != nig::kHeaderSize + static_cast<std::size_t>(msg->GetPackBodySize())) return msg;
    std::memcpy(msg->GetPackBodyPointer(), bytes.data() + nig::kHeaderSize,
                static_cast<std::size_t>(msg->GetPackBodySize()));
    *ok = (msg->Unpack(1) & ::igtl::MessageHeader::UNPACK_BODY) != 0;
    return msg;
}

// A header version 2 message written field by field here (not by the codec), as Slicer 5 writes
// it: the 12-byte extended header, the content, the metadata header (entry count, then per entry
// key size, value encoding, value size) and the metadata.
void put(Bytes& b, std::uint64_t v, int bytes)
{
    for (int i = bytes - 1; i >= 0; --i)
        b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

Bytes handMadeV2(const char* type, const char* device, const Bytes& content,
                 const std::vector<std::pair<std::string, std::string>>& meta)
{
    Bytes metaHeader, metaData;
    put(metaHeader, meta.size(), 2);
    for (const auto& [k, v] : meta) {
        put(metaHeader, k.size(), 2);
        put(metaHeader, 3, 2);
        put(metaHeader, v.size(), 4);
        metaData.insert(metaData.end(), k.begin(), k.end());
        metaData.insert(metaData.end(), v.begin(), v.end());
    }
    Bytes body;
    put(body, 12, 2);
    put(body, metaHeader.size(), 2);
    put(body, metaData.size(), 4);
    put(body, 77, 4); // message id
    body.insert(body.end(), content.begin(), content.end());
    body.insert(body.end(), metaHeader.begin(), metaHeader.end());
    body.insert(body.end(), metaData.begin(), metaData.end());
    Bytes msg;
    put(msg, 2, 2);
    char typeField[12] = {}, deviceField[20] = {};
    std::memcpy(typeField, type, std::min(std::strlen(type), sizeof typeField));
    std::memcpy(deviceField, device, std::min(std::strlen(device), sizeof deviceField));
    msg.insert(msg.end(), typeField, typeField + 12);
    msg.insert(msg.end(), deviceField, deviceField + 20);
    put(msg, 0x0000000100000000ULL, 8); // 1 s
    put(msg, body.size(), 8);
    put(msg, ::crc64(body.data(), body.size(), 0ULL), 8); // the library's CRC
    msg.insert(msg.end(), body.begin(), body.end());
    return msg;
}

Bytes slicerStatusContent()
{
    Bytes c;
    put(c, 1, 2); // OK
    put(c, 0, 8);
    c.insert(c.end(), 20, 0);
    const char text[] = "Connected";
    c.insert(c.end(), text, text + sizeof text);
    return c;
}

nig::Transform sampleTransform()
{
    const double a = 0.3, b = -0.2; // rotation about z then x
    nig::Transform t;
    const double ca = std::cos(a), sa = std::sin(a), cb = std::cos(b), sb = std::sin(b);
    // Rz(a) * Rx(b), row-major
    t.rotation = {ca, -sa * cb, sa * sb, sa, ca * cb, -ca * sb, 0, sb, cb};
    t.translationM = {0.0123, -0.0045, -0.0678};
    return t;
}

} // namespace

class TstIgtlCodec : public QObject {
    Q_OBJECT
private slots:
    void crcMatchesTheLibrary();
    void timestampMatchesTheLibrary();
    void transformFromTheLibrary();
    void transformToTheLibrary();
    void pointsBothWays();
    void statusBothWays();
    void stringBothWays();
    void sensorBothWays();
    void splitReadsAnyWay();
    void headerVersion2LikeSlicer();
    void headerVersion2Refusals();
    void badCrcSkipped();
    void absurdSizeClosesBeforeAllocating();
    void unknownTypeSkippedAndCounted();
    void garbageCloses();
    void decodersRefuseMalformed();
};

void TstIgtlCodec::crcMatchesTheLibrary()
{
    std::mt19937 rng(3);
    for (int n : {0, 1, 7, 48, 1000}) {
        Bytes b(static_cast<std::size_t>(n));
        for (auto& x : b)
            x = static_cast<std::uint8_t>(rng());
        QCOMPARE(nig::crc64(b), static_cast<std::uint64_t>(::crc64(b.data(), b.size(), 0ULL)));
    }
}

void TstIgtlCodec::timestampMatchesTheLibrary()
{
    auto msg = ::igtl::StringMessage::New();
    msg->SetString("x");
    msg->SetTimeStamp(1700000000u, 0x80000000u); // .5 s
    const auto v = frameAll(packed(msg));
    QCOMPARE(v.size(), std::size_t{1});
    QCOMPARE(nig::secondsFromTimestamp(v[0].header.timestamp), 1700000000.5);
    QCOMPARE(nig::timestampFromSeconds(1700000000.5), v[0].header.timestamp);
}

void TstIgtlCodec::transformFromTheLibrary()
{
    const nig::Transform t = sampleTransform();
    ::igtl::Matrix4x4 m;
    ::igtl::IdentityMatrix(m);
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c)
            m[r][c] = static_cast<float>(t.rotation[static_cast<std::size_t>(r * 3 + c)]);
        m[r][3] = static_cast<float>(t.translationM[static_cast<std::size_t>(r)] * 1000);
    }
    auto msg = ::igtl::TransformMessage::New();
    msg->SetDeviceName("TargetToRobot");
    msg->SetMatrix(m);
    const auto v = frameAll(packed(msg));
    QCOMPARE(v.size(), std::size_t{1});
    QCOMPARE(v[0].header.device, std::string("TargetToRobot"));
    const auto got = nig::decodeTransform(v[0]);
    QVERIFY2(got.ok(), got.ok() ? "" : got.error().message().c_str());
    for (std::size_t i = 0; i < 9; ++i)
        QVERIFY(std::abs(got->rotation[i] - t.rotation[i]) < 1e-6);
    for (std::size_t i = 0; i < 3; ++i)
        QVERIFY(std::abs(got->translationM[i] - t.translationM[i]) < 1e-8); // float mm: 10 nm
    QVERIFY(nig::rotationError(*got) < 1e-6);
}

void TstIgtlCodec::transformToTheLibrary()
{
    const nig::Transform t = sampleTransform();
    Bytes b;
    nig::encodeTransform(b, "NeedleTipToRobot", 12.25, t);
    QCOMPARE(b.size(), nig::kHeaderSize + nig::kTransformSize);
    bool ok = false;
    auto msg = unpackWithLibrary<::igtl::TransformMessage>(b, &ok);
    QVERIFY(ok);
    QCOMPARE(std::string(msg->GetDeviceName()), std::string("NeedleTipToRobot"));
    unsigned sec = 0, frac = 0;
    msg->GetTimeStamp(&sec, &frac);
    QCOMPARE(sec, 12u);
    QCOMPARE(frac, 0x40000000u);
    ::igtl::Matrix4x4 m;
    msg->GetMatrix(m);
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c)
            QVERIFY(std::abs(m[r][c] - t.rotation[static_cast<std::size_t>(r * 3 + c)]) < 1e-6);
        QVERIFY(std::abs(m[r][3] - t.translationM[static_cast<std::size_t>(r)] * 1000) < 1e-4);
    }
}

void TstIgtlCodec::pointsBothWays()
{
    std::vector<nig::PointElement> pts(3);
    const char* names[] = {"Entry", "Target", "RCM"};
    for (std::size_t i = 0; i < 3; ++i) {
        pts[i].name = names[i];
        pts[i].group = "Plan";
        pts[i].rgba = {static_cast<std::uint8_t>(10 * i), 20, 30, 255};
        pts[i].positionM = {0.001 * static_cast<double>(i), -0.002, 0.0405};
        pts[i].radiusM = 0.001;
        pts[i].owner = "Robot";
    }
    Bytes b;
    nig::encodePoints(b, "Plan", 1.0, pts);
    bool ok = false;
    auto msg = unpackWithLibrary<::igtl::PointMessage>(b, &ok);
    QVERIFY(ok);
    QCOMPARE(msg->GetNumberOfPointElement(), 3);
    for (int i = 0; i < 3; ++i) {
        ::igtl::PointElement::Pointer e;
        msg->GetPointElement(i, e);
        QCOMPARE(std::string(e->GetName()), std::string(names[i]));
        QCOMPARE(std::string(e->GetGroupName()), std::string("Plan"));
        QCOMPARE(std::string(e->GetOwner()), std::string("Robot"));
        float p[3];
        e->GetPosition(p);
        QVERIFY(std::abs(p[0] - 1.0f * static_cast<float>(i)) < 1e-5f && std::abs(p[2] - 40.5f) < 1e-4f);
        QVERIFY(std::abs(e->GetRadius() - 1.0f) < 1e-6f);
        std::uint8_t rgba[4];
        e->GetRGBA(rgba);
        QCOMPARE(int(rgba[0]), 10 * i);
    }
    // and back: the library's packing parsed by ours
    const auto v = frameAll(packed(msg));
    QCOMPARE(v.size(), std::size_t{1});
    const auto got = nig::decodePoints(v[0]);
    QVERIFY(got.ok());
    QCOMPARE(got->size(), std::size_t{3});
    QCOMPARE((*got)[1].name, std::string("Target"));
    QVERIFY(std::abs((*got)[2].positionM[0] - 0.002) < 1e-9);
}

void TstIgtlCodec::statusBothWays()
{
    nig::StatusMessage s{nig::kStatusHardwareFailure, -42, "tracking-error", "slave leg 3 did not follow"};
    Bytes b;
    nig::encodeStatus(b, "Fault", 2.0, s);
    bool ok = false;
    auto msg = unpackWithLibrary<::igtl::StatusMessage>(b, &ok);
    QVERIFY(ok);
    QCOMPARE(msg->GetCode(), 18);
    QCOMPARE(msg->GetSubCode(), igtlInt64{-42});
    QCOMPARE(std::string(msg->GetErrorName()), std::string("tracking-error"));
    QCOMPARE(std::string(msg->GetStatusString()), std::string("slave leg 3 did not follow"));

    auto lib = ::igtl::StatusMessage::New();
    lib->SetDeviceName("Slicer");
    lib->SetCode(::igtl::StatusMessage::STATUS_NOT_READY);
    lib->SetSubCode(7);
    lib->SetErrorName("busy");
    lib->SetStatusString("starting");
    const auto v = frameAll(packed(lib));
    QCOMPARE(v.size(), std::size_t{1});
    const auto got = nig::decodeStatus(v[0]);
    QVERIFY(got.ok());
    QCOMPARE(got->code, std::uint16_t{13});
    QCOMPARE(got->subcode, std::int64_t{7});
    QCOMPARE(got->errorName, std::string("busy"));
    QCOMPARE(got->message, std::string("starting"));
}

void TstIgtlCodec::stringBothWays()
{
    Bytes b;
    nig::encodeString(b, "Event", 3.0, "step: Align -> Insert");
    bool ok = false;
    auto msg = unpackWithLibrary<::igtl::StringMessage>(b, &ok);
    QVERIFY(ok);
    QCOMPARE(std::string(msg->GetString()), std::string("step: Align -> Insert"));

    auto lib = ::igtl::StringMessage::New();
    lib->SetDeviceName("Cmd");
    lib->SetString("hello");
    const auto v = frameAll(packed(lib));
    QCOMPARE(v.size(), std::size_t{1});
    const auto got = nig::decodeString(v[0]);
    QVERIFY(got.ok());
    QCOMPARE(got->text, std::string("hello"));
}

void TstIgtlCodec::sensorBothWays()
{
    auto unit = ::igtl::Unit::New();
    unit->Init();
    unit->SetPrefix(IGTL_UNIT_PREFIX_MILLI);
    unit->Append(IGTL_UNIT_SI_BASE_METER, 1);
    QCOMPARE(nig::millimetres().pack(), static_cast<std::uint64_t>(unit->Pack()));
    auto n = ::igtl::Unit::New();
    n->Init();
    n->Append(IGTL_UNIT_SI_DERIVED_NEWTON, 1);
    QCOMPARE(nig::newtons().pack(), static_cast<std::uint64_t>(n->Pack()));
    // A negative exponent: ours unpacked by the library's C unpacker. (1.11's Unit::Pack of N s^-2
    // does not keep the newton, so the comparison is this way round.)
    nig::SensorUnit mine = nig::newtons();
    mine.unit[1] = 0x03;
    mine.exponent[1] = -2;
    igtl_unit_data data;
    QCOMPARE(igtl_unit_unpack(mine.pack(), &data), 1);
    QCOMPARE(int(data.unit[0]), int(nig::kUnitNewton));
    QCOMPARE(int(data.exp[0]), 1);
    QCOMPARE(int(data.unit[1]), 3);
    QCOMPARE(int(data.exp[1]), -2);
    QCOMPARE(int(nig::SensorUnit::unpack(mine.pack()).exponent[1]), -2);
    const nig::SensorUnit back = nig::SensorUnit::unpack(unit->Pack());
    QCOMPARE(int(back.prefix), int(nig::kUnitPrefixMilli));
    QCOMPARE(int(back.exponent[0]), 1);

    const double force[3] = {0.25, -1.5, 3.0};
    Bytes b;
    nig::encodeSensor(b, "NeedleForce", 4.0, force, nig::newtons());
    bool ok = false;
    auto msg = unpackWithLibrary<::igtl::SensorMessage>(b, &ok);
    QVERIFY(ok);
    QCOMPARE(msg->GetLength(), 3u);
    QCOMPARE(msg->GetValue(1), -1.5);
    QCOMPARE(static_cast<std::uint64_t>(msg->GetUnit()), nig::newtons().pack());
    const auto v = frameAll(packed(msg));
    QCOMPARE(v.size(), std::size_t{1});
    const auto got = nig::decodeSensor(v[0]);
    QVERIFY(got.ok());
    QCOMPARE(got->values, std::vector<double>(force, force + 3));
}

void TstIgtlCodec::splitReadsAnyWay()
{
    Bytes stream;
    nig::encodeTransform(stream, "NeedleTipToRobot", 1.0, sampleTransform());
    nig::encodeString(stream, "Event", 1.0, "first");
    nig::encodeStatus(stream, "Rig", 1.0, {nig::kStatusOk, 0, "", "ready"});
    nig::encodeMessage(stream, "STRING", "V2", 1.0, Bytes{0, 3, 0, 2, 'o', 'k'}, {2, 5, {{"k", "v"}}});
    nig::encodeString(stream, "Event", 1.0, "last");
    const std::vector<std::string> expect{"NeedleTipToRobot", "Event", "Rig", "V2", "Event"};

    std::mt19937 rng(11);
    for (int trial = 0; trial < 50; ++trial) {
        nig::StreamFramer f;
        std::vector<std::string> got;
        std::size_t pos = 0;
        while (pos < stream.size()) {
            // trial 0: one byte at a time; others: random chunks of 1..200 bytes
            const std::size_t n = trial == 0 ? 1 : std::min<std::size_t>(1 + rng() % 200, stream.size() - pos);
            f.feed(std::span(stream).subspan(pos, n));
            pos += n;
            nig::Message m;
            nig::FrameStatus s;
            while ((s = f.next(m)) == nig::FrameStatus::Message)
                got.push_back(m.header.device);
            QCOMPARE(s, nig::FrameStatus::NeedMore);
        }
        QCOMPARE(got, expect);
        QCOMPARE(f.stats().messages, std::uint64_t{5});
        QCOMPARE(f.buffered(), std::size_t{0});
    }
}

void TstIgtlCodec::headerVersion2LikeSlicer()
{
    // Slicer's first message: a header-version-2 STATUS with an empty metadata header (count 0).
    Bytes stream = handMadeV2("STATUS", "", slicerStatusContent(), {});
    const Bytes withMeta = handMadeV2("STATUS", "SlicerStatus", slicerStatusContent(), {{"Role", "Navigation"}});
    stream.insert(stream.end(), withMeta.begin(), withMeta.end());
    const auto v = frameAll(stream);
    QCOMPARE(v.size(), std::size_t{2});
    for (const auto& m : v) {
        QCOMPARE(m.header.version, std::uint16_t{2});
        QCOMPARE(m.messageId, std::uint32_t{77});
        const auto s = nig::decodeStatus(m);
        QVERIFY2(s.ok(), s.ok() ? "" : s.error().message().c_str());
        QCOMPARE(s->code, std::uint16_t{1});
        QCOMPARE(s->message, std::string("Connected"));
    }
    QVERIFY(v[0].metadata.empty());
    QCOMPARE(v[1].metadata.size(), std::size_t{1});
    QCOMPARE(v[1].metadata[0].first, std::string("Role"));
    QCOMPARE(v[1].metadata[0].second, std::string("Navigation"));

    // Our header-version-2 encoder gives the same bytes as the hand-made message.
    Bytes ours;
    nig::encodeMessage(ours, "STATUS", "SlicerStatus", 1.0, slicerStatusContent(), {2, 77, {{"Role", "Navigation"}}});
    QCOMPARE(ours, withMeta);
}

void TstIgtlCodec::headerVersion2Refusals()
{
    const Bytes content = slicerStatusContent();
    struct Case {
        const char* name;
        int offset; // into the body
        std::uint8_t value;
        const char* reason;
    } cases[] = {
        {"extended header size 4", 1, 4, "extended header"},
        {"metadata header too big", 3, 0xF0, "metadata"},
        {"entry count lies", static_cast<int>(12 + content.size() + 1), 9, "metadata"},
    };
    for (const Case& c : cases) {
        Bytes m = handMadeV2("STATUS", "S", content, {{"a", "b"}});
        m[nig::kHeaderSize + static_cast<std::size_t>(c.offset)] = c.value;
        const std::span<const std::uint8_t> body(m.data() + nig::kHeaderSize, m.size() - nig::kHeaderSize);
        const std::uint64_t crc = nig::crc64(body);
        for (int i = 0; i < 8; ++i)
            m[50 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(crc >> (56 - 8 * i));
        Bytes next;
        nig::encodeString(next, "After", 0, "x");
        m.insert(m.end(), next.begin(), next.end());
        nig::StreamFramer f;
        f.feed(m);
        nig::Message out;
        QCOMPARE(f.next(out), nig::FrameStatus::Skipped);
        QVERIFY2(f.reason().find(c.reason) != std::string::npos, (std::string(c.name) + ": " + f.reason()).c_str());
        QCOMPARE(f.stats().badExtendedHeaders, std::uint64_t{1});
        QCOMPARE(f.next(out), nig::FrameStatus::Message); // framing intact: the next one arrives
        QCOMPARE(out.header.device, std::string("After"));
    }
}

void TstIgtlCodec::badCrcSkipped()
{
    Bytes stream;
    nig::encodeTransform(stream, "TargetToRobot", 0, sampleTransform());
    stream[nig::kHeaderSize + 5] ^= 0x01; // one bit of the body
    nig::encodeString(stream, "After", 0, "x");
    nig::StreamFramer f;
    f.feed(stream);
    nig::Message m;
    QCOMPARE(f.next(m), nig::FrameStatus::Skipped);
    QVERIFY2(f.reason().find("CRC-64 mismatch") != std::string::npos, f.reason().c_str());
    QVERIFY(f.reason().find("TargetToRobot") != std::string::npos);
    QCOMPARE(f.stats().crcErrors, std::uint64_t{1});
    QCOMPARE(f.next(m), nig::FrameStatus::Message);
    QCOMPARE(m.header.device, std::string("After"));
    QCOMPARE(f.stats().messages, std::uint64_t{1});

    // The library refuses the same corrupted bytes (its CRC agrees with ours).
    Bytes bad;
    nig::encodeTransform(bad, "T", 0, sampleTransform());
    bad[nig::kHeaderSize + 5] ^= 0x01;
    bool ok = true;
    unpackWithLibrary<::igtl::TransformMessage>(bad, &ok);
    QVERIFY(!ok);
}

void TstIgtlCodec::absurdSizeClosesBeforeAllocating()
{
    Bytes m;
    nig::encodeString(m, "Huge", 0, "x");
    m.resize(nig::kHeaderSize);
    for (int i = 0; i < 8; ++i) // BODY_SIZE = 2^63
        m[42 + static_cast<std::size_t>(i)] = i == 0 ? 0x80 : 0;
    nig::StreamFramer f;
    f.feed(m);
    nig::Message out;
    QCOMPARE(f.next(out), nig::FrameStatus::Closed);
    QVERIFY2(f.reason().find("9223372036854775808") != std::string::npos, f.reason().c_str());
    QVERIFY(f.reason().find("cap") != std::string::npos);
    QVERIFY(f.closed());
    QCOMPARE(f.buffered(), std::size_t{0});
    QCOMPARE(out.content.capacity(), std::size_t{0}); // nothing allocated for the body
    f.feed(m);                                        // a closed framer takes nothing more
    QCOMPARE(f.buffered(), std::size_t{0});
    QCOMPARE(f.next(out), nig::FrameStatus::Closed);

    // Just over the configured cap: refused on the header alone, before the body arrives.
    nig::StreamFramer small(nig::FramerLimits{1000, 8});
    Bytes big;
    nig::encodeMessage(big, "STRING", "Big", 0, Bytes(1001, 0));
    small.feed(std::span(big).first(nig::kHeaderSize));
    QCOMPARE(small.next(out), nig::FrameStatus::Closed);
}

void TstIgtlCodec::unknownTypeSkippedAndCounted()
{
    Bytes stream;
    nig::encodeMessage(stream, "IMAGE", "CT", 0, Bytes(300, 7));
    nig::encodeMessage(stream, "GET_STATUS", "Q", 0, Bytes{});
    nig::encodeString(stream, "After", 0, "x");
    nig::StreamFramer f;
    f.feed(stream);
    nig::Message m;
    QCOMPARE(f.next(m), nig::FrameStatus::Skipped);
    QVERIFY2(f.reason().find("unknown message type IMAGE 'CT'") != std::string::npos, f.reason().c_str());
    QCOMPARE(f.next(m), nig::FrameStatus::Skipped);
    QCOMPARE(f.next(m), nig::FrameStatus::Message);
    QCOMPARE(f.stats().unknownTypes, std::uint64_t{2});
    QCOMPARE(f.next(m), nig::FrameStatus::NeedMore);
}

void TstIgtlCodec::garbageCloses()
{
    // string_view literals: the binary one starts with a NUL and is shorter than the HTTP one.
    using namespace std::string_view_literals;
    const std::string_view texts[] = {
        "GET / HTTP/1.1\r\nHost: localhost\r\n\r\n"
        "........................................"sv,
        "\x00\x01\x01\x02\x03 binary garbage that is long enough to be a header..........."sv};
    for (const std::string_view t : texts) {
        QVERIFY(t.size() >= 58); // at least one header's worth of bytes
        Bytes b(t.begin(), t.end());
        nig::StreamFramer f;
        f.feed(b);
        nig::Message m;
        QCOMPARE(f.next(m), nig::FrameStatus::Closed);
        QVERIFY(!f.reason().empty());
    }
}

void TstIgtlCodec::decodersRefuseMalformed()
{
    nig::Message m;
    m.header.type = "TRANSFORM";
    m.header.device = "TargetToRobot";
    m.content.assign(40, 0);
    auto t = nig::decodeTransform(m);
    QVERIFY(!t.ok());
    QCOMPARE(t.error().message(), std::string("TRANSFORM 'TargetToRobot': content is 40 bytes, not 48"));
    Bytes nan;
    nig::Transform tr = sampleTransform();
    tr.translationM[1] = std::nan("");
    nig::encodeTransform(nan, "TargetToRobot", 0, tr);
    const auto v = frameAll(nan);
    QCOMPARE(v.size(), std::size_t{1});
    t = nig::decodeTransform(v[0]);
    QVERIFY(!t.ok());
    QVERIFY(t.error().why.find("not finite") != std::string::npos);
    QVERIFY(!nig::decodeStatus(v[0]).ok()); // wrong type

    m.header.type = "STRING";
    m.content = {0, 3, 0, 9, 'a', 'b'};
    const auto s = nig::decodeString(m);
    QVERIFY(!s.ok());
    QVERIFY(s.error().why.find("announces 9 characters in 2 bytes") != std::string::npos);
    m.header.type = "POINT";
    m.content.assign(137, 0);
    QVERIFY(!nig::decodePoints(m).ok());
    m.header.type = "STATUS";
    m.content.assign(29, 0);
    QVERIFY(!nig::decodeStatus(m).ok());
    m.header.type = "SENSOR";
    m.content = {2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1};
    QVERIFY(!nig::decodeSensor(m).ok());
    nig::Transform skew;
    skew.rotation[1] = 0.5;
    QVERIFY(nig::rotationError(skew) > 0.4);
    QVERIFY(nig::rotationError(sampleTransform()) < 1e-12);
}

QTEST_APPLESS_MAIN(TstIgtlCodec)
#include "tst_igtl_codec.moc"
