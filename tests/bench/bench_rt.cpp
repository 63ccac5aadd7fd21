// Costs of the real-time hand-offs and self-measurement, and the timing floor of this machine:
// a bare clock_nanosleep loop next to the PeriodicThread runner, at 1 kHz and 4 kHz, without and
// with a spin margin (300 us; at 4 kHz the period is 250 us, so the margin there is 200 us).
// Counters: period error (wake - deadline) percentiles in microseconds.
#include "core/kinematics/rotations.hpp"
#include "core/rig/rig_types.hpp"
#include "core/rt/bare_timer_loop.hpp"
#include "core/rt/loop_stats.hpp"
#include "core/rt/periodic_thread.hpp"
#include "core/rt/snapshot_buffer.hpp"
#include "core/rt/spsc_ring.hpp"

#include <benchmark/benchmark.h>

using namespace ns;

namespace {

struct Sample {
    double time;
    std::array<double, 4> joints;
    std::array<double, 4> legs;
    double depth, force;
    std::uint32_t flags;
};

void setPercentiles(benchmark::State& state, const LoopStatsSummary& s, const RtSetupStatus& st)
{
    state.counters["p50_us"] = s.periodError.p50 * 1e6;
    state.counters["p99_us"] = s.periodError.p99 * 1e6;
    state.counters["p999_us"] = s.periodError.p999 * 1e6;
    state.counters["max_us"] = s.periodError.max * 1e6;
    state.counters["cycles"] = static_cast<double>(s.cycles);
    state.counters["skipped"] = static_cast<double>(s.skippedPeriods);
    state.counters["fifo"] = st.schedFifoGranted ? 1 : 0;
}

double spinFor(double rateHz, double wantedUs)
{
    const double periodUs = 1e6 / rateHz;
    return std::min(wantedUs, periodUs - 50.0) * 1e-6;
}

} // namespace

static void BM_SnapshotWriteRigState(benchmark::State& state)
{
    SnapshotBuffer<RigState> buf;
    RigState s;
    for (auto _ : state) {
        s.time += 1e-3;
        buf.write(s);
        benchmark::ClobberMemory();
    }
    state.counters["bytes"] = sizeof(RigState);
}
BENCHMARK(BM_SnapshotWriteRigState);

static void BM_SnapshotReadRigState(benchmark::State& state)
{
    SnapshotBuffer<RigState> buf;
    RigState s;
    for (auto _ : state) {
        buf.read(s);
        benchmark::DoNotOptimize(s);
    }
}
BENCHMARK(BM_SnapshotReadRigState);

static void BM_SnapshotWriteStatsSummary(benchmark::State& state)
{
    SnapshotBuffer<LoopStatsSummary> buf;
    LoopStatsSummary s;
    for (auto _ : state) {
        s.cycles++;
        buf.write(s);
        benchmark::ClobberMemory();
    }
    state.counters["bytes"] = sizeof(LoopStatsSummary);
}
BENCHMARK(BM_SnapshotWriteStatsSummary);

static void BM_SpscPushPop(benchmark::State& state)
{
    static SpscRing<Sample, 4096> ring;
    Sample in{}, out{};
    for (auto _ : state) {
        in.time += 1e-3;
        ring.push(in);
        ring.pop(out);
        benchmark::DoNotOptimize(out);
    }
}
BENCHMARK(BM_SpscPushPop);

static void BM_LoopStatsRecord(benchmark::State& state)
{
    static LoopStats stats;
    std::int64_t t = 0;
    std::uint64_t i = 0;
    for (auto _ : state) {
        stats.recordCycle(
            {t, t + 20000 + static_cast<std::int64_t>(i % 5000) * 17, t + 90000, 1000000, static_cast<int>(i & 3)});
        t += 1000000;
        ++i;
    }
    benchmark::DoNotOptimize(stats);
}
BENCHMARK(BM_LoopStatsRecord);

static void BM_LoopStatsSummary(benchmark::State& state)
{
    LoopStats stats;
    std::int64_t t = 0;
    for (int i = 0; i < 100000; ++i, t += 1000000)
        stats.recordCycle({t, t + 20000 + (i % 5000) * 17, t + 90000, 1000000, i & 3});
    for (auto _ : state)
        benchmark::DoNotOptimize(stats.summary());
}
BENCHMARK(BM_LoopStatsSummary);

// Args: rate (Hz), requested spin margin (us). 5 s each.
static void BM_BareTimerLoop(benchmark::State& state)
{
    const double rate = static_cast<double>(state.range(0));
    const double spin = spinFor(rate, static_cast<double>(state.range(1)));
    BareTimerLoopResult r;
    for (auto _ : state)
        r = measureBareTimerLoop(1.0 / rate, 5.0, spin, RtRequest{true, 80, false, -1});
    setPercentiles(state, r.stats, r.setup);
    state.counters["spin_us"] = spin * 1e6;
}
BENCHMARK(BM_BareTimerLoop)
    ->Args({1000, 0})
    ->Args({1000, 300})
    ->Args({4000, 0})
    ->Args({4000, 300})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The runner with a minimal cycle (a snapshot write): the loop's own period error, to compare.
static void BM_PeriodicThreadLoop(benchmark::State& state)
{
    const double rate = static_cast<double>(state.range(0));
    PeriodicThreadOptions o;
    o.rateHz = rate;
    o.spinMargin = spinFor(rate, static_cast<double>(state.range(1)));
    o.maxCycles = static_cast<std::uint64_t>(5.0 * rate);
    o.realTime.lockMemory = false;
    SnapshotBuffer<RigState> buf;
    RigState s;
    LoopStatsSummary sum;
    RtSetupStatus st;
    for (auto _ : state) {
        PeriodicThread loop(
            [&](const CycleInfo& info, CycleResult&) {
                s.time = info.time;
                buf.write(s);
            },
            o);
        st = loop.start();
        loop.join();
        sum = loop.stats().summary();
    }
    setPercentiles(state, sum, st);
    state.counters["spin_us"] = o.spinMargin * 1e6;
    state.counters["compute_p99_us"] = sum.computeTime.p99 * 1e6;
    state.counters["misses"] = static_cast<double>(sum.deadlineMisses);
}
BENCHMARK(BM_PeriodicThreadLoop)
    ->Args({1000, 0})
    ->Args({1000, 300})
    ->Args({4000, 0})
    ->Args({4000, 300})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

BENCHMARK_MAIN();
