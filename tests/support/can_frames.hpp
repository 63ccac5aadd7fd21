#pragma once
// Frames shared by the CAN tests: a deterministic mix of every kind, and a trace writer.
#include "hardware/can/can_error.hpp"
#include "hardware/can/candump_log.hpp"

#include <fstream>
#include <random>
#include <string>
#include <vector>

namespace ns::can::test {

constexpr std::int64_t kT = 1699999999123456000LL; // (1699999999.123456)

inline CanFrame fd(std::uint32_t id, std::vector<std::uint8_t> bytes, bool brs)
{
    CanFrame f;
    f.id = id;
    f.fd = true;
    f.brs = brs;
    f.len = static_cast<std::uint8_t>(bytes.size());
    std::copy(bytes.begin(), bytes.end(), f.data.begin());
    return f;
}

/// Frames cycling through six kinds (classic, extended, RTR, FD, extended FD, error), 250 µs apart.
inline std::vector<CanFrame> sampleFrames(unsigned seed, int count)
{
    std::mt19937 rng(seed);
    std::vector<CanFrame> out;
    const unsigned fdLengths[] = {0, 1, 5, 8, 12, 16, 20, 24, 32, 48, 64};
    for (int i = 0; i < count; ++i) {
        CanFrame f;
        const int kind = i % 6;
        f.extended = kind == 1 || kind == 4;
        f.id = rng() & (f.extended ? 0x1FFFFFFFu : 0x7FFu);
        if (kind == 2) {
            f.rtr = true;
            f.len = static_cast<std::uint8_t>(rng() % 9);
        } else if (kind == 3 || kind == 4) {
            f.fd = true;
            f.brs = rng() & 1;
            f.len = static_cast<std::uint8_t>(fdLengths[rng() % 11]);
        } else if (kind == 5) {
            f = makeErrorFrame(rng() % err::kAllClasses + 1); // at least one class bit
        } else {
            f.len = static_cast<std::uint8_t>(rng() % 9);
        }
        if (!f.rtr)
            for (unsigned k = 0; k < f.len; ++k)
                f.data[k] = static_cast<std::uint8_t>(rng());
        f.timestampNs = kT + i * 1000LL * 250; // 250 µs apart: microsecond-exact
        out.push_back(f);
    }
    return out;
}

/// Writes the frames as a candump log, alternating T and R.
inline std::string writeTrace(const std::string& path, const std::vector<CanFrame>& frames, const std::string& iface)
{
    std::ofstream out(path);
    for (std::size_t i = 0; i < frames.size(); ++i) {
        out << toCandumpLine(frames[i], iface, frames[i].timestampNs, i % 2 ? TraceDirection::Rx : TraceDirection::Tx);
    }
    return path;
}

} // namespace ns::can::test
