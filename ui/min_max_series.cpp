#include "ui/min_max_series.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ns::ui {

MinMaxSeries::MinMaxSeries(std::size_t capacity)
{
    if (capacity < 2) throw std::invalid_argument("MinMaxSeries: capacity must be at least 2");
    raw_.resize(capacity);
    // Two spare slots: a retained block never shares its slot with the block being written.
    small_.resize(capacity / kBlock + 2);
    big_.resize(capacity / kBigBlock + 2);
}

void MinMaxSeries::clear()
{
    next_ = 0;
    size_ = 0;
    outOfOrder_ = 0;
}

double MinMaxSeries::firstTime() const
{
    return empty() ? 0.0 : at(next_ - size_).time;
}
double MinMaxSeries::lastTime() const
{
    return empty() ? 0.0 : at(next_ - 1).time;
}

void MinMaxSeries::fold(Summary& s, double t, const Values& v, bool start)
{
    if (start) {
        s.first = t;
        s.min = v;
        s.max = v;
    } else {
        for (int k = 0; k < kChannels; ++k) {
            s.min[k] = std::min(s.min[k], v[k]);
            s.max[k] = std::max(s.max[k], v[k]);
        }
    }
    s.last = t;
}

void MinMaxSeries::append(double time, const Values& values)
{
    if (!std::isfinite(time) || (size_ > 0 && time < lastTime())) {
        ++outOfOrder_;
        return;
    }
    const std::uint64_t n = next_;
    raw_[n % raw_.size()] = Sample{time, values};
    fold(small_[(n / kBlock) % small_.size()], time, values, n % kBlock == 0);
    fold(big_[(n / kBigBlock) % big_.size()], time, values, n % kBigBlock == 0);
    ++next_;
    size_ = std::min(size_ + 1, raw_.size());
}

std::size_t MinMaxSeries::columnOf(double t, double t0, double t1, std::size_t columns)
{
    const double x = (t - t0) / (t1 - t0) * static_cast<double>(columns);
    if (!(x > 0)) return 0;
    return std::min(columns - 1, static_cast<std::size_t>(x));
}

void MinMaxSeries::foldInto(Column& c, const Values& min, const Values& max, std::uint32_t count)
{
    if (c.count == 0) {
        c.min = min;
        c.max = max;
    } else {
        for (int k = 0; k < kChannels; ++k) {
            c.min[k] = std::min(c.min[k], min[k]);
            c.max[k] = std::max(c.max[k], max[k]);
        }
    }
    c.count += count;
}

std::size_t MinMaxSeries::decimate(double t0, double t1, std::span<Column> out) const
{
    for (auto& c : out)
        c = Column{};
    const std::size_t columns = out.size();
    if (columns == 0 || empty() || !(t1 > t0)) return 0;

    // First retained sample with time >= t0 (times are non-decreasing).
    std::uint64_t lo = next_ - size_, hi = next_;
    while (lo < hi) {
        const std::uint64_t mid = lo + (hi - lo) / 2;
        if (at(mid).time < t0) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    std::uint64_t n = lo;
    while (n < next_) {
        const Sample& s = at(n);
        if (s.time >= t1) break;
        const std::size_t c = columnOf(s.time, t0, t1, columns);
        const std::uint64_t remaining = next_ - n;
        if (n % kBigBlock == 0) {
            const Summary& b = big_[(n / kBigBlock) % big_.size()];
            if (b.last < t1 && columnOf(b.last, t0, t1, columns) == c) {
                const auto count = static_cast<std::uint32_t>(std::min<std::uint64_t>(kBigBlock, remaining));
                foldInto(out[c], b.min, b.max, count);
                n += count;
                continue;
            }
        }
        if (n % kBlock == 0) {
            const Summary& b = small_[(n / kBlock) % small_.size()];
            if (b.last < t1 && columnOf(b.last, t0, t1, columns) == c) {
                const auto count = static_cast<std::uint32_t>(std::min<std::uint64_t>(kBlock, remaining));
                foldInto(out[c], b.min, b.max, count);
                n += count;
                continue;
            }
        }
        foldInto(out[c], s.values, s.values, 1);
        ++n;
    }
    return static_cast<std::size_t>(std::count_if(out.begin(), out.end(), [](const Column& c) { return c.count > 0; }));
}

} // namespace ns::ui
