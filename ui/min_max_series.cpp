#include "ui/min_max_series.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace ns::ui {

MinMaxSeries::MinMaxSeries(std::size_t capacity, std::size_t historyCapacity)
{
    // Precondition: the sizes are the program's own (ForcePlot's constants), not an input.
    assert(capacity >= 2 && "MinMaxSeries: capacity must be at least 2");
    raw_.resize(capacity);
    history_ = std::max(capacity, historyCapacity);
    // Two spare slots per level: a retained block never shares its slot with the block being written.
    for (int level = 0; level < kLevels; ++level)
        levels_[level].resize((level == 0 ? capacity : history_) / blockSize(level) + 2);
}

void MinMaxSeries::clear()
{
    next_ = 0;
    size_ = 0;
    outOfOrder_ = 0;
}

const MinMaxSeries::Summary* MinMaxSeries::block(int level, std::uint64_t n) const
{
    if (n >= next_) return nullptr;
    const std::size_t bs = blockSize(level);
    const std::uint64_t b = n / bs, cur = (next_ - 1) / bs, cap = levels_[level].size();
    if (b + cap <= cur + 1) return nullptr; // overwritten
    return &levels_[level][b % cap];
}

std::uint64_t MinMaxSeries::firstKept() const
{
    if (next_ == 0) return 0;
    // Nothing older than the history is drawn, even where a summary ring still holds it.
    const std::uint64_t limit = next_ > history_ ? next_ - history_ : 0;
    if (limit >= rawStart()) return rawStart();
    std::uint64_t best = rawStart();
    for (int level = 0; level < kLevels; ++level) {
        const std::uint64_t bs = blockSize(level), cur = (next_ - 1) / bs, cap = levels_[level].size();
        const std::uint64_t oldest = cur + 1 > cap ? cur + 1 - cap : 0;
        best = std::min(best, std::max(oldest * bs, (limit + bs - 1) / bs * bs));
    }
    return best;
}

double MinMaxSeries::firstTime() const
{
    if (empty()) return 0.0;
    const std::uint64_t n = firstKept();
    if (n >= rawStart()) return at(n).time;
    for (int level = 0; level < kLevels; ++level)
        if (n % blockSize(level) == 0)
            if (const Summary* b = block(level, n)) return b->first;
    return firstRawTime();
}
double MinMaxSeries::firstRawTime() const
{
    return empty() ? 0.0 : at(rawStart()).time;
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
    for (int level = 0; level < kLevels; ++level) {
        const std::size_t bs = blockSize(level);
        auto& ring = levels_[level];
        fold(ring[(n / bs) % ring.size()], time, values, n % bs == 0);
    }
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

std::uint64_t MinMaxSeries::firstIndexAtOrAfter(double t0) const
{
    // Before the raw samples: start at the oldest summary and let foldBlock() skip what is older.
    if (t0 < firstRawTime()) return firstKept();
    std::uint64_t lo = rawStart(), hi = next_; // times are non-decreasing
    while (lo < hi) {
        ++steps_;
        const std::uint64_t mid = lo + (hi - lo) / 2;
        if (at(mid).time < t0) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    return lo;
}

// Folds (or skips) the largest block starting at n that fits one column; over evicted samples
// the smallest kept block when none fits. Returns false when n must be folded sample by sample.
bool MinMaxSeries::foldBlock(std::uint64_t& n, double t0, double t1, std::span<Column> out) const
{
    const bool evicted = n < rawStart();
    const Summary* smallest = nullptr;
    std::uint64_t smallestCount = 0;
    for (int level = kLevels - 1; level >= 0; --level) {
        const std::size_t bs = blockSize(level);
        if (n % bs != 0) continue;
        const Summary* b = block(level, n);
        if (!b) continue;
        const auto count = static_cast<std::uint32_t>(std::min<std::uint64_t>(bs, next_ - n));
        if (b->first >= t1) {
            n = next_; // past the window
            return true;
        }
        if (b->last < t0) { // wholly before the window
            n += count;
            return true;
        }
        const std::size_t c = columnOf(b->first, t0, t1, out.size());
        if (b->first >= t0 && b->last < t1 && columnOf(b->last, t0, t1, out.size()) == c) {
            foldInto(out[c], b->min, b->max, count);
            n += count;
            return true;
        }
        smallest = b;
        smallestCount = count;
    }
    if (!evicted) return false;
    if (smallest) {
        foldInto(out[columnOf(std::max(smallest->first, t0), t0, t1, out.size())], smallest->min, smallest->max,
                 static_cast<std::uint32_t>(smallestCount));
        // A block reaching into the raw samples: go on with them (they are drawn in their columns
        // too; at most one block is counted twice) rather than leave their columns empty.
        n = n + smallestCount > rawStart() ? rawStart() : n + smallestCount;
    } else {
        n = rawStart(); // nothing kept here
    }
    return true;
}

std::size_t MinMaxSeries::decimate(double t0, double t1, std::span<Column> out) const
{
    steps_ = 0;
    for (auto& c : out)
        c = Column{};
    const std::size_t columns = out.size();
    if (columns == 0 || empty() || !(t1 > t0)) return 0;
    std::uint64_t n = firstIndexAtOrAfter(t0);
    while (n < next_) {
        ++steps_;
        if (foldBlock(n, t0, t1, out)) continue;
        const Sample& s = at(n);
        if (s.time >= t1) break;
        foldInto(out[columnOf(s.time, t0, t1, columns)], s.values, s.values, 1);
        ++n;
    }
    return static_cast<std::size_t>(std::count_if(out.begin(), out.end(), [](const Column& c) { return c.count > 0; }));
}

} // namespace ns::ui
