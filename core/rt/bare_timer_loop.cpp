#include "core/rt/bare_timer_loop.hpp"

#include <cmath>
#include <memory>
#include <stdexcept>
#include <thread>

namespace ns {

BareTimerLoopResult measureBareTimerLoop(double period, double duration, double spinMargin, const RtRequest& request)
{
    if (!(std::isfinite(period) && period > 0)) throw std::invalid_argument("measureBareTimerLoop: period must be > 0");
    if (!(std::isfinite(duration) && duration > 0))
        throw std::invalid_argument("measureBareTimerLoop: duration must be > 0");
    if (!(std::isfinite(spinMargin) && spinMargin >= 0 && spinMargin < period))
        throw std::invalid_argument("measureBareTimerLoop: spin margin must be in [0, period)");

    auto stats = std::make_unique<LoopStats>(); // large: keep it off the thread's stack
    BareTimerLoopResult result;
    const std::int64_t periodNs = secondsToNs(period);
    const std::int64_t spinNs = secondsToNs(spinMargin);
    const auto cycles = static_cast<std::uint64_t>(std::llround(duration / period));

    std::thread t([&] {
        result.setup = applyRealTimeSettings(request);
        prefaultStack(64 * 1024);
        std::int64_t deadline = monotonicNowNs() + periodNs;
        for (std::uint64_t i = 0; i < cycles; ++i) {
            sleepUntil(deadline, spinNs);
            const std::int64_t wake = monotonicNowNs();
            stats->recordCycle(CycleTiming{deadline, wake, wake, periodNs, -1});
            deadline += periodNs;
            if (wake - deadline >= periodNs) {
                const std::int64_t skip = (wake - deadline) / periodNs;
                deadline += skip * periodNs;
                stats->recordSkipped(static_cast<std::uint64_t>(skip));
            }
        }
    });
    t.join();
    result.stats = stats->summary();
    return result;
}

} // namespace ns
