// CAN transport and trace costs on the host: frames per second through the loopback transport
// (between endpoints, as between the console and `needlesteer rig-sim`), candump encode/decode
// per frame, and what tracing adds to the real-time send path.
#include "hardware/can/candump_log.hpp"
#include "hardware/can/loopback_transport.hpp"
#include "hardware/can/tracing_transport.hpp"

#include <benchmark/benchmark.h>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <vector>

using namespace ns::can;

namespace {

std::string benchDir()
{
    static const std::string dir = [] {
        char tmpl[] = "/tmp/needlesteer-bench-XXXXXX";
        const char* d = ::mkdtemp(tmpl);
        return std::string(d ? d : "/tmp");
    }();
    return dir;
}

CanFrame pdo()
{
    return CanFrame::make(0x191, {0x37, 0x02, 0x10, 0x27, 0x00, 0x00});
}

CanFrame fd64()
{
    CanFrame f;
    f.id = 0x215;
    f.fd = f.brs = true;
    f.len = 64;
    for (int i = 0; i < 64; ++i)
        f.data[i] = static_cast<std::uint8_t>(i * 13);
    return f;
}

void openBus(std::vector<std::unique_ptr<LoopbackTransport>>& eps, const char* bus, int n)
{
    for (int i = 0; i < n; ++i) {
        eps.push_back(std::make_unique<LoopbackTransport>());
        if (!eps.back()->open(bus, {.directory = benchDir()}).ok()) std::abort();
    }
    eps[0]->refreshPeers();
}

/// One frame out, the same frame in at the peer: the latency-bound path, per frame.
void BM_LoopbackSendReceive(benchmark::State& state)
{
    std::vector<std::unique_ptr<LoopbackTransport>> eps;
    openBus(eps, "bench-pair", 2);
    const CanFrame f = pdo();
    CanFrame got;
    for (auto _ : state) {
        eps[0]->send(f);
        while (!eps[1]->receive(got)) {
        }
        benchmark::DoNotOptimize(got);
    }
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_LoopbackSendReceive)->UseRealTime();

/// A 1 ms cycle's worth on the slave bus (SYNC + 5 RPDOs + 6 TPDOs = 12 frames) sent, then read.
void BM_LoopbackCycleBurst(benchmark::State& state)
{
    std::vector<std::unique_ptr<LoopbackTransport>> eps;
    openBus(eps, "bench-burst", 2);
    const CanFrame f = pdo();
    CanFrame got;
    for (auto _ : state) {
        for (int i = 0; i < 12; ++i)
            eps[0]->send(f);
        for (int i = 0; i < 12; ++i)
            while (!eps[1]->receive(got)) {
            }
    }
    state.SetItemsProcessed(state.iterations() * 12);
    if (eps[1]->stats().rxDropped) state.SkipWithError("frames dropped");
}
BENCHMARK(BM_LoopbackCycleBurst)->UseRealTime();

/// One sender, N listeners (one sendmmsg call per frame): frames sent per second.
void BM_LoopbackFanOut(benchmark::State& state)
{
    const int listeners = static_cast<int>(state.range(0));
    std::vector<std::unique_ptr<LoopbackTransport>> eps;
    openBus(eps, ("bench-fan-" + std::to_string(listeners)).c_str(), listeners + 1);
    const CanFrame f = pdo();
    CanFrame got;
    for (auto _ : state) {
        eps[0]->send(f);
        for (int i = 1; i <= listeners; ++i)
            while (!eps[i]->receive(got)) {
            }
    }
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_LoopbackFanOut)->Arg(1)->Arg(3)->UseRealTime();

void BM_CandumpFormat(benchmark::State& state)
{
    const CanFrame f = state.range(0) ? fd64() : pdo();
    char buf[kMaxCandumpLine];
    std::int64_t t = 1699999999123456000LL;
    for (auto _ : state) {
        t += 1000;
        benchmark::DoNotOptimize(formatCandumpLine(f, "vcan-slave", t, TraceDirection::Rx, buf, sizeof buf));
    }
    state.SetItemsProcessed(state.iterations());
    state.SetLabel(state.range(0) ? "FD 64 B" : "classic 6 B");
}
BENCHMARK(BM_CandumpFormat)->Arg(0)->Arg(1);

void BM_CandumpParse(benchmark::State& state)
{
    const CanFrame f = state.range(0) ? fd64() : pdo();
    const std::string line = toCandumpLine(f, "vcan-slave", 1699999999123456000LL, TraceDirection::Rx);
    TraceRecord r;
    for (auto _ : state) {
        benchmark::DoNotOptimize(parseCandumpLine(line, r));
        benchmark::DoNotOptimize(r);
    }
    state.SetItemsProcessed(state.iterations());
    state.SetLabel(state.range(0) ? "FD 64 B" : "classic 6 B");
}
BENCHMARK(BM_CandumpParse)->Arg(0)->Arg(1);

/// A transport that does nothing: isolates what the tracing decorator costs on send().
class NullTransport final : public CanTransport {
public:
    SendResult send(const CanFrame&) override { return SendResult::Ok; }
    bool receive(CanFrame&) override { return false; }
    void setFilters(std::span<const CanFilter>) override {}
    void setErrorMask(std::uint32_t) override {}
    TransportStats stats() const override { return {}; }
    std::string name() const override { return "null"; }
};

void BM_TracingSendOverhead(benchmark::State& state)
{
    NullTransport inner;
    const std::string path = benchDir() + "/trace.log";
    TracingOptions o;
    o.ringCapacity = 1 << 16;
    auto made = TracingTransport::create(inner, path, o);
    if (!made) {
        state.SkipWithError(made.error().message().c_str());
        return;
    }
    TracingTransport& t = **made;
    const CanFrame f = pdo();
    for (auto _ : state)
        benchmark::DoNotOptimize(t.send(f));
    t.close();
    const TraceStats s = t.traceStats();
    state.counters["overflow"] = static_cast<double>(s.overflow);
    state.counters["written"] = static_cast<double>(s.written);
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_TracingSendOverhead);

} // namespace

int main(int argc, char** argv)
{
    benchmark::Initialize(&argc, argv);
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    std::filesystem::remove_all(benchDir());
    return 0;
}
