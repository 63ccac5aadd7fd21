#pragma once
// Traces in candump's log format (`candump -l` / `-L`, read by canplayer, log2asc, log2long):
//
//   (1699999999.123456) can0 1A5#0F0000A0860100        classic, 3-hex-digit standard id
//   (1699999999.123456) can0 12345678#DEADBEEF         29-bit id: 8 hex digits
//   (1699999999.123456) can0 123#R                     remote request (123#R4: with DLC 4)
//   (1699999999.123456) can0 215##1112233445566        CAN FD: ## then the flags nibble
//                                                      (BRS = 1, ESI = 2), then the payload
//   (1699999999.123456) can0 20000040#0000000000000000 error frame: CAN_ERR_FLAG | classes
//
// An optional last token " T" / " R" marks frames this node sent / received (newer candump
// writes it with -x; canplayer, log2asc and log2long ignore it). Times are wall-clock seconds
// with microseconds.
#include "core/text/result.hpp"
#include "hardware/can/can_frame.hpp"

#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

namespace ns::can {

enum class TraceDirection : std::uint8_t { Unknown, Tx, Rx };

/// One line of a trace. frame.timestampNs holds the line's wall time (ns since the epoch).
struct TraceRecord {
    CanFrame frame;
    std::string interface;
    TraceDirection direction = TraceDirection::Unknown;
};

/// Longest line formatCandumpLine writes (64-byte FD frame, 15-character interface name).
constexpr std::size_t kMaxCandumpLine = 192;

/// Writes "(sec.usec) iface FRAME[ T|R]\n" into buf (no allocation, real-time safe) and returns
/// its length, or 0 when cap is too small or the frame is not representable (len > 8 classic,
/// invalid FD length). wallTimeNs is nanoseconds since the epoch (rounded down to microseconds).
std::size_t formatCandumpLine(const CanFrame& frame, std::string_view interface, std::int64_t wallTimeNs,
                              TraceDirection direction, char* buf, std::size_t cap);
/// The frame part alone ("1A5#0F00", "215##1AABB", ...); returns its length or 0.
std::size_t formatCandumpFrame(const CanFrame& frame, char* buf, std::size_t cap);
/// Convenience: the whole line as a string (with the trailing newline).
std::string toCandumpLine(const CanFrame& frame, std::string_view interface, std::int64_t wallTimeNs,
                          TraceDirection direction = TraceDirection::Unknown);

/// Parses the frame token ("123#0011", "123##1AABB", "123#R", "20000004#..."), or an Error saying
/// what is wrong ("identifier '12G' is not hexadecimal", ...). The out-parameters let a reader
/// reuse one record (its interface string) for every line.
Status parseCandumpFrame(std::string_view text, CanFrame& frame);
/// Parses one log line, or an Error saying what is wrong.
Status parseCandumpLine(std::string_view line, TraceRecord& record);

/// Reads a trace line by line; empty lines and lines starting with '#' are skipped.
class CandumpReader {
public:
    explicit CandumpReader(std::istream& in) : in_(in) {}
    /// true: the next record is in `record`; false: the end; an Error naming the line on
    /// malformed input (what "line 12", why the reason). The reader can go on after an error.
    Result<bool> next(TraceRecord& record);
    std::size_t lineNumber() const { return line_; }

private:
    std::istream& in_;
    std::size_t line_ = 0;
    std::string buffer_;
};

/// Whole file, or an Error naming the file (what "T.log: line 12" or "T.log") and why: a
/// malformed line, cannot open.
Result<std::vector<TraceRecord>> readCandumpFile(const std::string& path);

} // namespace ns::can
