#include "app/console/console_measurement.hpp"

#include "core/text/number_text.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ns::app {

double cpuPercentOfCore(double cpuSeconds, double wallSeconds)
{
    return wallSeconds > 0 ? 100.0 * cpuSeconds / wallSeconds : 0.0;
}

SampleSummary summarizeSamples(std::vector<double> samples)
{
    SampleSummary s;
    s.count = samples.size();
    if (samples.empty()) return s;
    std::sort(samples.begin(), samples.end());
    const auto rank = [&samples](double q) {
        // nearest rank: the smallest value with at least q of the samples at or below it
        const auto n = static_cast<double>(samples.size());
        const auto k = static_cast<std::size_t>(std::max(1.0, std::ceil(q * n)));
        return samples[std::min(k, samples.size()) - 1];
    };
    s.p50 = rank(0.50);
    s.p99 = rank(0.99);
    s.max = samples.back();
    return s;
}

double binQuantileUpperEdge(const TimingBins& before, const TimingBins& after, double q)
{
    std::array<std::uint64_t, kTimingBins> d{};
    std::uint64_t total = 0;
    for (std::size_t i = 0; i < kTimingBins; ++i) {
        d[i] = after.count[i] >= before.count[i] ? after.count[i] - before.count[i] : 0;
        total += d[i];
    }
    if (total == 0) return 0;
    const auto needed = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(total)));
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < kTimingBins; ++i) {
        seen += d[i];
        if (seen >= needed && seen > 0)
            return i < kTimingBinEdgesNs.size() ? static_cast<double>(kTimingBinEdgesNs[i]) * 1e-9
                                                : std::numeric_limits<double>::infinity();
    }
    return std::numeric_limits<double>::infinity();
}

LoopWindow loopWindow(const LoopStatsSummary& before, const LoopStatsSummary& after)
{
    LoopWindow w;
    const std::uint64_t n0 = before.periodError.count;
    const std::uint64_t n1 = after.periodError.count;
    w.cycles = after.cycles >= before.cycles ? after.cycles - before.cycles : 0;
    w.deadlineMisses = after.deadlineMisses >= before.deadlineMisses ? after.deadlineMisses - before.deadlineMisses : 0;
    if (n1 > n0) {
        const double sum =
            after.periodError.mean * static_cast<double>(n1) - before.periodError.mean * static_cast<double>(n0);
        w.meanPeriodError = sum / static_cast<double>(n1 - n0);
    }
    w.p50PeriodErrorBelow = binQuantileUpperEdge(before.periodErrorBins, after.periodErrorBins, 0.50);
    w.p99PeriodErrorBelow = binQuantileUpperEdge(before.periodErrorBins, after.periodErrorBins, 0.99);
    return w;
}

LoopWindow loopWindowOf(const LoopWindowSummary& window)
{
    LoopWindow w;
    w.exact = true;
    w.cycles = window.cycles;
    w.deadlineMisses = window.deadlineMisses;
    w.meanPeriodError = window.periodError.mean;
    w.p50PeriodError = w.p50PeriodErrorBelow = window.periodError.p50;
    w.p99PeriodError = w.p99PeriodErrorBelow = window.periodError.p99;
    w.maxPeriodError = window.periodError.max;
    w.p99ComputeTime = window.computeTime.p99;
    return w;
}

