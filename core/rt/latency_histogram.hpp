#pragma once
// A fixed-size log-linear histogram of non-negative durations in nanoseconds (HdrHistogram's
// layout): exact below 128 ns, then 64 sub-buckets per power of two, so any recorded value is
// known to within 1/64 (1.6 %) from 128 ns up to ~550 s. record() is O(1) and never allocates;
// percentiles scan the 2 240 counters (a few microseconds), also without allocation.
#include <array>
#include <cstdint>
#include <limits>

namespace ns {

/// Percentiles of a set of durations, in seconds (0 when empty).
struct Percentiles {
    std::uint64_t count = 0;
    double p50 = 0;
    double p99 = 0;
    double p999 = 0;
    double max = 0;
    double mean = 0;
};

class LatencyHistogram {
public:
    static constexpr int kSubBits = 6;
    static constexpr std::int64_t kSubCount = std::int64_t{1} << kSubBits; // 64
    static constexpr int kMaxExponent = 39;                                // 2^40 ns ~ 1100 s
    static constexpr std::size_t kBins = 2 * kSubCount + (kMaxExponent - kSubBits) * kSubCount;

    /// Records a duration in ns; negative values count as 0 (and are counted in negatives()).
    void record(std::int64_t ns)
    {
        if (ns < 0) {
            ++negatives_;
            ns = 0;
        }
        ++bins_[binOf(ns)];
        ++count_;
        sum_ += static_cast<double>(ns);
        if (ns > max_) max_ = ns;
        if (ns < min_) min_ = ns;
    }

    std::uint64_t count() const { return count_; }
    std::uint64_t negatives() const { return negatives_; }
    std::int64_t maxNs() const { return count_ ? max_ : 0; }
    std::int64_t minNs() const { return count_ ? min_ : 0; }
    double meanNs() const { return count_ ? sum_ / static_cast<double>(count_) : 0.0; }

    /// The smallest recorded value v such that at least fraction q (0..1) of the values are
    /// <= v, reported as the upper edge of its bin (so never under-stated by more than 0),
    /// clamped to the exact min/max. 0 when empty.
    std::int64_t quantileNs(double q) const;
    Percentiles percentiles() const;

    void reset() { *this = LatencyHistogram{}; }
    void merge(const LatencyHistogram& other);

    /// Bin layout, exposed for tests.
    static std::size_t binOf(std::int64_t ns);
    static std::int64_t binUpperEdge(std::size_t bin);

private:
    std::array<std::uint32_t, kBins> bins_{};
    std::uint64_t count_ = 0;
    std::uint64_t negatives_ = 0;
    double sum_ = 0;
    std::int64_t max_ = 0;
    std::int64_t min_ = std::numeric_limits<std::int64_t>::max();
};

} // namespace ns
