#pragma once
// A time series in a ring buffer with a hierarchy of min/max summaries (blocks of 16, 256, 4096
// and 65536 samples), so a plot can be drawn decimated to min/max per pixel column at a cost
// bounded by the number of columns, not by the number of samples in the window (PlotJuggler's
// way: a 1 kHz signal over half an hour costs about as much to draw as over seconds). Two
// channels per sample (for the force plot: force and depth). Times must not decrease; a sample
// older than the last is dropped and counted. Fixed memory after construction; append() never
// allocates.
//
// History: the raw ring keeps `capacity` samples; the summaries of 256 samples and up are kept
// for `historyCapacity` samples (default: the same), so a long session stays drawable as a whole
// after its oldest raw samples are overwritten, at a resolution of 256 samples (0.26 s at 1 kHz)
// for that part.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace ns::ui {

class MinMaxSeries {
public:
    static constexpr int kChannels = 2;
    static constexpr std::size_t kFanout = 16;
    static constexpr int kLevels = 4; ///< summaries of 16, 256, 4096, 65536 samples
    using Values = std::array<float, kChannels>;

    /// The samples that fell into one column.
    struct Column {
        Values min{};
        Values max{};
        std::uint32_t count = 0; ///< 0: no sample in this column
    };

    /// Precondition (asserted): capacity >= 2.
    explicit MinMaxSeries(std::size_t capacity, std::size_t historyCapacity = 0);

    void append(double time, const Values& values);
    void clear();

    std::size_t size() const { return size_; }
    std::size_t capacity() const { return raw_.size(); }
    std::size_t historyCapacity() const { return history_; }
    std::uint64_t appended() const { return next_; }
    std::uint64_t droppedOutOfOrder() const { return outOfOrder_; }
    bool empty() const { return size_ == 0; }
    /// Time of the oldest sample still drawable (raw or summarised).
    double firstTime() const;
    /// Time of the oldest raw sample.
    double firstRawTime() const;
    double lastTime() const;

    /// Splits [t0, t1) into out.size() columns of equal width and writes each column's min/max.
    /// Returns the number of columns that hold at least one sample. Samples are assigned with
    /// columnOf(); whole blocks are folded only when they lie inside one column, so over raw
    /// samples the result equals a sample-by-sample pass exactly. Over history without raw
    /// samples a 256-sample block that straddles columns goes to the column of its first sample.
    std::size_t decimate(double t0, double t1, std::span<Column> out) const;
    static std::size_t columnOf(double t, double t0, double t1, std::size_t columns);
    /// Samples, blocks and searches visited by the last decimate() (its cost).
    std::uint64_t lastDecimateSteps() const { return steps_; }

private:
    struct Sample {
        double time;
        Values values;
    };
    struct Summary {
        double first = 0, last = 0;
        Values min{}, max{};
    };
    static constexpr std::size_t blockSize(int level)
    {
        std::size_t b = kFanout;
        for (int i = 0; i < level; ++i)
            b *= kFanout;
        return b;
    }
    const Sample& at(std::uint64_t n) const { return raw_[n % raw_.size()]; }
    std::uint64_t rawStart() const { return next_ - size_; }
    /// The summary of the level's block holding sample n, or nullptr if no longer kept.
    const Summary* block(int level, std::uint64_t n) const;
    std::uint64_t firstKept() const; ///< oldest sample index still drawable
    std::uint64_t firstIndexAtOrAfter(double t0) const;
    bool foldBlock(std::uint64_t& n, double t0, double t1, std::span<Column> out) const;
    static void fold(Summary& s, double t, const Values& v, bool start);
    static void foldInto(Column& c, const Values& min, const Values& max, std::uint32_t count);

    std::vector<Sample> raw_;
    std::array<std::vector<Summary>, kLevels> levels_; ///< ring by block number per level
    std::size_t history_ = 0;
    std::uint64_t next_ = 0; ///< absolute index of the next sample
    std::size_t size_ = 0;
    std::uint64_t outOfOrder_ = 0;
    mutable std::uint64_t steps_ = 0;
};

} // namespace ns::ui
