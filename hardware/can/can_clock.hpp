#pragma once
// The clocks CAN frames are stamped with: CLOCK_MONOTONIC inside the console, wall time
// (CLOCK_REALTIME) in traces and in the kernel's socket timestamps.
#include <cstdint>
#include <ctime>

namespace ns::can {

inline std::int64_t clockNs(clockid_t clock)
{
    timespec ts{};
    clock_gettime(clock, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

inline std::int64_t monotonicNs()
{
    return clockNs(CLOCK_MONOTONIC);
}
inline std::int64_t realtimeNs()
{
    return clockNs(CLOCK_REALTIME);
}

/// Wall time minus monotonic time now: add it to a monotonic stamp to get wall time.
inline std::int64_t wallMinusMonotonicNs()
{
    const std::int64_t m0 = monotonicNs();
    const std::int64_t r = realtimeNs();
    const std::int64_t m1 = monotonicNs();
    return r - (m0 + (m1 - m0) / 2);
}

/// Converts the kernel's wall-clock receive stamps of one socket to CLOCK_MONOTONIC. The offset
/// between the clocks is sampled once a second (sampling it per frame adds tens of ns of jitter),
/// and the result never decreases and never lies in the future. No allocation, no syscall but
/// the clock reads.
class ReceiveStampConverter {
public:
    /// wallNs 0 (no kernel stamp): now.
    std::int64_t toMonotonic(std::int64_t wallNs)
    {
        const std::int64_t now = monotonicNs();
        if (sampledAtNs_ == 0 || now - sampledAtNs_ > 1000000000LL) {
            offsetNs_ = wallMinusMonotonicNs();
            sampledAtNs_ = now;
        }
        std::int64_t m = wallNs ? wallNs - offsetNs_ : now;
        if (m > now) m = now;
        if (m < lastNs_) m = lastNs_;
        lastNs_ = m;
        return m;
    }

private:
    std::int64_t offsetNs_ = 0;
    std::int64_t sampledAtNs_ = 0;
    std::int64_t lastNs_ = 0;
};

} // namespace ns::can
