#pragma once
// The compact, versioned layout of a block of ControlSamples as stored in one row of the
// session database (table sample_blocks, column data). Documented in core/session/README.md.
//
// Each channel (one scalar field of ControlSample, in the fixed order of sampleChannels()) is
// quantised to an integer with its channel's quantum (well below the sensor resolution, so the
// round trip is exact to quantum/2), predicted from the previous one or two samples of the block
// (whichever order costs fewest bytes for this block), zig-zag LEB128 coded, channel after channel;
// the payload is then deflated (zlib, RFC 1950, with its Adler-32 check).
//
//   blob    := magic "NSB" (3 bytes) | u8 codecVersion (=1) | u32 LE payloadBytes | zlib(payload)
//   payload := u16 LE sampleCount | u8 channelCount | u8 reserved (0) | channel[channelCount]
//   channel := u8 predictor (0 value, 1 first difference, 2 second difference) | varint[sampleCount]
//   varint  := zig-zag signed LEB128 of the residual (two's complement wrap-around, 64-bit)
// Non-finite values are stored as the integer INT64_MIN and come back as NaN; values beyond the
// integer range saturate.
#include "core/session/session_types.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace ns {

constexpr std::uint8_t kSampleCodecVersion = 1;

/// What a channel measures: decides its SI unit and the unit used at the edges (CSV: deg, mm, us).
enum class ChannelKind : std::uint8_t { Time, Angle, Length, Force, Torque, Duration, Residual, Integer };

struct SampleChannel {
    const char* name; ///< snake_case, without unit, e.g. "master_joint1"
    ChannelKind kind;
    double quantum; ///< SI units per stored integer step (1 for integers)
    double (*get)(const ControlSample&);
    void (*set)(ControlSample&, double);
};

/// The channels of format 1, in storage order (every field of ControlSample exactly once).
std::span<const SampleChannel> sampleChannels();

/// SI unit symbol of a kind ("s", "rad", "m", "N", "N m", "", ...).
const char* siUnit(ChannelKind kind);

/// The value a channel gives back after the round trip (quantised; NaN for non-finite).
double storedValue(const SampleChannel& channel, double value);
/// A sample time as stored (the time channel's quantum): block time ranges use it too.
double storedTime(double time);

/// Encodes samples (1..65535) into blob (replaced). Not for the real-time thread (allocates).
void encodeSampleBlock(std::span<const ControlSample> samples, std::vector<std::uint8_t>& blob, int zlibLevel = 6);

/// Decodes a blob appended to out. Returns false with a reason on any damage or unknown version.
bool decodeSampleBlock(std::span<const std::uint8_t> blob, std::vector<ControlSample>& out, std::string& error);

} // namespace ns
