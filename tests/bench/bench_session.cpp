// Session recording cost: one hour of 1 kHz samples (3.6 M) recorded as fast as the recorder
// drains a ring fed by a producer thread; reports the file size per hour, the recorder thread's
// CPU time per recorded hour as % of one core at 1 kHz real time, the drain rate relative to the
// 1000 samples/s of the loop, and the ring overflows of a producer at real-time pace.
//   ./build/dev/tests/bench_session [--benchmark_filter=...]   (NS_BENCH_SECONDS=3600 default)
#include "bench_result.hpp"
#include "core/session/recorder.hpp"
#include "core/session/sample_codec.hpp"
#include "core/session/session_reader.hpp"
#include "core/session/synthetic_session.hpp"
#include "tests/support/test_rings.hpp"

#include <benchmark/benchmark.h>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <thread>

using namespace ns;

namespace {

std::string tempPath(const char* name)
{
    return (std::filesystem::temp_directory_path() / (std::string("ns_bench_") + name)).string();
}

double benchSeconds()
{
    const char* env = std::getenv("NS_BENCH_SECONDS");
    return env != nullptr ? std::atof(env) : 3600.0;
}

void removeSession(const std::string& path)
{
    std::error_code ec;
    for (const char* suffix : {"", "-wal", "-shm"})
        std::filesystem::remove(path + suffix, ec);
}

// Accelerated hour: the producer pushes as fast as the ring has room (waiting is not an overflow).
void BM_RecordAcceleratedHour(benchmark::State& state)
{
    const double seconds = benchSeconds();
    const std::string path = tempPath("hour.nss");
    for (auto _ : state) {
        removeSession(path);
        auto rings = std::make_unique<test::TestRings<16384>>();
        SyntheticProcedure proc(SyntheticOptions{seconds, 1000, 11});
        RecorderOptions o;
        o.path = path;
        o.configJson = "{}";
        o.zlibLevel = static_cast<int>(state.range(0));
        Recorder rec(o, *rings, rings.get());
        const auto wall0 = std::chrono::steady_clock::now();
        bench::require(rec.start());
        std::vector<SessionEvent> ev(16);
        while (!proc.done()) {
            test::pushWaiting(rings->samples, proc.next());
            for (std::size_t n = proc.popEvents(ev), i = 0; i < n; ++i)
                test::pushWaiting(rings->events, ev[i]);
        }
        rec.stop();
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
        const RecorderStatus st = rec.status();
        const double bytes = static_cast<double>(std::filesystem::file_size(path));
        const double hours = seconds / 3600.0;
        state.counters["MB_per_hour"] = bytes / 1e6 / hours;
        state.counters["bytes_per_sample"] = bytes / static_cast<double>(st.samplesWritten);
        state.counters["recorder_cpu_s"] = st.cpuTime;
        state.counters["cpu_pct_of_core_at_1kHz"] = 100.0 * st.cpuTime / seconds;
        state.counters["drain_x_realtime"] = static_cast<double>(st.samplesWritten) / wall / 1000.0;
        state.counters["samples"] = static_cast<double>(st.samplesWritten);
        state.counters["dropped"] = static_cast<double>(st.samplesDiscarded + rings->samples.overflowCount());
        if (st.state != RecorderState::Stopped || st.samplesWritten != proc.totalSamples()) {
            state.SkipWithError(("recording incomplete: " + st.message).c_str());
        }
    }
    removeSession(path);
}
BENCHMARK(BM_RecordAcceleratedHour)->Arg(6)->Arg(1)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

// Real-time pace: 1 kHz for a few seconds into a small ring (256 samples = 256 ms); counts overflows.
void BM_RealTimeProducerOverflows(benchmark::State& state)
{
    const std::string path = tempPath("rt.nss");
    const int seconds = static_cast<int>(state.range(0));
    for (auto _ : state) {
        removeSession(path);
        auto rings = std::make_unique<test::TestRings<256>>();
        SyntheticProcedure proc(SyntheticOptions{static_cast<double>(seconds), 1000, 2});
        RecorderOptions o;
        o.path = path;
        o.configJson = "{}";
        Recorder rec(o, *rings, rings.get());
        bench::require(rec.start());
        timespec next{};
        clock_gettime(CLOCK_MONOTONIC, &next);
        std::vector<SessionEvent> ev(16);
        while (!proc.done()) {
            next.tv_nsec += 1000000;
            if (next.tv_nsec >= 1000000000) {
                next.tv_nsec -= 1000000000;
                ++next.tv_sec;
            }
            clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
            rings->samples.push(proc.next());
            for (std::size_t n = proc.popEvents(ev), i = 0; i < n; ++i)
                rings->events.push(ev[i]);
        }
        rec.stop();
        const RecorderStatus st = rec.status();
        state.counters["overflows"] = static_cast<double>(rings->overflowCount());
        state.counters["samples"] = static_cast<double>(st.samplesWritten);
        state.counters["recorder_cpu_pct_of_core"] = 100.0 * st.cpuTime / seconds;
        state.counters["commits_per_s"] = static_cast<double>(st.commits) / seconds;
    }
    removeSession(path);
}
BENCHMARK(BM_RealTimeProducerOverflows)->Arg(5)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

// Decode speed (replay, export): samples per second read back.
void BM_ReadBack(benchmark::State& state)
{
    const std::string path = tempPath("read.nss");
    removeSession(path);
    {
        SyntheticProcedure proc(SyntheticOptions{60, 1000, 4});
        SyntheticSource src(proc, 1000);
        RecorderOptions o;
        o.path = path;
        Recorder rec(o, src, &src);
        bench::require(rec.start());
        // The generator belongs to the recorder thread now: watch the recorder's atomic count.
        while (rec.samplesWritten() < proc.totalSamples() && rec.state() == RecorderState::Recording)
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        rec.stop();
    }
    SessionReader reader = bench::valueOf(SessionReader::open(path));
    std::size_t n = 0;
    for (auto _ : state) {
        bench::require(reader.forEachBlock([&](std::span<const ControlSample> s) { n += s.size(); }));
    }
    state.SetItemsProcessed(static_cast<std::int64_t>(n));
    removeSession(path);
}
BENCHMARK(BM_ReadBack)->Unit(benchmark::kMillisecond);

} // namespace

BENCHMARK_MAIN();
