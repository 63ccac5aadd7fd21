// The in-process CAN bus and the CANopen cycle: frames per second through the virtual bus (with
// and without the bit-rate model), one control cycle's PDO encode/decode, the console's whole
// CANopen cycle (CanopenRig read + write) against the simulated rig, and the simulation's step.
#include "hardware/can/virtual_bus.hpp"
#include "hardware/canopen/canopen_codec.hpp"
#include "hardware/rig/canopen_rig.hpp"
#include "hardware/sim/sim_rig.hpp"

#include <benchmark/benchmark.h>
#include <cstdlib>
#include <fstream>
#include <sstream>

using namespace ns;
using namespace ns::canopen;
using ns::can::CanFrame;

namespace {

Json defaultConfig()
{
    std::ifstream in(std::string(NEEDLESTEER_RESOURCE_DIR) + "/config/default-rig.json");
    std::ostringstream ss;
    ss << in.rdbuf();
    return parseJsonText(ss.str(), "default-rig.json").value();
}

/// Send a batch, receive it on the other endpoint: frames per second end to end.
void BM_VirtualBusFrames(benchmark::State& state)
{
    const int batch = static_cast<int>(state.range(0));
    auto bus = can::VirtualBus::create("bench", {}, nullptr, 4096);
    auto a = bus->connect("a"), b = bus->connect("b");
    const CanFrame f = encodeDriveTpdo(0x11, {0x0637, 123456});
    CanFrame r;
    for (auto _ : state) {
        for (int i = 0; i < batch; ++i)
            a->send(f);
        int got = 0;
        while (b->receive(r))
            ++got;
        benchmark::DoNotOptimize(got);
    }
    state.SetItemsProcessed(state.iterations() * batch);
}
BENCHMARK(BM_VirtualBusFrames)->Arg(1)->Arg(11)->Arg(64);

/// The same with three receivers (console + two sniffers): the fan-out cost.
void BM_VirtualBusFanOut(benchmark::State& state)
{
    auto bus = can::VirtualBus::create("bench", {}, nullptr, 4096);
    auto a = bus->connect("a"), b = bus->connect("b"), c = bus->connect("c"), d = bus->connect("d");
    const CanFrame f = encodeDriveTpdo(0x11, {0x0637, 123456});
    CanFrame r;
    for (auto _ : state) {
        for (int i = 0; i < 11; ++i)
            a->send(f);
        for (auto* ep : {b.get(), c.get(), d.get()})
            while (ep->receive(r)) {
            }
    }
    state.SetItemsProcessed(state.iterations() * 11);
}
BENCHMARK(BM_VirtualBusFanOut);

/// With the bit-rate model on a ManualClock: frames wait for their wire time (FD, BRS, 6 bytes).
void BM_VirtualBusBitTiming(benchmark::State& state)
{
    auto clock = std::make_shared<can::ManualClock>();
    auto bus = can::VirtualBus::create("bench", can::BitTiming{true, 1e6, 5e6}, clock, 4096);
    auto a = bus->connect("a"), b = bus->connect("b");
    CanFrame f = encodeDriveTpdo(0x11, {0x0637, 123456});
    f.fd = f.brs = true;
    CanFrame r;
    for (auto _ : state) {
        for (int i = 0; i < 11; ++i)
            a->send(f);
        clock->advance(1'000'000);
        while (b->receive(r)) {
        }
    }
    state.SetItemsProcessed(state.iterations() * 11);
}
BENCHMARK(BM_VirtualBusBitTiming);

/// One cycle of the protocol: encode 9 drive RPDOs (5 CST, 4 CSP + needle as CSP), decode
/// 10 drive TPDOs and the force TPDO.
void BM_PdoEncodeDecodeCycle(benchmark::State& state)
{
    std::array<CanFrame, 11> tpdos;
    for (std::uint8_t i = 0; i < 10; ++i)
        tpdos[i] = encodeDriveTpdo(static_cast<std::uint8_t>(i < 5 ? 1 + i : 0x11 + i - 5), {0x0637, 1000 * i});
    tpdos[10] = encodeForceTpdo(0x16, {1234, 0x2A00});
    std::array<CanFrame, 10> out;
    std::int64_t sum = 0;
    for (auto _ : state) {
        for (std::uint8_t i = 0; i < 5; ++i)
            out[i] = encodeCstRpdo(static_cast<std::uint8_t>(1 + i), {0x000F, static_cast<std::int16_t>(i * 10)});
        for (std::uint8_t i = 0; i < 5; ++i)
            out[5 + i] = encodeCspRpdo(static_cast<std::uint8_t>(0x11 + i), {0x000F, 86000 + i});
        for (std::size_t i = 0; i < 10; ++i) {
            DriveFeedback fb;
            decodeDriveTpdo(tpdos[i], fb);
            sum += fb.positionActual + (decodeStatusword(fb.statusword) == Cia402State::OperationEnabled ? 1 : 0);
        }
        ForceSample fs;
        decodeForceTpdo(tpdos[10], fs);
        sum += fs.forceMilliNewton;
        benchmark::DoNotOptimize(out);
        benchmark::DoNotOptimize(sum);
    }
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PdoEncodeDecodeCycle);

struct Bench {
    std::shared_ptr<can::ManualClock> clock = std::make_shared<can::ManualClock>();
    std::unique_ptr<sim::SimRig> sim;
    std::vector<std::unique_ptr<can::VirtualEndpoint>> eps;
    std::unique_ptr<rig::CanopenRig> rig;
    Bench()
    {
        sim::SimRigOptions o;
        o.clock = clock;
        auto made = sim::SimRig::create(defaultConfig(), o);
        if (!made) std::abort();
        sim = std::move(*made);
        eps = sim->connectConsole();
        rig::CanopenRigOptions ro;
        ro.idle = [this] { advance(); };
        rig = std::make_unique<rig::CanopenRig>(
            sim->layout(), std::vector<can::CanTransport*>{eps[0].get(), eps[1].get()}, *clock, ro);
        if (rig->configure() != RigResult::Ok || rig->activate() != RigResult::Ok)
            throw std::runtime_error(rig->lastError());
    }
    void advance()
    {
        clock->advance(500'000);
        sim->step(1e-3);
        clock->advance(500'000);
    }
};

/// The console's CANopen work per cycle: read() (drain and decode 11 TPDOs + heartbeats) and
/// write() (10 RPDOs, SYNC on both buses, the heartbeat when due). The simulation's step is
/// excluded from the timing.
void BM_CanopenRigCycle(benchmark::State& state)
{
    Bench b;
    RigState s{};
    b.rig->read(s);
    RigCommand c{};
    c.legTarget = s.legLength;
    for (auto _ : state) {
        b.rig->read(s);
        b.rig->write(c);
        state.PauseTiming();
        b.advance();
        state.ResumeTiming();
    }
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CanopenRigCycle);

/// The simulation's step: 11 nodes' frames and timers, drive and master dynamics (with master
/// IK), slave FK, the phantom and the sensor.
void BM_SimRigStep(benchmark::State& state)
{
    Bench b;
    RigState s{};
    b.rig->read(s);
    RigCommand c{};
    c.legTarget = s.legLength;
    for (auto _ : state) {
        state.PauseTiming();
        b.rig->read(s);
        b.rig->write(c);
        b.clock->advance(500'000);
        state.ResumeTiming();
        b.sim->step(1e-3);
        state.PauseTiming();
        b.clock->advance(500'000);
        state.ResumeTiming();
    }
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SimRigStep);

} // namespace

BENCHMARK_MAIN();
