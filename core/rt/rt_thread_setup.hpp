#pragma once
// The pieces every periodic real-time thread needs: the monotonic clock in ns, an absolute-time
// wait with an optional final spin, and the request for SCHED_FIFO / locked memory / a CPU that
// keeps going with one clear warning where the OS refuses (no root, no CAP_SYS_NICE, RLIMIT_MEMLOCK).
#include <array>
#include <cstdint>

namespace ns {

/// CLOCK_MONOTONIC in nanoseconds.
std::int64_t monotonicNowNs();
inline double nsToSeconds(std::int64_t ns)
{
    return static_cast<double>(ns) * 1e-9;
}
inline std::int64_t secondsToNs(double s)
{
    return static_cast<std::int64_t>(s * 1e9 + (s >= 0 ? 0.5 : -0.5));
}

/// Sleeps with clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME) until deadlineNs; with a spin
/// margin > 0 it sleeps until deadline - margin and then polls the clock until the deadline.
/// Returns immediately when the deadline has passed. EINTR is retried.
void sleepUntil(std::int64_t deadlineNs, std::int64_t spinMarginNs);

struct RtRequest {
    bool schedFifo = true;
    int fifoPriority = 80; ///< 1..99
    bool lockMemory = true;
    int cpu = -1; ///< pin the calling thread to this CPU when >= 0
};

/// What the OS granted. warning is empty when everything requested was granted; otherwise it is
/// ONE human-readable line naming each refusal and its consequence, for the caller to print.
struct RtSetupStatus {
    bool schedFifoRequested = false;
    bool schedFifoGranted = false;
    int fifoPriority = 0;
    bool lockMemoryRequested = false;
    bool memoryLocked = false;
    bool cpuRequested = false;
    bool cpuPinned = false;
    std::array<char, 320> warning{};

    bool ok() const { return warning[0] == '\0'; }
    const char* message() const { return warning.data(); }
};

/// Applies the request to the calling thread (SCHED_FIFO, affinity) and the process (mlockall
/// of current and future pages). Never fails: refusals are reported in the status.
RtSetupStatus applyRealTimeSettings(const RtRequest& request);

/// Touches `bytes` of the calling thread's stack so later cycles take no page faults on it.
void prefaultStack(std::size_t bytes);

/// True in an AddressSanitizer / ThreadSanitizer build, where mlockall would try to lock the
/// sanitizer's terabytes of shadow memory: memory locking is then skipped with a warning.
bool sanitizerBuild();

} // namespace ns
