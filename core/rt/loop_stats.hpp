#pragma once
// What the control loop measures about itself every cycle: period error (how late it woke
// after its absolute deadline), period jitter (|actual period - nominal|), compute time (wake ->
// end of the cycle's work), deadline misses (work ended after the next deadline), overrun
// streaks, skipped periods and FK iterations. Fixed-size histograms: recording is O(1) and
// allocation-free; summary() is allocation-free too (scans the bins, a few microseconds).
#include "core/rt/latency_histogram.hpp"

#include <array>
#include <cstdint>

namespace ns {

/// One cycle's timestamps (CLOCK_MONOTONIC, ns) as the runner saw them.
struct CycleTiming {
    std::int64_t deadlineNs = 0; ///< the absolute time the cycle was scheduled to start
    std::int64_t wakeNs = 0;     ///< when it actually started
    std::int64_t endNs = 0;      ///< when its work ended
    std::int64_t periodNs = 0;   ///< nominal period
    int fkIterations = -1;       ///< Newton iterations of the master FK this cycle; < 0: not reported
};

/// A coarse fixed-bin histogram of one timing (period error or compute time) for the diagnostics
/// display: bin i counts values below kTimingBinEdgesNs[i] (and not below the previous edge);
/// the last bin counts everything from the last edge up. Recording is O(1) (a short scan).
constexpr std::size_t kTimingBins = 12;
inline constexpr std::array<std::int64_t, kTimingBins - 1> kTimingBinEdgesNs = {
    5'000, 10'000, 20'000, 50'000, 100'000, 200'000, 500'000, 1'000'000, 2'000'000, 5'000'000, 10'000'000};
struct TimingBins {
    std::array<std::uint64_t, kTimingBins> count{};
    static constexpr std::size_t binOf(std::int64_t ns)
    {
        std::size_t i = 0;
        while (i < kTimingBinEdgesNs.size() && ns >= kTimingBinEdgesNs[i])
            ++i;
        return i;
    }
    void record(std::int64_t ns) { ++count[binOf(ns)]; }
    std::uint64_t total() const
    {
        std::uint64_t t = 0;
        for (auto c : count)
            t += c;
        return t;
    }
};

struct IterationStats {
    std::uint64_t count = 0;
    int p50 = 0;
    int p99 = 0;
    int max = 0;
    double mean = 0;
};

/// The statistics since the window was last restarted (LoopStats::restartWindow; the runner does it
/// when asked from another thread, PeriodicThread::restartStatsWindow): the same period error and
/// compute time histograms as the totals, so a phase of a run (the GUI idle, the GUI busy) has its
/// own percentiles, not a difference of coarse bins.
struct LoopWindowSummary {
    std::uint64_t epoch = 0; ///< which restart this window began with (0: the loop's start)
    std::uint64_t cycles = 0;
    std::uint64_t deadlineMisses = 0;
    std::uint64_t skippedPeriods = 0;
    Percentiles periodError; ///< wake - deadline, s
    Percentiles computeTime; ///< end - wake, s
};

/// A copyable snapshot of the statistics (trivially copyable: it can go through a SnapshotBuffer).
struct LoopStatsSummary {
    std::uint64_t cycles = 0;
    std::uint64_t deadlineMisses = 0;
    std::uint64_t skippedPeriods = 0; ///< whole periods skipped after a wake-up later than one period
    std::uint32_t overrunStreak = 0;  ///< consecutive deadline misses up to the last cycle
    std::uint32_t maxOverrunStreak = 0;
    Percentiles periodError;  ///< wake - deadline, s (the "wakes late by" figure)
    Percentiles periodJitter; ///< |wake - previous wake - period|, s
    Percentiles computeTime;  ///< end - wake, s
    IterationStats fkIterations;
    TimingBins periodErrorBins; ///< wake - deadline (negative counts as 0)
    TimingBins computeTimeBins; ///< end - wake
    LoopWindowSummary window;   ///< since the last restart of the window
};

class LoopStats {
public:
    static constexpr int kMaxIterationBin = 63; ///< iterations >= this share the last bin

    void recordCycle(const CycleTiming& t)
    {
        periodError_.record(t.wakeNs - t.deadlineNs);
        windowPeriodError_.record(t.wakeNs - t.deadlineNs);
        windowComputeTime_.record(t.endNs - t.wakeNs);
        periodErrorBins_.record(t.wakeNs - t.deadlineNs);
        computeTimeBins_.record(t.endNs - t.wakeNs);
        if (havePreviousWake_) {
            const std::int64_t dev = (t.wakeNs - previousWakeNs_) - t.periodNs;
            periodJitter_.record(dev < 0 ? -dev : dev);
        }
        previousWakeNs_ = t.wakeNs;
        havePreviousWake_ = true;
        computeTime_.record(t.endNs - t.wakeNs);
        if (t.endNs > t.deadlineNs + t.periodNs) {
            ++deadlineMisses_;
            ++windowMisses_;
            ++overrunStreak_;
            if (overrunStreak_ > maxOverrunStreak_) maxOverrunStreak_ = overrunStreak_;
        } else {
            overrunStreak_ = 0;
        }
        if (t.fkIterations >= 0) {
            ++iterationBins_[t.fkIterations < kMaxIterationBin ? t.fkIterations : kMaxIterationBin];
            ++iterationCount_;
            iterationSum_ += t.fkIterations;
            if (t.fkIterations > iterationMax_) iterationMax_ = t.fkIterations;
        }
        ++cycles_;
        ++windowCycles_;
    }
    /// The runner skipped n whole periods (it woke more than a period late and kept its phase).
    void recordSkipped(std::uint64_t n)
    {
        skippedPeriods_ += n;
        windowSkipped_ += n;
    }
    /// Starts a new window (the totals go on): clears the window's histograms in place (no
    /// allocation; about 18 kB zeroed, on the loop thread between cycles).
    void restartWindow(std::uint64_t epoch)
    {
        windowPeriodError_.reset();
        windowComputeTime_.reset();
        windowCycles_ = 0;
        windowMisses_ = 0;
        windowSkipped_ = 0;
        windowEpoch_ = epoch;
    }
    std::uint64_t windowEpoch() const { return windowEpoch_; }

    std::uint64_t cycles() const { return cycles_; }
    std::uint64_t deadlineMisses() const { return deadlineMisses_; }
    std::uint32_t overrunStreak() const { return overrunStreak_; }
    const LatencyHistogram& periodError() const { return periodError_; }
    const LatencyHistogram& periodJitter() const { return periodJitter_; }
    const LatencyHistogram& computeTime() const { return computeTime_; }
    const TimingBins& periodErrorBins() const { return periodErrorBins_; }
    const TimingBins& computeTimeBins() const { return computeTimeBins_; }

    LoopStatsSummary summary() const;
    void reset() { *this = LoopStats{}; }

private:
    LatencyHistogram periodError_;
    LatencyHistogram periodJitter_;
    LatencyHistogram computeTime_;
    TimingBins periodErrorBins_;
    TimingBins computeTimeBins_;
    std::array<std::uint64_t, kMaxIterationBin + 1> iterationBins_{};
    std::uint64_t iterationCount_ = 0;
    std::uint64_t iterationSum_ = 0;
    int iterationMax_ = 0;
    std::uint64_t cycles_ = 0;
    std::uint64_t deadlineMisses_ = 0;
    std::uint64_t skippedPeriods_ = 0;
    std::uint32_t overrunStreak_ = 0;
    std::uint32_t maxOverrunStreak_ = 0;
    std::int64_t previousWakeNs_ = 0;
    bool havePreviousWake_ = false;
    LatencyHistogram windowPeriodError_;
    LatencyHistogram windowComputeTime_;
    std::uint64_t windowCycles_ = 0;
    std::uint64_t windowMisses_ = 0;
    std::uint64_t windowSkipped_ = 0;
    std::uint64_t windowEpoch_ = 0;
};

} // namespace ns
