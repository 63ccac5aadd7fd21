#include "hardware/can/trace_replay.hpp"

#include "hardware/can/can_clock.hpp"

#include <cerrno>
#include <ctime>

namespace ns::can {
namespace {

void sleepUntilMonotonic(std::int64_t ns)
{
    timespec ts{static_cast<time_t>(ns / 1000000000LL), static_cast<long>(ns % 1000000000LL)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
}

} // namespace

ReplayResult replayTrace(std::span<const TraceRecord> records, CanTransport& out, const ReplayOptions& options)
{
    ReplayResult r;
    const std::int64_t start = monotonicNs();
    const double speed = options.speed > 0 ? options.speed : 1.0;
    bool haveFirst = false;
    std::int64_t firstStamp = 0;
    for (const auto& rec : records) {
        if ((options.only != TraceDirection::Unknown && rec.direction != options.only) ||
            (!options.interface.empty() && rec.interface != options.interface) ||
            (rec.frame.error && !options.includeErrorFrames)) {
            ++r.skipped;
            continue;
        }
        if (options.originalTiming) {
            if (!haveFirst) {
                haveFirst = true;
                firstStamp = rec.frame.timestampNs;
            }
            const double offset = static_cast<double>(rec.frame.timestampNs - firstStamp) / speed;
            if (offset > 0) sleepUntilMonotonic(start + static_cast<std::int64_t>(offset));
        }
        CanFrame f = rec.frame;
        f.timestampNs = 0;
        SendResult s = out.send(f);
        const std::int64_t giveUp = monotonicNs() + static_cast<std::int64_t>(options.retryFor.count()) * 1000000LL;
        while (s == SendResult::WouldBlock && monotonicNs() < giveUp) {
            sleepUntilMonotonic(monotonicNs() + 100000); // 0.1 ms
            s = out.send(f);
        }
        if (s == SendResult::Ok)
            ++r.sent;
        else
            ++r.failed;
    }
    r.elapsedS = static_cast<double>(monotonicNs() - start) * 1e-9;
    return r;
}

} // namespace ns::can