std::optional<std::uint64_t> procStatusBytes(std::string_view text, std::string_view field)
{
    std::size_t at = 0;
    while (at < text.size()) {
        std::size_t end = text.find('\n', at);
        if (end == std::string_view::npos) end = text.size();
        const std::string_view line = text.substr(at, end - at);
        at = end + 1;
        if (line.size() <= field.size() || line.substr(0, field.size()) != field || line[field.size()] != ':') continue;
        std::string_view rest = line.substr(field.size() + 1);
        const std::size_t first = rest.find_first_not_of(" \t");
        if (first == std::string_view::npos) return std::nullopt;
        rest = rest.substr(first);
        const std::size_t digits = rest.find_first_not_of("0123456789");
        const std::string_view number = rest.substr(0, digits);
        const std::optional<std::uint64_t> kb = parseUnsigned(number, 0, std::uint64_t{1} << 50);
        if (!kb) return std::nullopt;
        std::string_view unit = digits == std::string_view::npos ? std::string_view{} : rest.substr(digits);
        const std::size_t u = unit.find_first_not_of(" \t");
        unit = u == std::string_view::npos ? std::string_view{} : unit.substr(u);
        if (unit != "kB") return std::nullopt;
        return *kb * 1024;
    }
    return std::nullopt;
}

namespace {

std::string ms(double seconds, int decimals = 1)
{
    return formatFixed(seconds * 1e3, decimals);
}

std::string us(double seconds)
{
    return std::isfinite(seconds) ? formatFixed(seconds * 1e6, 0) : std::string("inf");
}

std::string mib(const std::optional<std::uint64_t>& bytes)
{
    return bytes ? formatFixed(static_cast<double>(*bytes) / (1024.0 * 1024.0), 1) : std::string("?");
}

std::string loopLine(const char* what, const LoopWindow& w)
{
    std::string line = std::string("measure-fps: loop ") + what + ": " + std::to_string(w.cycles) + " cycles, " +
                       std::to_string(w.deadlineMisses) + " deadline misses, period error mean " +
                       us(w.meanPeriodError);
    if (w.exact)
        return line + " us, p50 " + us(w.p50PeriodError) + " us, p99 " + us(w.p99PeriodError) + " us, max " +
               us(w.maxPeriodError) + " us; compute p99 " + us(w.p99ComputeTime) + " us\n";
    return line + " us, p50 < " + us(w.p50PeriodErrorBelow) + " us, p99 < " + us(w.p99PeriodErrorBelow) + " us\n";
}

std::string jsonNumber(double v)
{
    return std::isfinite(v) ? formatDecimal(tidy(v)) : std::string("null");
}

std::string loopJson(const std::optional<LoopWindow>& w)
{
    if (!w) return "null";
    return "{\"cycles\":" + std::to_string(w->cycles) + ",\"deadline_misses\":" + std::to_string(w->deadlineMisses) +
           ",\"period_error_mean_s\":" + jsonNumber(w->meanPeriodError) +
           ",\"period_error_p50_below_s\":" + jsonNumber(w->p50PeriodErrorBelow) +
           ",\"period_error_p99_below_s\":" + jsonNumber(w->p99PeriodErrorBelow) +
           (w->exact ? ",\"period_error_p50_s\":" + jsonNumber(w->p50PeriodError) + ",\"period_error_p99_s\":" +
                           jsonNumber(w->p99PeriodError) + ",\"period_error_max_s\":" + jsonNumber(w->maxPeriodError) +
                           ",\"compute_time_p99_s\":" + jsonNumber(w->p99ComputeTime)
                     : std::string()) +
           "}";
}

std::string optionalJson(const std::optional<std::uint64_t>& v)
{
    return v ? std::to_string(*v) : std::string("null");
}

} // namespace

