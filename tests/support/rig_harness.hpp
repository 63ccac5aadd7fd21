#pragma once
// The console's CanopenRig and the simulated rig on the same virtual buses, driven by a
// ManualClock: each cycle is read -> (test's control) -> write -> half a period on the wire ->
// the simulation steps one period -> the other half. Deterministic and faster than real time.
#include "hardware/rig/canopen_rig.hpp"
#include "hardware/sim/sim_rig.hpp"
#include "support/test_support.hpp"
#include "support/verify_ok.hpp"

#include <cmath>
#include <functional>
#include <memory>

namespace ns::test {

inline Json defaultRigConfig()
{
    return parseJsonText(readFile(resourcePath("config/default-rig.json")), "default-rig.json").value();
}

struct RigHarness {
    std::shared_ptr<can::ManualClock> clock = std::make_shared<can::ManualClock>();
    std::unique_ptr<sim::SimRig> sim;
    std::vector<std::unique_ptr<can::VirtualEndpoint>> endpoints;
    std::unique_ptr<rig::CanopenRig> rig;
    double period = 1e-3;
    std::int64_t periodNs = 1'000'000;
    std::function<void()> everyStep; ///< called after each simulated period (fault timing, operator)
    RigState state{};
    std::uint64_t steps = 0;

    explicit RigHarness(const Json& config = defaultRigConfig(), bool bitTiming = true, std::uint64_t seed = 1)
    {
        clock->set(1'000'000'000); // start away from 0, as a monotonic clock does
        sim::SimRigOptions so;
        so.clock = clock;
        so.modelBitTiming = bitTiming;
        so.seed = seed;
        sim = ns::test::valueOf(sim::SimRig::create(config, so));
        endpoints = sim->connectConsole();
        std::vector<can::CanTransport*> t;
        for (auto& e : endpoints)
            t.push_back(e.get());
        period = sim->layout().period;
        periodNs = static_cast<std::int64_t>(std::llround(period * 1e9));
        rig::CanopenRigOptions ro;
        ro.idle = [this] { advance(); };
        rig = std::make_unique<rig::CanopenRig>(sim->layout(), t, *clock, ro);
    }

    /// One period of time: the wire, the simulation, the wire.
    void advance()
    {
        clock->advance(periodNs / 2);
        sim->step(period);
        clock->advance(periodNs - periodNs / 2);
        ++steps;
        if (everyStep) everyStep();
    }
    /// Boot and enable; the error text on failure.
    std::string bootAndActivate()
    {
        if (rig->configure() != RigResult::Ok) return "configure: " + rig->lastError();
        if (rig->activate() != RigResult::Ok) return rig->lastError();
        rig->read(state);
        return {};
    }
    /// A command holding the present positions, no torques.
    RigCommand hold() const
    {
        RigCommand c{};
        c.legTarget = state.legLength;
        c.needleDepthTarget = state.needleDepth;
        return c;
    }
    /// One control cycle with this command (read first, as the loop does).
    RigResult cycle(const RigCommand& c)
    {
        rig->read(state);
        const RigResult r = rig->write(c);
        advance();
        return r;
    }
    /// n cycles with a command computed from the state each time.
    void run(int n, const std::function<RigCommand(const RigState&)>& control)
    {
        for (int i = 0; i < n; ++i) {
            rig->read(state);
            rig->write(control(state));
            advance();
        }
        rig->read(state);
    }
    const NodeHealth& health(RigNode n) const { return state.nodes[static_cast<std::size_t>(n)]; }
    bool inject(const std::string& spec) { return sim->inject(spec).ok(); }
};

} // namespace ns::test
