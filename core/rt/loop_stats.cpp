#include "core/rt/loop_stats.hpp"

#include <cmath>

namespace ns {
namespace {

int iterationQuantile(const std::array<std::uint64_t, LoopStats::kMaxIterationBin + 1>& bins, std::uint64_t count,
                      double q)
{
    if (count == 0) return 0;
    auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count)));
    if (rank < 1) rank = 1;
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < bins.size(); ++i) {
        seen += bins[i];
        if (seen >= rank) return static_cast<int>(i);
    }
    return LoopStats::kMaxIterationBin;
}

} // namespace

LoopStatsSummary LoopStats::summary() const
{
    LoopStatsSummary s;
    s.cycles = cycles_;
    s.deadlineMisses = deadlineMisses_;
    s.skippedPeriods = skippedPeriods_;
    s.overrunStreak = overrunStreak_;
    s.maxOverrunStreak = maxOverrunStreak_;
    s.periodError = periodError_.percentiles();
    s.periodJitter = periodJitter_.percentiles();
    s.computeTime = computeTime_.percentiles();
    s.fkIterations.count = iterationCount_;
    s.fkIterations.p50 = iterationQuantile(iterationBins_, iterationCount_, 0.5);
    s.fkIterations.p99 = iterationQuantile(iterationBins_, iterationCount_, 0.99);
    s.fkIterations.max = iterationMax_;
    s.fkIterations.mean =
        iterationCount_ ? static_cast<double>(iterationSum_) / static_cast<double>(iterationCount_) : 0.0;
    s.periodErrorBins = periodErrorBins_;
    s.computeTimeBins = computeTimeBins_;
    s.window.epoch = windowEpoch_;
    s.window.cycles = windowCycles_;
    s.window.deadlineMisses = windowMisses_;
    s.window.skippedPeriods = windowSkipped_;
    s.window.periodError = windowPeriodError_.percentiles();
    s.window.computeTime = windowComputeTime_.percentiles();
    return s;
}

} // namespace ns
