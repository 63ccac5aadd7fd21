#include "hardware/igtl/igtl_framer.hpp"

#include "hardware/igtl/igtl_wire.hpp"

#include <algorithm>
#include <array>
#include <cstdio>

namespace ns::igtl {

namespace {

constexpr std::array<std::string_view, 5> kKnownTypes{"TRANSFORM", "POINT", "STATUS", "STRING", "SENSOR"};

std::string hex(std::uint64_t v)
{
    char buf[24];
    std::snprintf(buf, sizeof buf, "0x%016llx", static_cast<unsigned long long>(v));
    return buf;
}

/// A TYPE field is printable ASCII up to its first NUL and not empty: anything else is not an
/// OpenIGTLink stream (or has lost its framing).
bool plausibleType(std::span<const std::uint8_t> field)
{
    if (field.empty() || field[0] == 0) return false;
    for (std::uint8_t c : field) {
        if (c == 0) return true;
        if (c < 0x20 || c > 0x7E) return false;
    }
    return true;
}

} // namespace

bool isKnownType(std::string_view type)
{
    return std::find(kKnownTypes.begin(), kKnownTypes.end(), type) != kKnownTypes.end();
}

StreamFramer::StreamFramer(FramerLimits limits) : limits_(limits) {}

void StreamFramer::feed(std::span<const std::uint8_t> bytes)
{
    if (closed_) return;
    if (start_ > 0 && start_ * 2 >= buffer_.size()) {
        buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(start_));
        start_ = 0;
    }
    buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
    stats_.bytes += bytes.size();
}

FrameStatus StreamFramer::close(std::string why)
{
    closed_ = true;
    reason_ = std::move(why);
    buffer_.clear();
    buffer_.shrink_to_fit();
    start_ = 0;
    return FrameStatus::Closed;
}

FrameStatus StreamFramer::skip(std::string why)
{
    reason_ = std::move(why);
    return FrameStatus::Skipped;
}

bool StreamFramer::parseHeader(Header& h)
{
    const std::span<const std::uint8_t> raw(buffer_.data() + start_, kHeaderSize);
    WireReader r(raw);
    h.version = r.u16();
    const auto typeField = raw.subspan(2, kTypeSize);
    h.type = r.fixedText(kTypeSize);
    h.device = r.fixedText(kDeviceSize);
    h.timestamp = r.u64();
    h.bodySize = r.u64();
    h.crc = r.u64();
    if (h.version != 1 && h.version != 2) {
        close("header version " + std::to_string(h.version) + " is not 1 or 2 (not an OpenIGTLink stream?)");
        return false;
    }
    if (!plausibleType(typeField)) {
        close("the TYPE field is not printable ASCII (not an OpenIGTLink stream?)");
        return false;
    }
    if (h.bodySize > limits_.maxBodySize) {
        close(h.type + " '" + h.device + "' announces a body of " + std::to_string(h.bodySize) +
              " bytes, over the cap of " + std::to_string(limits_.maxBodySize));
        return false;
    }
    return true;
}

FrameStatus StreamFramer::next(Message& out)
{
    if (closed_) return FrameStatus::Closed;
    if (buffered() < kHeaderSize) return FrameStatus::NeedMore;
    Header h;
    if (!parseHeader(h)) return FrameStatus::Closed;
    const auto bodySize = static_cast<std::size_t>(h.bodySize); // <= the cap
    if (buffered() < kHeaderSize + bodySize) return FrameStatus::NeedMore;
    const std::span<const std::uint8_t> body(buffer_.data() + start_ + kHeaderSize, bodySize);
    start_ += kHeaderSize + bodySize;
    out.header = std::move(h);
    return finish(out, body);
}

FrameStatus StreamFramer::finish(Message& out, std::span<const std::uint8_t> body)
{
    const Header& h = out.header;
    const std::string name = h.type + " '" + h.device + "'";
    const std::uint64_t crc = crc64(body);
    if (crc != h.crc) {
        ++stats_.crcErrors;
        return skip(name + ": CRC-64 mismatch (header " + hex(h.crc) + ", body " + hex(crc) + "), skipped");
    }
    if (!isKnownType(h.type)) {
        ++stats_.unknownTypes;
        return skip("unknown message type " + name + " (" + std::to_string(body.size()) + " bytes) skipped");
    }
    out.messageId = 0;
    out.metadata.clear();
    if (h.version == 2) {
        if (Status s = splitExtendedBody(body, limits_.maxMetadataEntries, out); !s) {
            ++stats_.badExtendedHeaders;
            return skip(name + ": " + s.error().message() + ", skipped");
        }
    } else {
        out.content.assign(body.begin(), body.end());
    }
    ++stats_.messages;
    return FrameStatus::Message;
}

Status splitExtendedBody(std::span<const std::uint8_t> body, std::size_t maxEntries, Message& m)
{
    if (body.size() < kExtendedHeaderSize)
        return Error{"extended header", "body of " + std::to_string(body.size()) + " bytes is under 12"};
    WireReader r(body);
    const std::uint64_t extSize = r.u16();
    const std::uint64_t metaHeaderSize = r.u16();
    const std::uint64_t metaDataSize = r.u32();
    m.messageId = r.u32();
    if (extSize < kExtendedHeaderSize || extSize > body.size())
        return Error{"extended header", "size " + std::to_string(extSize) + " is outside [12, body size " +
                                            std::to_string(body.size()) + "]"};
    if (extSize + metaHeaderSize + metaDataSize > body.size())
        return Error{"metadata", "header " + std::to_string(metaHeaderSize) + " + data " +
                                     std::to_string(metaDataSize) + " bytes do not fit in the body"};
    const std::size_t contentEnd = body.size() - static_cast<std::size_t>(metaHeaderSize + metaDataSize);
    if (metaHeaderSize > 0) {
        WireReader meta(body.subspan(contentEnd));
        const std::uint16_t count = meta.u16();
        if (metaHeaderSize != 2u + 8u * count)
            return Error{"metadata", "header of " + std::to_string(metaHeaderSize) + " bytes for " +
                                         std::to_string(count) + " entries"};
        if (count > maxEntries)
            return Error{"metadata", std::to_string(count) + " entries, over " + std::to_string(maxEntries)};
        std::vector<std::pair<std::uint16_t, std::uint32_t>> sizes(count);
        std::uint64_t total = 0;
        for (auto& [key, value] : sizes) {
            key = meta.u16();
            meta.u16(); // value encoding (MIBenum): kept as bytes
            value = meta.u32();
            total += key + static_cast<std::uint64_t>(value);
        }
        if (total != metaDataSize)
            return Error{"metadata", "entries hold " + std::to_string(total) + " bytes, the header says " +
                                         std::to_string(metaDataSize)};
        const char* p = reinterpret_cast<const char*>(body.data() + contentEnd + metaHeaderSize);
        for (const auto& [key, value] : sizes) {
            m.metadata.emplace_back(std::string(p, key), std::string(p + key, value));
            p += key + static_cast<std::size_t>(value);
        }
    } else if (metaDataSize != 0) {
        return Error{"metadata", std::to_string(metaDataSize) + " bytes of data without a metadata header"};
    }
    m.content.assign(body.begin() + static_cast<std::ptrdiff_t>(extSize),
                     body.begin() + static_cast<std::ptrdiff_t>(contentEnd));
    return {};
}

} // namespace ns::igtl
