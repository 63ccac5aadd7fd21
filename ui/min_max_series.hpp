#pragma once
// A time series in a ring buffer with min/max summaries of blocks of 64 and 4096 samples, so a
// plot can be drawn decimated to min/max per pixel column at a cost bounded by the number of
// columns, not by the number of samples in the window (PlotJuggler's way: a 1 kHz signal over
// minutes costs about as much to draw as over seconds). Two channels per sample (for the force
// plot: force and depth). Times must not decrease; a sample older than the last is dropped and
// counted. Fixed memory after construction; append() never allocates.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace ns::ui {

class MinMaxSeries {
public:
    static constexpr int kChannels = 2;
    static constexpr std::size_t kBlock = 64;
    static constexpr std::size_t kBigBlock = kBlock * kBlock;
    using Values = std::array<float, kChannels>;

    /// The samples that fell into one column.
    struct Column {
        Values min{};
        Values max{};
        std::uint32_t count = 0; ///< 0: no sample in this column
    };

    explicit MinMaxSeries(std::size_t capacity);

    void append(double time, const Values& values);
    void clear();

    std::size_t size() const { return size_; }
    std::size_t capacity() const { return raw_.size(); }
    std::uint64_t appended() const { return next_; }
    std::uint64_t droppedOutOfOrder() const { return outOfOrder_; }
    bool empty() const { return size_ == 0; }
    double firstTime() const;
    double lastTime() const;

    /// Splits [t0, t1) into out.size() columns of equal width and writes each column's min/max.
    /// Returns the number of columns that hold at least one sample. Samples are assigned with
    /// columnOf(); whole blocks are folded only when they lie inside one column, so the result
    /// equals a sample-by-sample pass exactly.
    std::size_t decimate(double t0, double t1, std::span<Column> out) const;
    static std::size_t columnOf(double t, double t0, double t1, std::size_t columns);

private:
    struct Sample {
        double time;
        Values values;
    };
    struct Summary {
        double first = 0, last = 0;
        Values min{}, max{};
    };
    const Sample& at(std::uint64_t n) const { return raw_[n % raw_.size()]; }
    static void fold(Summary& s, double t, const Values& v, bool start);
    static void foldInto(Column& c, const Values& min, const Values& max, std::uint32_t count);

    std::vector<Sample> raw_;
    std::vector<Summary> small_; ///< per kBlock samples, ring by block number
    std::vector<Summary> big_;   ///< per kBigBlock samples
    std::uint64_t next_ = 0;     ///< absolute index of the next sample
    std::size_t size_ = 0;
    std::uint64_t outOfOrder_ = 0;
};

} // namespace ns::ui
