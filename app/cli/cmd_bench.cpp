// needlesteer bench-loop: the control loop's own timing on the simulated rig, in real time, next
// to a bare clock_nanosleep loop measured in the same run (ARCHITECTURE.md, "Know the floor").
#include "app/cli/cli_common.hpp"
#include "app/cli/cli_options.hpp"
#include "core/rt/bare_timer_loop.hpp"
#include "hardware/sim/sim_stack.hpp"

#include <chrono>
#include <cmath>
#include <thread>

namespace ns::cli {
namespace {

Json percentilesUs(const Percentiles& p)
{
    return {{"p50", tidy(p.p50 * 1e6)},
            {"p99", tidy(p.p99 * 1e6)},
            {"p999", tidy(p.p999 * 1e6)},
            {"max", tidy(p.max * 1e6)},
            {"mean", tidy(p.mean * 1e6)}};
}

double number(const Options& o, const std::string& name, double fallback, double min, double max)
{
    return numberOption(o, name, min, max).value_or(fallback);
}

int runBenchLoop(CommandContext& ctx)
{
    const Options o = parseOptions(ctx.args, {"--config", "--seconds", "--speed", "--spin-margin-us"}, {"--json"});
    if (!o.positional.empty()) throw UsageError("unexpected argument '" + o.positional.front() + "'");
    const Json config = loadConfigJson(o);
    const double seconds = number(o, "--seconds", 10, 0.5, 3600);
    sim::SimStackOptions so;
    so.timeMode = LoopTimeMode::RealTime;
    so.speed = number(o, "--speed", 1, 0.1, 4);
    so.spinMargin = o.has("--spin-margin-us") ? number(o, "--spin-margin-us", 0, 0, 2000) * 1e-6 : -1;
    sim::SimStack stack(config, so);
    if (const Status booted = stack.boot(); !booted.ok()) {
        ctx.err << "needlesteer bench-loop: " << booted.error().message() << "\n";
        return kExitRefused;
    }
    // An operator engaged in Align, moving the master slowly (the FK and IK work every cycle).
    bool engaged = false;
    const double handle = stack.simRig().groundTruth().handlePosition;
    stack.setWorldHook([&](double t) {
        if (!engaged && t > 0.05) {
            stack.loop().sendCommand({OperatorAction::Engage});
            engaged = true;
        }
        const double a = deg2rad(10) * std::sin(0.5 * t);
        stack.simRig().virtualOperator().setTargetPose(Vec3(a, 0.5 * a, 0), handle);
    });
    const RtSetupStatus rt = stack.start();
    if (rt.warning[0] != '\0') ctx.err << "needlesteer bench-loop: " << rt.warning.data() << "\n";
    const auto wallSeconds = seconds;
    std::this_thread::sleep_for(std::chrono::duration<double>(wallSeconds));
    stack.stop();
    const LoopStatsSummary ls = stack.loop().stats().summary();
    const double period = stack.period() / so.speed;
    const BareTimerLoopResult bare = measureBareTimerLoop(period, seconds, so.spinMargin >= 0 ? so.spinMargin : 0);
    Json out{
        {"rate_hz", tidy(1.0 / period)},
        {"seconds", seconds},
        {"cycles", ls.cycles},
        {"deadline_misses", ls.deadlineMisses},
        {"final_state", toString(stack.cycle().supervisor().state())},
        {"sched_fifo", rt.schedFifoGranted},
        {"loop", {{"period_error_us", percentilesUs(ls.periodError)}, {"compute_us", percentilesUs(ls.computeTime)}}},
        {"bare_timer_loop",
         {{"period_error_us", percentilesUs(bare.stats.periodError)}, {"deadline_misses", bare.stats.deadlineMisses}}}};
    ctx.out << (o.has("--json") ? out.dump() : out.dump(2)) << "\n";
    return kExitOk;
}

const CommandRegistration kBenchLoop{
    Command{"bench-loop", "measure the control loop's timing on the simulated rig, beside a bare timer loop",
            "usage: needlesteer bench-loop [--seconds S] [--speed N] [--spin-margin-us U] [--config FILE] [--json]\n\n"
            "Runs the real-time loop (1 kHz x N) on the simulated rig for S seconds (default 10) with an\n"
            "engaged operator moving the master, then a bare clock_nanosleep loop at the same period for as\n"
            "long, and prints both period-error percentiles (us) and the loop's compute time per cycle. The\n"
            "loop's own overhead is the difference between the two. Compute time includes the simulated\n"
            "rig's stepping, which runs on the loop thread in this mode.\n",
            runBenchLoop}};

} // namespace
} // namespace ns::cli
