#include "core/rt/periodic_thread.hpp"

#include <cassert>
#include <charconv>
#include <cmath>
#include <string>

namespace ns {
namespace {

/// Shortest round-trip decimal, locale-independent (core/text's formatDecimal; core/rt does not link core/text).
std::string decimal(double v)
{
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, r.ptr);
}

} // namespace

Status validate(const PeriodicThreadOptions& o)
{
    if (!(std::isfinite(o.rateHz) && o.rateHz > 0 && o.rateHz <= PeriodicThreadOptions::kMaxRateHz))
        return Error{"rate", decimal(o.rateHz) + " Hz is out of range (0, " +
                                 decimal(PeriodicThreadOptions::kMaxRateHz) + "] Hz"};
    if (!(std::isfinite(o.spinMargin) && o.spinMargin >= 0 && o.spinMargin < o.period()))
        return Error{"spin margin", decimal(o.spinMargin * 1e6) + " us is out of range [0, " +
                                        decimal(o.period() * 1e6) + ") us (the loop's period)"};
    return {};
}

PeriodicThread::PeriodicThread(CycleFunction cycle, PeriodicThreadOptions options)
    : cycle_(std::move(cycle)), options_(options)
{
    assert(cycle_ && "PeriodicThread: no cycle function");
    assert(validate(options_).ok() && "PeriodicThread: options outside validate()");
    periodNs_ = secondsToNs(options_.period());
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
