#include "hardware/can/candump_log.hpp"

#include "core/config/short_text.hpp"
#include "hardware/can/can_error.hpp"

#include <fstream>
#include <istream>

namespace ns::can {
namespace {

/// Largest timestamp a trace line may carry, in seconds: its nanoseconds still fit an int64.
constexpr std::int64_t kMaxTraceSeconds = 9'223'372'035;

constexpr char kHex[] = "0123456789ABCDEF";

/// Appends to a bounded buffer; `ok` turns false (and stays) once it would overflow.
struct Out {
    char* buf;
    std::size_t cap;
    std::size_t n = 0;
    bool ok = true;
    void put(char c)
    {
        if (n < cap)
            buf[n++] = c;
        else
            ok = false;
    }
    void put(std::string_view s)
    {
        for (char c : s)
            put(c);
    }
    void hex(std::uint32_t v, int digits)
    {
        for (int i = digits - 1; i >= 0; --i)
            put(kHex[(v >> (4 * i)) & 0xF]);
    }
    void decimal(std::uint64_t v, int minDigits)
    {
        char tmp[24];
        int k = 0;
        do {
            tmp[k++] = static_cast<char>('0' + v % 10);
            v /= 10;
        } while (v);
        while (k < minDigits)
            tmp[k++] = '0';
        while (k)
            put(tmp[--k]);
    }
};

int hexValue(char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    return -1;
}

std::string quoted(std::string_view s)
{
    // A short escaped excerpt: a trace line may be megabytes long or carry escape sequences.
    // Appended piece by piece: GCC 12 at -O3 warns (-Wrestrict, a false positive) on "'" + s + "'".
    std::string q;
    q.push_back('\'');
    q.append(shortText(s, 60));
    q.push_back('\'');
    return q;
}

bool isSpace(char c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\n';
}

} // namespace

std::size_t formatCandumpFrame(const CanFrame& f, char* buf, std::size_t cap)
{
    if (f.fd ? (!isValidFdLength(f.len) || f.rtr || f.error) : f.len > 8) return 0;
    Out o{buf, cap};
    if (f.error) {
        o.hex((f.id & 0x1FFFFFFFu) | err::kErrorFlag, 8);
    } else if (f.extended) {
        o.hex(f.id & 0x1FFFFFFFu, 8);
    } else {
        o.hex(f.id & 0x7FFu, 3);
    }
    o.put('#');
    if (f.rtr && !f.error) {
        o.put('R');
        if (f.len) o.put(kHex[f.len]);
    } else {
        if (f.fd) {
            o.put('#');
            o.put(kHex[f.brs ? 1 : 0]);
        }
        for (unsigned i = 0; i < f.len; ++i)
            o.hex(f.data[i], 2);
    }
    return o.ok ? o.n : 0;
}

std::size_t formatCandumpLine(const CanFrame& frame, std::string_view interface, std::int64_t wallTimeNs,
                              TraceDirection direction, char* buf, std::size_t cap)
{
    Out o{buf, cap};
    const std::uint64_t ns = wallTimeNs > 0 ? static_cast<std::uint64_t>(wallTimeNs) : 0;
    o.put('(');
    o.decimal(ns / 1000000000ULL, 10);
    o.put('.');
    o.decimal((ns % 1000000000ULL) / 1000ULL, 6);
    o.put(") ");
    o.put(interface.empty() ? std::string_view("can") : interface);
    o.put(' ');
    if (!o.ok) return 0;
    const std::size_t len = formatCandumpFrame(frame, buf + o.n, cap - o.n);
    if (len == 0) return 0;
    o.n += len;
    if (direction == TraceDirection::Tx) o.put(" T");
    if (direction == TraceDirection::Rx) o.put(" R");
    o.put('\n');
    return o.ok ? o.n : 0;
}

std::string toCandumpLine(const CanFrame& frame, std::string_view interface, std::int64_t wallTimeNs,
                          TraceDirection direction)
{
    std::string s(kMaxCandumpLine + interface.size(), '\0');
    const std::size_t n = formatCandumpLine(frame, interface, wallTimeNs, direction, s.data(), s.size());
    s.resize(n);
    return s;
}

namespace {

/// The identifier before the '#': 3 hex digits (standard), 8 (extended or an error frame).
Status parseIdentifier(std::string_view idText, CanFrame& f)
{
    if (idText.size() != 3 && idText.size() != 8) {
        return Error{{},
                     "identifier " + quoted(idText) + " must have 3 hex digits (standard) or 8 (extended), found " +
                         std::to_string(idText.size())};
    }
    std::uint32_t id = 0;
    for (char c : idText) {
        const int v = hexValue(c);
        if (v < 0) return Error{{}, "identifier " + quoted(idText) + " is not hexadecimal"};
        id = (id << 4) | static_cast<std::uint32_t>(v);
    }
    if (idText.size() == 3) {
        if (id > 0x7FF) return Error{{}, "standard identifier " + quoted(idText) + " exceeds 7FF"};
        f.id = id;
    } else if (id & err::kErrorFlag) {
        if (id & 0xC0000000u)
            return Error{{}, "error frame identifier " + quoted(idText) + " has bits above the error flag"};
        f.error = true;
        f.id = id & 0x1FFFFFFFu;
    } else {
        if (id > 0x1FFFFFFFu) return Error{{}, "extended identifier " + quoted(idText) + " exceeds 29 bits (1FFFFFFF)"};
        f.extended = true;
        f.id = id;
    }
    return {};
}

/// "R" or "R<dlc>" after the '#' of frame `t`.
Status parseRemoteRequest(std::string_view t, std::string_view rest, CanFrame& f)
{
    if (f.error) return Error{{}, "an error frame cannot be a remote request"};
    f.rtr = true;
    if (rest.size() > 2) return Error{{}, "remote request " + quoted(t) + ": at most one DLC digit after 'R'"};
    if (rest.size() == 2) {
        const int v = hexValue(rest[1]);
        if (v < 0 || v > 8)
            return Error{{}, "remote request " + quoted(t) + ": DLC " + quoted(rest.substr(1)) + " is not 0..8"};
        f.len = static_cast<std::uint8_t>(v);
    }
    return {};
}

/// The data bytes: pairs of hex digits, '.' separators allowed (candump's long format).
Status parseData(std::string_view rest, CanFrame& f)
{
    const std::size_t maxLen = f.fd ? 64 : 8;
    std::size_t len = 0;
    for (std::size_t i = 0; i < rest.size();) {
        if (rest[i] == '.') {
            ++i;
            continue;
        }
        if (i + 1 >= rest.size() || rest[i + 1] == '.')
            return Error{{}, "odd number of hex digits in the data " + quoted(rest)};
        const int hi = hexValue(rest[i]), lo = hexValue(rest[i + 1]);
        if (hi < 0 || lo < 0) {
            const char bad = hi < 0 ? rest[i] : rest[i + 1];
            return Error{{}, quoted(std::string_view(&bad, 1)) + " is not a hex digit in the data " + quoted(rest)};
        }
        if (len == maxLen) {
            return Error{{},
                         f.fd ? "more than 64 data bytes in a CAN FD frame"
                              : "more than 8 data bytes in a classic frame (CAN FD frames are written ID##F...)"};
        }
        f.data[len++] = static_cast<std::uint8_t>(hi << 4 | lo);
        i += 2;
    }
    if (f.fd && !isValidFdLength(static_cast<unsigned>(len))) {
        return Error{
            {}, std::to_string(len) + " data bytes is not a valid CAN FD length (0..8, 12, 16, 20, 24, 32, 48, 64)"};
    }
    f.len = static_cast<std::uint8_t>(len);
    return {};
}

} // namespace

Status parseCandumpFrame(std::string_view t, CanFrame& f)
{
    f = CanFrame{};
    const std::size_t hash = t.find('#');
    if (hash == std::string_view::npos)
        return Error{{}, "frame " + quoted(t) + " has no '#' between identifier and data"};
    if (Status id = parseIdentifier(t.substr(0, hash), f); !id.ok()) return id;
    std::string_view rest = t.substr(hash + 1);
    if (!rest.empty() && (rest[0] == 'R' || rest[0] == 'r')) return parseRemoteRequest(t, rest, f);
    if (!rest.empty() && rest[0] == '#') {
        if (f.error) return Error{{}, "an error frame cannot be a CAN FD frame"};
        f.fd = true;
        if (rest.size() < 2 || hexValue(rest[1]) < 0)
            return Error{{}, "CAN FD frame " + quoted(t) + ": expected one hex flags digit after '##'"};
        const int flags = hexValue(rest[1]);
        f.brs = flags & 0x1;
        rest = rest.substr(2);
    }
    return parseData(rest, f);
}

Status parseCandumpLine(std::string_view line, TraceRecord& r)
{
    r = TraceRecord{};
    std::size_t i = 0;
    auto skipSpace = [&] {
        while (i < line.size() && isSpace(line[i]))
            ++i;
    };
    auto token = [&]() {
        const std::size_t start = i;
        while (i < line.size() && !isSpace(line[i]))
            ++i;
        return line.substr(start, i - start);
    };
    skipSpace();
    if (i >= line.size() || line[i] != '(') return Error{{}, "expected '(' and a timestamp at the start of the line"};
    const std::size_t close = line.find(')', i);
    if (close == std::string_view::npos) return Error{{}, "timestamp has no closing ')'"};
    const std::string_view stamp = line.substr(i + 1, close - i - 1);
    const std::size_t dot = stamp.find('.');
    const std::string_view secText = stamp.substr(0, dot);
    const std::string_view fracText = dot == std::string_view::npos ? std::string_view() : stamp.substr(dot + 1);
    auto allDigits = [](std::string_view s) {
        for (char c : s)
            if (c < '0' || c > '9') return false;
        return !s.empty();
    };
    if (dot == std::string_view::npos || !allDigits(secText) || !allDigits(fracText) || secText.size() > 12 ||
        fracText.size() > 9) {
        return Error{{}, "timestamp " + quoted(stamp) + " is not seconds.microseconds"};
    }
    std::int64_t sec = 0, frac = 0;
    for (char c : secText)
        sec = sec * 10 + (c - '0');
    for (char c : fracText)
        frac = frac * 10 + (c - '0');
    for (std::size_t k = fracText.size(); k < 9; ++k)
        frac *= 10;
    // Nanoseconds since the epoch in an int64 reach 9223372036 s (year 2262); 12 digits overflowed.
    if (sec > kMaxTraceSeconds) {
        return Error{{},
                     "timestamp " + quoted(stamp) + " is beyond " + std::to_string(kMaxTraceSeconds) +
                         " s (the year 2262: no 64-bit nanosecond clock reaches it)"};
    }
    i = close + 1;
    skipSpace();
    const std::string_view iface = token();
    if (iface.empty()) return Error{{}, "missing interface name after the timestamp"};
    skipSpace();
    const std::string_view frameText = token();
    if (frameText.empty()) return Error{{}, "missing frame after the interface name " + quoted(iface)};
    if (Status parsed = parseCandumpFrame(frameText, r.frame); !parsed.ok()) return parsed;
    skipSpace();
    const std::string_view dir = token();
    if (dir == "T")
        r.direction = TraceDirection::Tx;
    else if (dir == "R")
        r.direction = TraceDirection::Rx;
    else if (!dir.empty())
        return Error{{}, "unexpected text after the frame: " + quoted(dir) + " (only T or R may follow)"};
    skipSpace();
    if (i < line.size()) return Error{{}, "unexpected text after the frame: " + quoted(line.substr(i))};
    r.frame.timestampNs = sec * 1000000000LL + frac;
    r.interface = std::string(iface);
    return {};
}

Result<bool> CandumpReader::next(TraceRecord& record)
{
    while (std::getline(in_, buffer_)) {
        ++line_;
        std::size_t k = 0;
        while (k < buffer_.size() && isSpace(buffer_[k]))
            ++k;
        if (k == buffer_.size() || buffer_[k] == '#') continue;
        if (const Status parsed = parseCandumpLine(buffer_, record); !parsed.ok())
            return Error{"line " + std::to_string(line_), parsed.error().message()};
        return true;
    }
    return false;
}

Result<std::vector<TraceRecord>> readCandumpFile(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in) return Error{path, "cannot open the trace"};
    CandumpReader reader(in);
    std::vector<TraceRecord> out;
    TraceRecord r;
    for (;;) {
        const Result<bool> more = reader.next(r);
        if (!more) return Error{path + ": " + more.error().what, more.error().why};
        if (!*more) return out;
        out.push_back(r);
    }
}

} // namespace ns::can
