#include "core/rt/latency_histogram.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

namespace ns {

std::size_t LatencyHistogram::binOf(std::int64_t ns)
{
    const auto v = static_cast<std::uint64_t>(ns < 0 ? 0 : ns);
    if (v < static_cast<std::uint64_t>(2 * kSubCount)) return static_cast<std::size_t>(v);
    int e = 63 - std::countl_zero(v); // floor(log2 v) >= kSubBits + 1
    if (e > kMaxExponent) return kBins - 1;
    const int shift = e - kSubBits;
    const auto sub = static_cast<std::size_t>((v >> shift) & static_cast<std::uint64_t>(kSubCount - 1));
    return static_cast<std::size_t>(2 * kSubCount) + static_cast<std::size_t>(e - kSubBits - 1) * kSubCount + sub;
}

std::int64_t LatencyHistogram::binUpperEdge(std::size_t bin)
{
    if (bin < static_cast<std::size_t>(2 * kSubCount)) return static_cast<std::int64_t>(bin);
    const std::size_t rel = bin - static_cast<std::size_t>(2 * kSubCount);
    const int e = static_cast<int>(rel / kSubCount) + kSubBits + 1;
    const auto sub = static_cast<std::int64_t>(rel % kSubCount);
    const int shift = e - kSubBits;
    // Values in this bin: [(kSubCount + sub) << shift, (kSubCount + sub + 1) << shift).
    return ((kSubCount + sub + 1) << shift) - 1;
}

std::int64_t LatencyHistogram::quantileNs(double q) const
{
    if (count_ == 0) return 0;
    q = std::clamp(q, 0.0, 1.0);
    auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_)));
    rank = std::clamp<std::uint64_t>(rank, 1, count_);
    std::uint64_t seen = 0;
    for (std::size_t b = 0; b < kBins; ++b) {
        seen += bins_[b];
        if (seen >= rank) return std::clamp(binUpperEdge(b), min_, max_);
    }
    return max_;
}

Percentiles LatencyHistogram::percentiles() const
{
    Percentiles p;
    p.count = count_;
    if (count_ == 0) return p;
    // One pass for the three quantiles.
    constexpr std::array<double, 3> kQ = {0.5, 0.99, 0.999};
    std::array<std::uint64_t, 3> rank{};
    std::array<std::int64_t, 3> value{max_, max_, max_};
    for (std::size_t i = 0; i < kQ.size(); ++i) {
        rank[i] = std::clamp<std::uint64_t>(static_cast<std::uint64_t>(std::ceil(kQ[i] * static_cast<double>(count_))),
                                            1, count_);
    }
    std::size_t next = 0;
    std::uint64_t seen = 0;
    for (std::size_t b = 0; b < kBins && next < kQ.size(); ++b) {
        seen += bins_[b];
        while (next < kQ.size() && seen >= rank[next]) {
            value[next] = std::clamp(binUpperEdge(b), min_, max_);
            ++next;
        }
    }
    p.p50 = static_cast<double>(value[0]) * 1e-9;
    p.p99 = static_cast<double>(value[1]) * 1e-9;
    p.p999 = static_cast<double>(value[2]) * 1e-9;
    p.max = static_cast<double>(max_) * 1e-9;
    p.mean = meanNs() * 1e-9;
    return p;
}

void LatencyHistogram::merge(const LatencyHistogram& other)
{
    for (std::size_t b = 0; b < kBins; ++b)
        bins_[b] += other.bins_[b];
    count_ += other.count_;
    negatives_ += other.negatives_;
    sum_ += other.sum_;
    if (other.count_) {
        max_ = std::max(max_, other.max_);
        min_ = std::min(min_, other.min_);
    }
}

} // namespace ns