std::string measurementText(const MeasurementFigures& f)
{
    std::string t = "measure-fps: " + std::to_string(f.width) + "x" + std::to_string(f.height) + " (" + f.mode + ")\n";
    t += "measure-fps: idle " + formatFixed(f.idleSeconds, 1) + " s in Ready, nothing moving: CPU " +
         formatFixed(f.idleCpuPercent, 1) + " % of a core (all threads); frames drawn: slave " +
         std::to_string(f.idleSlaveFrames) + ", master " + std::to_string(f.idleMasterFrames) + ", plot " +
         std::to_string(f.idlePlotPaints) + "\n";
    t += "measure-fps: input latency (key press to the master view's frame showing it): ";
    if (f.latency.count == 0)
        t += "no sample";
    else
        t += "p50 " + ms(f.latency.p50) + " ms, p99 " + ms(f.latency.p99) + " ms, max " + ms(f.latency.max) +
             " ms over " + std::to_string(f.latency.count) + " presses";
    t += ", " + std::to_string(f.latencyMissed) + " not shown within 1 s\n";
    t += "measure-fps: moving " + formatFixed(f.movingSeconds, 1) + " s, drawn flat out: slave view " +
         formatFixed(f.slaveFps, 1) + " fps, master view " + formatFixed(f.masterFps, 1) + " fps, force plot " +
         formatFixed(f.plotFps, 1) + " fps; per frame: slave " + ms(f.slavePaint) + " ms, master " + ms(f.masterPaint) +
         " ms, plot " + ms(f.plotPaint) + " ms in paint; " + ms(f.cpuPerFrame) +
         " ms CPU per window frame (all threads); " + std::to_string(f.stateUpdates) +
         " passes; the slave's close-up drawn in " + std::to_string(f.slaveInsetFrames) + " of " +
         std::to_string(f.slaveFrames) + " frames\n";
    t += "measure-fps: resident memory " + mib(f.rssBytes) + " MiB (VmRSS), peak " + mib(f.peakRssBytes) +
         " MiB (VmHWM)\n";
    if (f.loopIdle) t += loopLine("with the GUI idle", *f.loopIdle);
    if (f.loopBusy) t += loopLine("with the GUI drawing flat out", *f.loopBusy);
    return t;
}

std::string measurementJson(const MeasurementFigures& f)
{
    return "{\"width\":" + std::to_string(f.width) + ",\"height\":" + std::to_string(f.height) +
           ",\"idle_s\":" + jsonNumber(f.idleSeconds) + ",\"idle_cpu_percent\":" + jsonNumber(f.idleCpuPercent) +
           ",\"idle_frames\":{\"slave\":" + std::to_string(f.idleSlaveFrames) +
           ",\"master\":" + std::to_string(f.idleMasterFrames) + ",\"plot\":" + std::to_string(f.idlePlotPaints) +
           "},\"latency\":{\"count\":" + std::to_string(f.latency.count) + ",\"p50_s\":" + jsonNumber(f.latency.p50) +
           ",\"p99_s\":" + jsonNumber(f.latency.p99) + ",\"max_s\":" + jsonNumber(f.latency.max) +
           ",\"missed\":" + std::to_string(f.latencyMissed) + "},\"moving_s\":" + jsonNumber(f.movingSeconds) +
           ",\"fps\":{\"slave\":" + jsonNumber(f.slaveFps) + ",\"master\":" + jsonNumber(f.masterFps) +
           ",\"plot\":" + jsonNumber(f.plotFps) + "},\"cpu_per_frame_s\":" + jsonNumber(f.cpuPerFrame) +
           ",\"paint_s\":{\"slave\":" + jsonNumber(f.slavePaint) + ",\"master\":" + jsonNumber(f.masterPaint) +
           ",\"plot\":" + jsonNumber(f.plotPaint) + "},\"slave_frames\":" + std::to_string(f.slaveFrames) +
           ",\"slave_inset_frames\":" + std::to_string(f.slaveInsetFrames) +
           ",\"rss_bytes\":" + optionalJson(f.rssBytes) + ",\"peak_rss_bytes\":" + optionalJson(f.peakRssBytes) +
           ",\"loop_idle\":" + loopJson(f.loopIdle) + ",\"loop_busy\":" + loopJson(f.loopBusy) + "}";
}

double LatencyProbe::posted()
{
    postedAt_ = clock_();
    waiting_ = true;
    return postedAt_;
}

void LatencyProbe::frame(bool reflectsEvent)
{
    if (!waiting_ || !reflectsEvent) return;
    latencies_.push_back(clock_() - postedAt_);
    waiting_ = false;
}

void LatencyProbe::giveUp()
{
    if (!waiting_) return;
    waiting_ = false;
    ++missed_;
}

} // namespace ns::app
