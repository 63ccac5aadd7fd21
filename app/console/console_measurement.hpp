#pragma once
// The arithmetic of `needlesteer-console --measure-fps` (app/window/fps_measurement runs the
// phases): CPU share from process CPU time, latency percentiles, the loop's statistics over a
// window of the run (the loop keeps totals since it started), VmRSS parsed from /proc, and the
// input-latency probe driven by an injected clock. Plain C++, no widgets, no timing of its own.
#include "core/rt/loop_stats.hpp"

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ns::app {

/// CPU time over wall time, in % of one core (0 when no time passed).
double cpuPercentOfCore(double cpuSeconds, double wallSeconds);

/// Nearest-rank percentiles of a few samples (s).
struct SampleSummary {
    std::size_t count = 0;
    double p50 = 0;
    double p99 = 0;
    double max = 0;
};
SampleSummary summarizeSamples(std::vector<double> samples);

/// The loop's period error over a window [before, after] of one run, from two cumulative summaries:
/// the mean is exact (totals), the percentiles are known only to the coarse bin they fall in
/// (`TimingBins`: the bin's upper edge, s; +inf for the last bin), the misses are counted exactly.
struct LoopWindow {
    std::uint64_t cycles = 0;
    std::uint64_t deadlineMisses = 0;
    double meanPeriodError = 0;     ///< s
    double p50PeriodErrorBelow = 0; ///< s: the window's median is below this
    double p99PeriodErrorBelow = 0; ///< s
    /// From the loop's own window (loopWindowOf): the percentiles to the histogram's 1.6 %, not bins.
    bool exact = false;
    double p50PeriodError = 0, p99PeriodError = 0, maxPeriodError = 0; ///< s (exact only)
    double p99ComputeTime = 0;                                         ///< s (exact only)
};
LoopWindow loopWindow(const LoopStatsSummary& before, const LoopStatsSummary& after);
/// The loop's statistics over its window (restarted at a phase's start: ControlLoop::restartStatsWindow).
LoopWindow loopWindowOf(const LoopWindowSummary& window);
/// The upper edge (s) of the bin holding quantile q (0..1] of the counts in after - before.
double binQuantileUpperEdge(const TimingBins& before, const TimingBins& after, double q);

/// VmRSS (or any "Name:  N kB" line) of a /proc/<pid>/status text, in bytes; nullopt when absent.
std::optional<std::uint64_t> procStatusBytes(std::string_view statusText, std::string_view field);

/// What one `--measure-fps` run found (phases: idle in Ready, key presses, everything moving).
struct MeasurementFigures {
    int width = 0, height = 0; ///< the window, px
    std::string mode;          ///< "real loop on the simulated rig", "demo running"
    double idleSeconds = 0;    ///< wall time of the idle phase
    double idleCpuPercent = 0; ///< process CPU (all threads) over the idle phase, % of a core
    std::uint64_t idleSlaveFrames = 0, idleMasterFrames = 0, idlePlotPaints = 0;
    double movingSeconds = 0;
    double slaveFps = 0, masterFps = 0, plotFps = 0;
    double cpuPerFrame = 0; ///< s of process CPU per slave-view frame while moving (flat out)
    double slavePaint = 0, masterPaint = 0, plotPaint = 0; ///< s per frame in paint
    std::uint64_t slaveFrames = 0, slaveInsetFrames = 0;   ///< moving: slave frames, of them with the close-up drawn
    std::uint64_t stateUpdates = 0;
    SampleSummary latency; ///< key press to the master view's first frame that shows it, s
    std::size_t latencyMissed = 0;
    std::optional<std::uint64_t> rssBytes, peakRssBytes;
    std::optional<LoopWindow> loopIdle, loopBusy;
};
/// The report's lines ("measure-fps: ..."), numbers with '.' whatever the locale.
std::string measurementText(const MeasurementFigures& f);
/// The same figures as one JSON object (SI units: s, bytes, %).
std::string measurementJson(const MeasurementFigures& f);

/// Input latency: an event posted at a time stamp, and the first frame after it that shows it.
/// The caller says, per frame, whether what it drew differs from what was drawn before the event.
class LatencyProbe {
public:
    using Clock = std::function<double()>; ///< s, monotonic
    explicit LatencyProbe(Clock clock) : clock_(std::move(clock)) {}
    /// An event was posted now; returns its time stamp (s).
    double posted();
    bool waiting() const { return waiting_; }
    /// A frame was drawn now; `reflectsEvent`: it shows the event's effect. Records the latency
    /// (now - the event's time stamp) of the first such frame after the event.
    void frame(bool reflectsEvent);
    /// The event was given up (no frame showed it in time).
    void giveUp();
    const std::vector<double>& latencies() const { return latencies_; }
    std::size_t missed() const { return missed_; }
    double now() const { return clock_(); }

private:
    Clock clock_;
    double postedAt_ = 0;
    bool waiting_ = false;
    std::vector<double> latencies_;
    std::size_t missed_ = 0;
};

} // namespace ns::app
