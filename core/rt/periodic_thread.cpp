#include "core/rt/periodic_thread.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace ns {

PeriodicThread::PeriodicThread(CycleFunction cycle, PeriodicThreadOptions options)
    : cycle_(std::move(cycle)), options_(options)
{
    if (!cycle_) throw std::invalid_argument("PeriodicThread: no cycle function");
    if (!(std::isfinite(options_.rateHz) && options_.rateHz > 0 &&
          options_.rateHz <= PeriodicThreadOptions::kMaxRateHz)) {
        throw std::invalid_argument("PeriodicThread: rate " + std::to_string(options_.rateHz) +
                                    " Hz out of range (0, 4000]");
    }
    periodNs_ = secondsToNs(options_.period());
    if (!(std::isfinite(options_.spinMargin) && options_.spinMargin >= 0 && options_.spinMargin < options_.period())) {
        throw std::invalid_argument("PeriodicThread: spin margin " + std::to_string(options_.spinMargin * 1e6) +
                                    " us out of range [0, period)");
    }
    spinNs_ = secondsToNs(options_.spinMargin);
}

PeriodicThread::~PeriodicThread()
{
    requestStop();
    join();
}

RtSetupStatus PeriodicThread::start()
{
    if (thread_.joinable()) return setup_;
    stopRequested_.store(false, std::memory_order_relaxed);
    ready_.store(0, std::memory_order_relaxed);
    running_.store(true, std::memory_order_release);
    thread_ = std::thread([this] { run(); });
    ready_.wait(0, std::memory_order_acquire);
    return setup_;
}

void PeriodicThread::join()
{
    if (thread_.joinable()) thread_.join();
}

void PeriodicThread::publish()
{
    published_.write(stats_.summary());
}

void PeriodicThread::run()
{
    setup_ = options_.timeMode == LoopTimeMode::RealTime ? applyRealTimeSettings(options_.realTime) : RtSetupStatus{};
    prefaultStack(options_.stackPrefaultBytes);
    ready_.store(1, std::memory_order_release);
    ready_.notify_all();

    const bool simulated = options_.timeMode == LoopTimeMode::Simulated;
    const double period = options_.period();
    CycleInfo info;
    info.period = period;
    CycleResult result;
    std::int64_t deadline = monotonicNowNs() + periodNs_;
    std::uint32_t sincePublish = 0;

    for (std::uint64_t index = 0;; ++index) {
        if (stopRequested_.load(std::memory_order_relaxed)) break;
        if (options_.maxCycles && index >= options_.maxCycles) break;
        if (const std::uint64_t w = windowRequest_.load(std::memory_order_relaxed); w != stats_.windowEpoch())
            stats_.restartWindow(w);

        if (!simulated) sleepUntil(deadline, spinNs_);
        const std::int64_t wake = monotonicNowNs();
        if (simulated) deadline = wake;

        info.index = index;
        info.deadlineNs = deadline;
        info.wakeNs = wake;
        info.time = simulated ? static_cast<double>(index) * period : nsToSeconds(deadline);
        result = CycleResult{};
        cycle_(info, result);
        const std::int64_t end = monotonicNowNs();

        stats_.recordCycle(CycleTiming{deadline, wake, end, periodNs_, result.fkIterations});
        if (options_.statsPublishEvery && ++sincePublish >= options_.statsPublishEvery) {
            publish();
            sincePublish = 0;
        }
        if (result.stop) break;

        if (!simulated) {
            deadline += periodNs_;
            // More than a whole period late: skip the lost periods (keep the phase, no burst).
            const std::int64_t now = monotonicNowNs();
            if (now - deadline >= periodNs_) {
                const std::int64_t skip = (now - deadline) / periodNs_;
                deadline += skip * periodNs_;
                stats_.recordSkipped(static_cast<std::uint64_t>(skip));
            }
        }
    }
    publish();
    running_.store(false, std::memory_order_release);
}

} // namespace ns
