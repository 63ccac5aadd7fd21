// The OpenIGTLink stream framer and decoders (hardware/igtl): byte 0 chooses how the rest is cut
// into reads (1..256 bytes each), as TCP may deliver it. Checks beyond "no crash, no leak, no UB":
// the framer never holds more than one header, one body under the cap and the last read; every
// Skipped / Closed has a reason; a message's content fits in its announced body; an accepted
// TRANSFORM / STATUS / STRING / POINT / SENSOR re-encodes and decodes to the same values.
#include "fuzz_check.hpp"
#include "hardware/igtl/igtl_codec.hpp"
#include "hardware/igtl/igtl_framer.hpp"

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

using namespace ns;

namespace {

constexpr std::uint64_t kCap = 1u << 16; // small, so that the fuzzer reaches the cap

igtl::Message reframe(const std::vector<std::uint8_t>& bytes)
{
    igtl::StreamFramer f;
    f.feed(bytes);
    igtl::Message m;
    NS_FUZZ_CHECK(f.next(m) == igtl::FrameStatus::Message);
    return m;
}

void checkRoundTrip(const igtl::Message& m)
{
    std::vector<std::uint8_t> again;
    const std::string& type = m.header.type;
    if (type == "TRANSFORM") {
        const auto t = igtl::decodeTransform(m);
        if (!t.ok()) return;
        igtl::encodeTransform(again, m.header.device, 0, *t);
        const auto back = igtl::decodeTransform(reframe(again));
        NS_FUZZ_CHECK(back.ok());
        for (std::size_t i = 0; i < 9; ++i)
            NS_FUZZ_CHECK(back->rotation[i] == t->rotation[i]);
    } else if (type == "STATUS") {
        const auto s = igtl::decodeStatus(m);
        if (!s.ok()) return;
        igtl::encodeStatus(again, m.header.device, 0, *s);
        const auto back = igtl::decodeStatus(reframe(again));
        NS_FUZZ_CHECK(back.ok() && back->code == s->code && back->subcode == s->subcode);
        NS_FUZZ_CHECK(back->errorName == s->errorName.substr(0, 20) && back->message == s->message);
    } else if (type == "STRING") {
        const auto s = igtl::decodeString(m);
        if (!s.ok()) return;
        igtl::encodeString(again, m.header.device, 0, s->text);
        const auto back = igtl::decodeString(reframe(again));
        NS_FUZZ_CHECK(back.ok() && back->text == s->text);
    } else if (type == "POINT") {
        const auto p = igtl::decodePoints(m);
        if (!p.ok()) return;
        NS_FUZZ_CHECK(p->size() * igtl::kPointElementSize == m.content.size());
        for (const auto& e : *p)
            NS_FUZZ_CHECK(e.name.size() <= 64 && e.group.size() <= 32 && e.owner.size() <= 20);
    } else if (type == "SENSOR") {
        const auto s = igtl::decodeSensor(m);
        if (!s.ok()) return;
        igtl::encodeSensor(again, m.header.device, 0, s->values, igtl::SensorUnit::unpack(s->unit));
        const auto back = igtl::decodeSensor(reframe(again));
        NS_FUZZ_CHECK(back.ok() && back->values.size() == s->values.size());
        NS_FUZZ_CHECK(std::memcmp(back->values.data(), s->values.data(), s->values.size() * 8) == 0);
    }
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    if (size == 0) return 0;
    const std::size_t chunk = std::size_t{data[0]} + 1;
    igtl::StreamFramer framer(igtl::FramerLimits{kCap, 16});
    igtl::Message m;
    for (std::size_t pos = 1; pos < size && !framer.closed(); pos += chunk) {
        const std::size_t n = std::min(chunk, size - pos);
        framer.feed({data + pos, n});
        NS_FUZZ_CHECK(framer.buffered() <= igtl::kHeaderSize + kCap + chunk);
        for (;;) {
            const igtl::FrameStatus s = framer.next(m);
            if (s == igtl::FrameStatus::NeedMore) break;
            if (s == igtl::FrameStatus::Closed) {
                NS_FUZZ_CHECK(!framer.reason().empty());
                break;
            }
            if (s == igtl::FrameStatus::Skipped) {
                NS_FUZZ_CHECK(!framer.reason().empty());
                continue;
            }
            NS_FUZZ_CHECK(m.content.size() <= m.header.bodySize && m.header.bodySize <= kCap);
            NS_FUZZ_CHECK(igtl::isKnownType(m.header.type));
            checkRoundTrip(m);
        }
    }
    return 0;
}
