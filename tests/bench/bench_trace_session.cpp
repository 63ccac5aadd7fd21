// Rebuilding a session from CAN traces (hardware/rig/trace_session): a teleoperated run of the
// simulated stack (NS_BENCH_SECONDS simulated seconds, default 13, as long as the target-tracking
// scenario) traces both buses once; then
//   BM_ParseAndMerge     reads and merges the two candump files (no decoding),
//   BM_DecodeAndRebuild  feeds the records, already in memory, through the rebuild (manager,
//                        fillRigState, decodeRigCommand, master and slave FK) without a file,
//   BM_RebuildSession    the whole `session from-trace`: files in, session database out.
// Counters: records/s, samples/s and the simulated seconds rebuilt per wall second.
//   ./build/dev/tests/bench_trace_session [--benchmark_filter=...]
#include "bench_result.hpp"
#include "core/config/json_reader.hpp"
#include "hardware/rig/trace_session.hpp"
#include "hardware/sim/sim_stack.hpp"

#include <benchmark/benchmark.h>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

using namespace ns;

namespace {

struct Traces {
    std::vector<std::string> paths;
    Json config;
    double seconds = 0;
    std::vector<can::TraceRecord> records;
};

const Traces& traces()
{
    static const Traces t = [] {
        Traces r;
        const char* env = std::getenv("NS_BENCH_SECONDS");
        r.seconds = env ? std::atof(env) : 13.0;
        const std::string cfg = std::string(NEEDLESTEER_SOURCE_DIR) + "/resources/config/default-rig.json";
        std::ifstream in(cfg);
        std::stringstream ss;
        ss << in.rdbuf();
        r.config = parseJsonText(ss.str(), cfg).value();
        const auto dir = std::filesystem::temp_directory_path() / "ns_bench_trace";
        std::filesystem::create_directories(dir);
        sim::SimStackOptions so;
        so.tracePath = (dir / "T.log").string();
        so.realTimeScheduling = false;
        {
            auto made = sim::SimStack::create(r.config, so);
            if (!made) std::abort();
            sim::SimStack& stack = **made;
            if (!stack.boot()) std::abort();
            const double h0 = stack.simRig().groundTruth().handlePosition;
            int phase = 0;
            stack.setWorldHook([&](double t) {
                if (phase == 0 && t > 0.35) {
                    stack.loop().sendCommand({OperatorAction::Engage, 0, {}});
                    phase = 1;
                }
                stack.simRig().virtualOperator().setTargetPose(
                    Vec3(0.08 * std::sin(0.7 * t), 0.05 * std::sin(1.1 * t), 0.0), h0);
                if (t >= r.seconds) stack.loop().requestStop();
            });
            stack.start();
            stack.loop().join();
            for (auto* tr : stack.traces()) {
                tr->close();
                r.paths.push_back(tr->path());
            }
        }
        const Status merged =
            rig::mergeCandumpFiles(r.paths, [&](const can::TraceRecord& rec) { r.records.push_back(rec); });
        if (!merged) throw std::runtime_error(merged.error().message());
        return r;
    }();
    return t;
}

void BM_ParseAndMerge(benchmark::State& state)
{
    const Traces& t = traces();
    std::uint64_t n = 0;
    for (auto _ : state) {
        n = 0;
        if (!rig::mergeCandumpFiles(t.paths, [&](const can::TraceRecord&) { ++n; }))
            state.SkipWithError("merge failed");
        benchmark::DoNotOptimize(n);
    }
    state.counters["records/s"] =
        benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_ParseAndMerge)->Unit(benchmark::kMillisecond);

void BM_DecodeAndRebuild(benchmark::State& state)
{
    const Traces& t = traces();
    std::uint64_t samples = 0;
    for (auto _ : state) {
        samples = 0;
        const auto rb = bench::valueOf(rig::TraceRebuilder::create(
            t.config, [&](const ControlSample&) { ++samples; }, [](const SessionEvent&) {}));
        for (const auto& r : t.records)
            rb->feed(r);
        rb->finish();
    }
    state.counters["records/s"] =
        benchmark::Counter(static_cast<double>(t.records.size()), benchmark::Counter::kIsIterationInvariantRate);
    state.counters["samples/s"] =
        benchmark::Counter(static_cast<double>(samples), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_DecodeAndRebuild)->Unit(benchmark::kMillisecond);

void BM_RebuildSession(benchmark::State& state)
{
    const Traces& t = traces();
    const std::string out = (std::filesystem::temp_directory_path() / "ns_bench_trace" / "R.db").string();
    rig::TraceRebuildReport rep;
    for (auto _ : state) {
        rig::TraceSessionOptions o;
        o.outPath = out;
        o.overwrite = true;
        o.configText = t.config.dump();
        rep = bench::valueOf(rig::rebuildSessionFromTraces(t.paths, t.config, o));
    }
    state.counters["records"] = static_cast<double>(rep.records);
    state.counters["samples"] = static_cast<double>(rep.samples);
    state.counters["sim_s_per_s"] = benchmark::Counter(rep.duration, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_RebuildSession)->Unit(benchmark::kMillisecond);

} // namespace

BENCHMARK_MAIN();
