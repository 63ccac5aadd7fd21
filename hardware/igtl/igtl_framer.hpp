#pragma once
// The OpenIGTLink stream framer: bytes from a TCP stream in any split (one byte at a time, several
// messages in one read) in, whole messages out. Header version 1 and 2 (the extended header and
// the metadata parsed apart), the body's CRC-64 checked, the announced body size checked against a
// fixed cap before anything is allocated for it, unknown types skipped. Every refusal has a
// reason and is counted. Not for the real-time path (it allocates).
#include "hardware/igtl/igtl_codec.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace ns::igtl {

struct FramerLimits {
    std::uint64_t maxBodySize = 1u << 20; ///< bytes; a larger announced body closes the stream
    std::size_t maxMetadataEntries = 64;
};

/// What next() found.
enum class FrameStatus {
    NeedMore, ///< no whole message buffered yet
    Message,  ///< `out` holds a whole, checked message of a known type
    Skipped,  ///< a whole message was dropped (bad CRC, unknown type, bad extended header): reason()
    Closed,   ///< the stream cannot be framed any more (bad header, absurd size): reason(); stays closed
};

struct FramerStats {
    std::uint64_t messages = 0;
    std::uint64_t crcErrors = 0;
    std::uint64_t unknownTypes = 0;
    std::uint64_t badExtendedHeaders = 0;
    std::uint64_t bytes = 0;
};

/// The types next() delivers; any other is skipped and counted (OpenIGTLink's rule: a receiver
/// skips what it does not understand).
bool isKnownType(std::string_view type);

class StreamFramer {
public:
    explicit StreamFramer(FramerLimits limits = {});

    /// Buffers `bytes`. Call next() until NeedMore before feeding more: then at most one header
    /// plus one body (under the cap) plus what was fed last is ever held.
    void feed(std::span<const std::uint8_t> bytes);
    FrameStatus next(Message& out);

    bool closed() const { return closed_; }
    const std::string& reason() const { return reason_; } ///< of the last Skipped / Closed
    const FramerStats& stats() const { return stats_; }
    std::size_t buffered() const { return buffer_.size() - start_; }

private:
    FrameStatus close(std::string why);
    FrameStatus skip(std::string why);
    bool parseHeader(Header& h);
    FrameStatus finish(Message& out, std::span<const std::uint8_t> body);

    FramerLimits limits_;
    std::vector<std::uint8_t> buffer_;
    std::size_t start_ = 0;
    bool closed_ = false;
    std::string reason_;
    FramerStats stats_;
};

/// Parses header version 2's extended header and metadata out of `body` into `m` (content set to
/// the rest). An error says which field is wrong and why.
Status splitExtendedBody(std::span<const std::uint8_t> body, std::size_t maxEntries, Message& m);

} // namespace ns::igtl
