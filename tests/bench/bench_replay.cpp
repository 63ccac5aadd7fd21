// Replay cost in the console: what ReplayController does per frame and per seek on a recorded
// 10-minute session (600 k samples at 1 kHz): a frame at 8x (the 264 samples since the previous
// frame plus the cursor), and a seek's refill (the 60 s of samples before the new time, decoded).
//   ./build/dev/tests/bench_replay   (NS_BENCH_SECONDS=600 default: the session's length)
#include "bench_result.hpp"
#include "core/session/recorder.hpp"
#include "core/session/replay_cursor.hpp"
#include "core/session/session_reader.hpp"
#include "core/session/synthetic_session.hpp"

#include <benchmark/benchmark.h>
#include <cstdlib>
#include <filesystem>
#include <thread>

using namespace ns;

namespace {

const std::string& sessionFile()
{
    static const std::string path = [] {
        const char* env = std::getenv("NS_BENCH_SECONDS");
        const double seconds = env != nullptr ? std::atof(env) : 600.0;
        const std::string p = (std::filesystem::temp_directory_path() / "ns_bench_replay.nss").string();
        std::error_code ec;
        for (const char* suffix : {"", "-wal", "-shm"})
            std::filesystem::remove(p + suffix, ec);
        SyntheticProcedure proc(SyntheticOptions{seconds, 1000, 5});
        SyntheticSource source(proc, 1000);
        RecorderOptions o;
        o.path = p;
        o.configJson = "{}";
        Recorder rec(o, source, &source);
        bench::require(rec.start());
        while (rec.samplesWritten() < proc.totalSamples() && rec.state() == RecorderState::Recording)
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        rec.stop();
        return p;
    }();
    return path;
}

// A seek: the refill window (60 s) before a time spread over the session.
void BM_SeekRefill60s(benchmark::State& state)
{
    SessionReader reader = bench::valueOf(SessionReader::open(sessionFile()));
    const double end = reader.info().lastSampleTime;
    double t = 60;
    std::size_t n = 0;
    for (auto _ : state) {
        ReplayCursor cursor(reader);
        cursor.seek(t);
        const auto samples = bench::valueOf(reader.samples(std::max(0.0, cursor.time() - 60), cursor.time()));
        n = samples.size();
        benchmark::DoNotOptimize(samples.data());
        t += 97.3;
        if (t > end) t -= end - 60;
    }
    state.counters["samples"] = static_cast<double>(n);
}

// Playing at 8x at 30 Hz: each frame advances 0.264 s and decodes what it passed.
void BM_PlayFrame8x(benchmark::State& state)
{
    SessionReader reader = bench::valueOf(SessionReader::open(sessionFile()));
    ReplayCursor cursor(reader);
    double shown = cursor.time();
    for (auto _ : state) {
        cursor.advance(8 * 0.033);
        if (cursor.atEnd()) cursor.seek(cursor.startTime());
        const auto samples = bench::valueOf(reader.samples(shown, cursor.time()));
        benchmark::DoNotOptimize(samples.data());
        benchmark::DoNotOptimize(cursor.current());
        shown = cursor.time();
    }
}

} // namespace

BENCHMARK(BM_SeekRefill60s)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlayFrame8x)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
