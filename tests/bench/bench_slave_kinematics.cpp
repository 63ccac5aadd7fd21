// Per-cycle cost of the slave kinematics and the phantom model (1 kHz budget: 1 ms).
#include "core/kinematics/slave_kinematics.hpp"
#include "hardware/sim/tissue_model.hpp"

#include <benchmark/benchmark.h>

using namespace ns;

namespace {

SlavePose pose(double t)
{
    SlavePose p;
    p.mu = Vec3(deg2rad(15) * std::sin(0.8 * t), deg2rad(12) * std::cos(0.6 * t), deg2rad(25) * std::sin(1.1 * t));
    p.d = 0.080 + 0.008 * std::sin(2.0 * t);
    return p;
}

void BM_SlaveInverse(benchmark::State& state)
{
    const SlaveGeometry g = SlaveGeometry::defaults();
    int k = 0;
    for (auto _ : state)
        benchmark::DoNotOptimize(solveSlaveInverse(g, pose(1e-3 * k++)));
}
BENCHMARK(BM_SlaveInverse);

void BM_SlaveForwardWarm(benchmark::State& state)
{
    // A 1 kHz trajectory, warm-started from the previous cycle as the control loop does.
    const SlaveGeometry g = SlaveGeometry::defaults();
    std::vector<Vec4> legs;
    for (int k = 0; k < 4096; ++k)
        legs.push_back(solveSlaveInverse(g, pose(1e-3 * k)).legs);
    SlaveFkState fk;
    std::size_t k = 0;
    for (auto _ : state)
        benchmark::DoNotOptimize(solveSlaveForward(g, legs[k++ & 4095], fk));
}
BENCHMARK(BM_SlaveForwardWarm);

void BM_SlaveForwardFromHome(benchmark::State& state)
{
    const SlaveGeometry g = SlaveGeometry::defaults();
    const Vec4 legs = solveSlaveInverse(g, pose(1.3)).legs;
    for (auto _ : state) {
        SlaveFkState fk;
        benchmark::DoNotOptimize(solveSlaveForward(g, legs, fk));
    }
}
BENCHMARK(BM_SlaveForwardFromHome);

void BM_SlaveJacobianCondition(benchmark::State& state)
{
    const SlaveGeometry g = SlaveGeometry::defaults();
    const SlavePose p = pose(0.7);
    for (auto _ : state)
        benchmark::DoNotOptimize(slaveConditionNumber(g, slaveJacobian(g, p)));
}
BENCHMARK(BM_SlaveJacobianCondition);

void BM_TissueStep(benchmark::State& state)
{
    sim::TissueModel model;
    const Vec3 axis(0.05, 0.02, -1);
    int k = 0;
    for (auto _ : state) {
        // 0..60 mm at 5 mm/s, then start over.
        if (k == 12000) {
            model.reset();
            k = 0;
        }
        benchmark::DoNotOptimize(model.step(Vec3::Zero(), axis, -0.001 + 5e-6 * k++, 0.005, 1e-3));
    }
}
BENCHMARK(BM_TissueStep);

} // namespace

BENCHMARK_MAIN();
