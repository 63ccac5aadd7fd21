#pragma once
// OpenIGTLink (protocol version 2 message bodies; header version 1 and 2) without the library:
// the encoders of what the console sends (TRANSFORM, POINT, STATUS, STRING, SENSOR), the decoders
// of what a peer may send (TRANSFORM, POINT, STATUS, STRING, SENSOR) and the CRC-64 (ECMA-182).
// SI inside (metres, seconds); millimetres on the wire, as every OpenIGTLink peer expects. Not for
// the real-time path: encoders append to a std::vector, decoders return ns::Result.
#include "core/text/result.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace ns::igtl {

inline constexpr std::size_t kHeaderSize = 58;         ///< the fixed header of every message
inline constexpr std::size_t kExtendedHeaderSize = 12; ///< header version 2's extended header (minimum)
inline constexpr std::size_t kTypeSize = 12;           ///< TYPE field, NUL-padded
inline constexpr std::size_t kDeviceSize = 20;         ///< DEVICE_NAME field, NUL-padded
inline constexpr std::size_t kTransformSize = 48;      ///< 12 float32
inline constexpr std::size_t kPointElementSize = 136;  ///< name 64, group 32, rgba 4, xyz 12, radius 4, owner 20
inline constexpr std::size_t kStatusFixedSize = 30;    ///< code 2, subcode 8, error name 20 (then the text)

/// CRC-64 ECMA-182 (polynomial 0x42F0E1EBA9EA3693, initial value 0, not reflected), the
/// OpenIGTLink header's CRC of the body.
std::uint64_t crc64(std::span<const std::uint8_t> bytes, std::uint64_t crc = 0);

/// Seconds (any epoch) as the header's 32.32 fixed-point TIME_STAMP and back.
std::uint64_t timestampFromSeconds(double seconds);
double secondsFromTimestamp(std::uint64_t stamp);

/// A rigid transform: rotation row-major, translation in metres.
struct Transform {
    std::array<double, 9> rotation{1, 0, 0, 0, 1, 0, 0, 0, 1};
    std::array<double, 3> translationM{0, 0, 0};
};

/// One POINT element; position and radius in metres.
struct PointElement {
    std::string name;  ///< at most 64 bytes on the wire
    std::string group; ///< at most 32 bytes
    std::array<std::uint8_t, 4> rgba{255, 255, 255, 255};
    std::array<double, 3> positionM{0, 0, 0};
    double radiusM = 0;
    std::string owner; ///< at most 20 bytes
};

/// STATUS codes of the protocol (the ones used here; any uint16 decodes).
enum StatusCode : std::uint16_t {
    kStatusInvalid = 0,
    kStatusOk = 1,
    kStatusUnknownError = 2,
    kStatusPanic = 3,
    kStatusNotFound = 4,
    kStatusAccessDenied = 5,
    kStatusBusy = 6,
    kStatusOverflow = 8,
    kStatusConfigError = 10,
    kStatusUnknownInstruction = 12,
    kStatusNotReady = 13,
    kStatusManualMode = 14,
    kStatusDisabled = 15,
    kStatusHardwareFailure = 18,
};

struct StatusMessage {
    std::uint16_t code = kStatusOk;
    std::int64_t subcode = 0;
    std::string errorName; ///< at most 20 bytes on the wire
    std::string message;   ///< NUL-terminated on the wire
};

struct StringMessage {
    std::uint16_t encoding = 3; ///< IANA MIBenum: 3 US-ASCII, 106 UTF-8
    std::string text;           ///< at most 65535 bytes
};

/// The SENSOR message's 64-bit unit (igtl_unit.h): an SI prefix and up to six SI units with
/// exponents in [-7, 7].
struct SensorUnit {
    std::uint8_t prefix = 0; ///< 0 none, 0xB milli, ...
    std::array<std::uint8_t, 6> unit{};
    std::array<std::int8_t, 6> exponent{};
    std::uint64_t pack() const;
    static SensorUnit unpack(std::uint64_t packed);
};
inline constexpr std::uint8_t kUnitPrefixMilli = 0xB;
inline constexpr std::uint8_t kUnitMetre = 0x01;
inline constexpr std::uint8_t kUnitNewton = 0x0B;
SensorUnit newtons();
SensorUnit millimetres();

struct SensorMessage {
    std::uint8_t status = 0;
    std::uint64_t unit = 0;     ///< SensorUnit::pack()
    std::vector<double> values; ///< at most 255
};

/// The header fields of a received or encoded message.
struct Header {
    std::uint16_t version = 1;
    std::string type;   ///< "TRANSFORM", ...
    std::string device; ///< "NeedleTipToRobot", ...
    std::uint64_t timestamp = 0;
    std::uint64_t bodySize = 0;
    std::uint64_t crc = 0;
};

/// A whole received message: its header and its content (the body without header version 2's
/// extended header and metadata, which are parsed apart).
struct Message {
    Header header;
    std::uint32_t messageId = 0; ///< header version 2 only
    std::vector<std::pair<std::string, std::string>> metadata;
    std::vector<std::uint8_t> content;
};

/// Header version 1 unless told otherwise; version 2 adds the 12-byte extended header and the
/// metadata (what 3D Slicer sends).
struct EncodeOptions {
    std::uint16_t headerVersion = 1;
    std::uint32_t messageId = 0;
    std::vector<std::pair<std::string, std::string>> metadata;
};

/// Appends one whole message (header + body, CRC computed) to `out`. `type` at most 12 and
/// `device` at most 20 bytes (longer is cut).
void encodeMessage(std::vector<std::uint8_t>& out, std::string_view type, std::string_view device, double timeS,
                   std::span<const std::uint8_t> content, const EncodeOptions& options = {});

void encodeTransform(std::vector<std::uint8_t>& out, std::string_view device, double timeS, const Transform& t);
void encodePoints(std::vector<std::uint8_t>& out, std::string_view device, double timeS,
                  std::span<const PointElement> points);
void encodeStatus(std::vector<std::uint8_t>& out, std::string_view device, double timeS, const StatusMessage& s);
void encodeString(std::vector<std::uint8_t>& out, std::string_view device, double timeS, std::string_view text);
void encodeSensor(std::vector<std::uint8_t>& out, std::string_view device, double timeS, std::span<const double> values,
                  const SensorUnit& unit);

/// Decoders of a message's content; each refuses the wrong type, the wrong size and values
/// that are not finite, naming the message ("TRANSFORM 'TargetToRobot'") and why.
Result<Transform> decodeTransform(const Message& m);
Result<std::vector<PointElement>> decodePoints(const Message& m);
Result<StatusMessage> decodeStatus(const Message& m);
Result<StringMessage> decodeString(const Message& m);
Result<SensorMessage> decodeSensor(const Message& m);

/// The largest deviation of R^T R from the identity and |det R - 1| (0 for a rotation).
double rotationError(const Transform& t);

} // namespace ns::igtl
