#pragma once
// A CAN or CAN FD frame as the rest of the console sees it, independent of the transport.
#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>

namespace ns::can {

struct CanFrame {
    std::uint32_t id = 0;        ///< 11- or 29-bit identifier (no flag bits), or the error class mask with error
    std::uint8_t len = 0;        ///< payload bytes: 0..8 classic, 0..64 FD (valid FD sizes only)
    bool extended = false;       ///< 29-bit identifier
    bool rtr = false;            ///< remote request (classic only)
    bool fd = false;             ///< CAN FD frame
    bool brs = false;            ///< FD bit-rate switch
    bool error = false;          ///< error frame (SocketCAN CAN_ERR_FLAG): id holds the CAN_ERR_* class bits
    std::int64_t timestampNs = 0; ///< receive (or send) time, CLOCK_MONOTONIC or the log's wall time
    std::array<std::uint8_t, 64> data{};

    static CanFrame make(std::uint32_t id, std::initializer_list<std::uint8_t> bytes)
    {
        CanFrame f;
        f.id = id;
        f.len = static_cast<std::uint8_t>(std::min<std::size_t>(bytes.size(), 64));
        std::copy_n(bytes.begin(), f.len, f.data.begin());
        if (f.len > 8) f.fd = true;
        return f;
    }
};

/// Valid CAN FD payload sizes: 0..8, 12, 16, 20, 24, 32, 48, 64.
constexpr bool isValidFdLength(unsigned len)
{
    return len <= 8 || len == 12 || len == 16 || len == 20 || len == 24 || len == 32 || len == 48 || len == 64;
}

/// Smallest valid FD length >= len (DLC rounding).
constexpr std::uint8_t fdPaddedLength(unsigned len)
{
    constexpr std::uint8_t sizes[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
    for (auto s : sizes)
        if (s >= len) return s;
    return 64;
}

inline bool operator==(const CanFrame& a, const CanFrame& b)
{
    return a.id == b.id && a.len == b.len && a.extended == b.extended && a.rtr == b.rtr && a.fd == b.fd &&
           a.brs == b.brs && a.error == b.error && std::memcmp(a.data.data(), b.data.data(), a.len) == 0;
}

} // namespace ns::can
