// needlesteer rig-sim: the simulated rig as its own process (on the loopback transport between
// processes), or in-process with the console on virtual buses. needlesteer rig-check: boots the
// rig over the loopback transport as the console would, prints the node states, exits 0 when
// every node is operational and every drive enabled.
#include "app/cli/cli_common.hpp"
#include "app/cli/cli_options.hpp"
#include "hardware/can/loopback_transport.hpp"
#include "hardware/can/tracing_transport.hpp"
#include "hardware/rig/canopen_rig.hpp"
#include "hardware/sim/operator_script.hpp"
#include "hardware/sim/sim_rig.hpp"
#include "hardware/sim/sim_stack.hpp"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

namespace ns::cli {
namespace {

std::atomic<bool> gStop{false};
extern "C" void onSignal(int)
{
    gStop.store(true);
}

void installSignals()
{
    struct sigaction sa {};
    sa.sa_handler = onSignal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
}

double parseSeconds(const Options& o, const std::string& name, double fallback)
{
    return numberOption(o, name, 0, 1e9).value_or(fallback);
}

struct TimedFault {
    double at = 0;
    std::string spec;
    sim::SimFault fault; ///< parsed once the rig exists (resolveFaults), before the run starts
    bool done = false;
};

std::vector<TimedFault> parseFaults(const Options& o)
{
    std::vector<TimedFault> out;
    for (const auto& f : o.all("--fault")) {
        const TimedSpec ts = parseTimedSpec("--fault", f, 1e9, false);
        TimedFault t;
        t.spec = ts.spec;
        t.at = ts.at;
        out.push_back(t);
    }
    return out;
}

sim::OperatorScript loadScript(const Options& o)
{
    const auto path = o.value("--operator");
    if (!path) return {};
    // A FIFO would block the open until a writer comes (the run hung); a directory read as empty.
    std::error_code ec;
    const auto kind = std::filesystem::status(*path, ec).type();
    if (kind == std::filesystem::file_type::not_found) throw InputRefused(Error{*path, "no such operator script"});
    if (kind != std::filesystem::file_type::regular) {
        const char* what = kind == std::filesystem::file_type::directory ? "a directory"
                           : kind == std::filesystem::file_type::fifo    ? "a named pipe (FIFO)"
                                                                         : "not a regular file";
        throw InputRefused(Error{*path, std::string("is not a regular file but ") + what +
                                            " (an operator script is a text file: save a pipe to one first)"});
    }
    std::ifstream in(*path);
    if (!in) throw InputRefused(Error{*path, "cannot open the operator script"});
    std::ostringstream ss;
    ss << in.rdbuf();
    return valueOrRefuse(sim::OperatorScript::parse(ss.str(), *path));
}

/// Every --fault parsed against the rig's configuration before anything runs: a bad spec is a
/// usage error at the start, not when its time comes.
void resolveFaults(const sim::SimRig& rig, std::vector<TimedFault>& faults)
{
    for (auto& f : faults) {
        Result<sim::SimFault> parsed = rig.parseFault(f.spec);
        if (!parsed.ok()) throw UsageError("--fault " + parsed.error().message());
        f.fault = std::move(*parsed);
    }
}

void applyFaults(sim::SimRig& rig, std::vector<TimedFault>& faults, double t, std::ostream& out)
{
    for (auto& f : faults) {
        if (f.done || t < f.at) continue;
        f.done = true;
        rig.apply(f.fault);
        out << Json{{"event", "fault"}, {"time_s", tidy(t)}, {"spec", f.spec}}.dump() << "\n" << std::flush;
    }
}

Json nodeTable(const RigState& s, const rig::RigLayout& layout)
{
    Json nodes = Json::array();
    for (std::size_t i = 0; i < kRigNodeCount; ++i) {
        const auto& h = s.nodes[i];
        const auto& n = layout.nodes[i];
        char id[8];
        std::snprintf(id, sizeof id, "0x%02X", n.id);
        nodes.push_back({{"node", n.name},
                         {"id", id},
                         {"bus", layout.buses[static_cast<std::size_t>(n.bus)].name},
                         {"nmt", toString(h.nmt)},
                         {"drive", toString(h.drive)},
                         {"heartbeat_ok", h.heartbeatOk},
                         {"heartbeat_age_ms", tidy(h.heartbeatAge * 1e3)},
                         {"pdo_stale", h.pdoStale},
                         {"emcy_code", h.lastEmcyCode},
                         {"emcy_count", h.emcyCount}});
    }
    return nodes;
}

bool allHealthy(const RigState& s, const rig::RigLayout& layout)
{
    for (std::size_t i = 0; i < kRigNodeCount; ++i) {
        const auto& h = s.nodes[i];
        if (h.nmt != NmtState::Operational || !h.heartbeatOk || h.pdoStale) return false;
        if (h.drive != DriveState::OperationEnabled) return false; // the sensor reports OperationEnabled when fine
        (void)layout;
    }
    return true;
}

Json statisticsJson(const rig::RigStatistics& st)
{
    Json malformed = Json::object();
    for (std::size_t k = 0; k < canopen::kMalformedKindCount; ++k)
        malformed[canopen::toString(static_cast<canopen::MalformedKind>(k))] = st.malformed[k];
    return {
        {"frames_in", st.framesIn},         {"frames_out", st.framesOut},   {"send_failures", st.sendFailures},
        {"malformed", malformed},           {"sdo_aborts", st.sdoAborts},   {"sdo_timeouts", st.sdoTimeouts},
        {"boot_attempts", st.bootAttempts}, {"emcy_frames", st.emcyFrames}, {"heartbeat_losses", st.heartbeatLosses}};
}

/// A command that holds the rig where it is (CSP targets = positions read, no torque).
RigCommand holdCommand(const RigState& s)
{
    RigCommand c{};
    c.legTarget = s.legLength;
    c.needleDepthTarget = s.needleDepth;
    return c;
}

int runInProcess(CommandContext& ctx, const Json& config, double duration, std::vector<TimedFault>& faults,
                 const sim::OperatorScript& script, std::uint64_t seed)
{
    auto clock = std::make_shared<can::ManualClock>();
    sim::SimRigOptions so;
    so.clock = clock;
    so.seed = seed;
    const std::unique_ptr<sim::SimRig> made = valueOrRefuse(sim::SimRig::create(config, so));
    sim::SimRig& simRig = *made;
    resolveFaults(simRig, faults);
    auto endpoints = simRig.connectConsole();
    std::vector<can::CanTransport*> transports;
    for (auto& e : endpoints)
        transports.push_back(e.get());
    const double period = simRig.layout().period;
    const auto periodNs = static_cast<std::int64_t>(std::llround(period * 1e9));
    auto advance = [&] {
        clock->advance(periodNs / 2);
        simRig.step(period);
        clock->advance(periodNs - periodNs / 2);
        if (!script.empty()) {
            const auto p = script.sample(simRig.simTime());
            simRig.virtualOperator().setTargetPose(p.mu, p.handle);
        }
    };
    rig::CanopenRigOptions ro;
    ro.idle = advance;
    rig::CanopenRig rig(simRig.layout(), transports, *clock, ro);
    if (rig.configure() != RigResult::Ok) {
        ctx.err << "needlesteer rig-sim: " << rig.lastError() << "\n";
        return kExitRefused;
    }
    if (rig.activate() != RigResult::Ok) {
        ctx.err << "needlesteer rig-sim: " << rig.lastError() << "\n";
        return kExitRefused;
    }
    RigState s{};
    rig.read(s);
    RigCommand hold = holdCommand(s);
    const double start = simRig.simTime();
    while (simRig.simTime() - start < duration && !gStop.load()) {
        applyFaults(simRig, faults, simRig.simTime() - start, ctx.out);
        rig.read(s);
        rig.write(hold);
        advance();
    }
    rig.read(s);
    const auto truth = simRig.groundTruth();
    ctx.out << Json{{"event", "stopped"},
                    {"mode", "in-process"},
                    {"sim_time_s", tidy(simRig.simTime())},
                    {"nodes", nodeTable(s, simRig.layout())},
                    {"needle_force_n", tidy(s.needleForce)},
                    {"master_mu_deg",
                     {tidy(rad2deg(truth.masterMu[0])), tidy(rad2deg(truth.masterMu[1])),
                      tidy(rad2deg(truth.masterMu[2]))}},
                    {"statistics", statisticsJson(rig.statistics())}}
                   .dump()
            << "\n";
    rig.deactivate();
    return allHealthy(s, simRig.layout()) ? kExitOk : kExitRefused;
}

/// The rig process's buses: loopback buses named after the configured interfaces, each behind a
/// candump trace with --trace.
struct LoopbackBuses {
    std::vector<std::unique_ptr<can::LoopbackTransport>> buses;
    std::vector<std::unique_ptr<can::TracingTransport>> traces;
    std::vector<can::CanTransport*> transports;
    Json names = Json::array();

    /// Every bus of the layout on its loopback bus, or an Error naming the bus.
    Status open(const rig::RigLayout& layout, const Options& o)
    {
        can::LoopbackOptions lo;
        if (const auto dir = o.value("--bus-dir")) lo.directory = *dir;
        for (const auto& b : layout.buses) {
            auto t = std::make_unique<can::LoopbackTransport>();
            if (const Status opened = t->open(b.interface, lo); !opened.ok())
                return Error{"bus " + b.name, opened.error().message()};
            names.push_back({{"bus", b.name}, {"interface", t->name()}, {"directory", t->directory()}});
            transports.push_back(t.get());
            buses.push_back(std::move(t));
        }
        // --trace: every frame the rig process sends and receives, in candump's log format.
        if (const auto path = o.value("--trace")) {
            for (std::size_t i = 0; i < transports.size(); ++i) {
                can::TracingOptions to;
                to.interface = layout.buses[i].interface;
                auto trace = std::make_unique<can::TracingTransport>(*transports[i], to);
                if (Status armed = trace->arm(sim::tracePathFor(*path, layout.buses[i].name, i)); !armed.ok())
                    return armed;
                traces.push_back(std::move(trace));
                transports[i] = traces.back().get();
            }
        }
        return {};
    }
};

struct PacedRun {
    std::uint64_t steps = 0, late = 0;
};

/// Steps the rig at the configured period on the wall clock until the duration (0: until a
/// signal), applying the faults and the operator script at their time.
PacedRun runPaced(sim::SimRig& simRig, double period, double duration, std::vector<TimedFault>& faults,
                  const sim::OperatorScript& script, std::ostream& out)
{
    PacedRun run;
    const auto periodNs = static_cast<std::int64_t>(std::llround(period * 1e9));
    timespec next{};
    clock_gettime(CLOCK_MONOTONIC, &next);
    const std::int64_t startNs = can::monotonicNs();
    std::int64_t lastNs = startNs;
    while (!gStop.load()) {
        const std::int64_t nowNs = can::monotonicNs();
        const double t = static_cast<double>(nowNs - startNs) * 1e-9;
        if (duration > 0 && t >= duration) break;
        applyFaults(simRig, faults, t, out);
        if (!script.empty()) {
            const auto p = script.sample(t);
            simRig.virtualOperator().setTargetPose(p.mu, p.handle);
        }
        // Physics follows the wall clock (a late wake-up integrates the time it missed, up to 20 ms).
        const double dt = std::clamp(static_cast<double>(nowNs - lastNs) * 1e-9, period * 0.1, 0.020);
        lastNs = nowNs;
        simRig.step(dt);
        ++run.steps;
        next.tv_nsec += periodNs;
        while (next.tv_nsec >= 1'000'000'000) {
            next.tv_nsec -= 1'000'000'000;
            ++next.tv_sec;
        }
        timespec now{};
        clock_gettime(CLOCK_MONOTONIC, &now);
        if (now.tv_sec > next.tv_sec || (now.tv_sec == next.tv_sec && now.tv_nsec > next.tv_nsec)) {
            ++run.late;
            next = now; // do not try to catch up a stall with a burst of steps
            continue;
        }
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr) == EINTR && !gStop.load()) {
        }
    }
    return run;
}

Json nodeStates(sim::SimRig& simRig)
{
    Json states = Json::array();
    for (std::size_t i = 0; i < kRigNodeCount; ++i) {
        const auto& n = simRig.node(static_cast<RigNode>(i));
        Json j{{"node", n.name()},
               {"nmt", canopen::toString(n.nmtState())},
               {"sdo_requests", n.sdoRequests()},
               {"heartbeats", n.heartbeatsSent()}};
        if (auto* d = dynamic_cast<const sim::SimDrive*>(&n)) j["drive"] = canopen::toString(d->device().state());
        states.push_back(j);
    }
    return states;
}

int runRigSim(CommandContext& ctx)
{
    const Options o =
        parseOptions(ctx.args, {"--config", "--duration", "--bus-dir", "--fault", "--operator", "--seed", "--trace"},
                     {"--in-process"});
    if (!o.positional.empty()) throw UsageError("unexpected argument '" + o.positional.front() + "'");
    const Json config = valueOrRefuse(loadConfigJson(o));
    const double duration = parseSeconds(o, "--duration", 0.0);
    auto faults = parseFaults(o);
    const auto script = loadScript(o);
    std::uint64_t seed = 1;
    seed = unsignedOption(o, "--seed", 0, UINT64_MAX).value_or(seed);
    installSignals();
    if (o.has("--in-process") && o.has("--trace")) {
        throw UsageError("--trace applies to the rig as its own process; for an in-process run use "
                         "'needlesteer scenario NAME --trace FILE'");
    }
    if (o.has("--in-process")) {
        return runInProcess(ctx, config, duration > 0 ? duration : 1.0, faults, script, seed);
    }

    // Separate process: the nodes on loopback buses named after the configured interfaces.
    const rig::RigLayout layout = sectionOrRefuse([&] { return rig::RigLayout::fromJson(config); });
    LoopbackBuses buses;
    if (const Status opened = buses.open(layout, o); !opened.ok()) {
        ctx.err << "needlesteer rig-sim: " << opened.error().message() << "\n";
        return kExitRefused;
    }
    sim::SimRigOptions so;
    so.seed = seed;
    so.clock = std::make_shared<can::MonotonicClock>();
    const std::unique_ptr<sim::SimRig> made = valueOrRefuse(sim::SimRig::create(config, buses.transports, so));
    sim::SimRig& simRig = *made;
    resolveFaults(simRig, faults);
    ctx.out << Json{{"event", "ready"},
                    {"buses", buses.names},
                    {"nodes", kRigNodeCount},
                    {"period_ms", tidy(layout.period * 1e3)}}
                   .dump()
            << "\n"
            << std::flush;
    const PacedRun run = runPaced(simRig, layout.period, duration, faults, script, ctx.out);
    simRig.step(0.0); // take what arrived before the stop (e.g. the console's last NMT command)
    ctx.out << Json{{"event", "stopped"}, {"mode", "loopback"},     {"sim_time_s", tidy(simRig.simTime())},
                    {"steps", run.steps}, {"late_steps", run.late}, {"nodes", nodeStates(simRig)}}
                   .dump()
            << "\n";
    return kExitOk;
}

int runRigCheck(CommandContext& ctx)
{
    const Options o = parseOptions(ctx.args, {"--config", "--bus-dir", "--hold"}, {});
    if (!o.positional.empty()) throw UsageError("unexpected argument '" + o.positional.front() + "'");
    const Json config = valueOrRefuse(loadConfigJson(o));
    const double hold = parseSeconds(o, "--hold", 0.2);
    const rig::RigLayout layout = sectionOrRefuse([&] { return rig::RigLayout::fromJson(config); });
    can::LoopbackOptions lo;
    if (const auto dir = o.value("--bus-dir")) lo.directory = *dir;
    std::vector<std::unique_ptr<can::LoopbackTransport>> buses;
    std::vector<can::CanTransport*> transports;
    for (const auto& b : layout.buses) {
        auto t = std::make_unique<can::LoopbackTransport>();
        if (const Status opened = t->open(b.interface, lo); !opened.ok()) {
            ctx.err << "needlesteer rig-check: bus " << b.name << ": " << opened.error().message() << "\n";
            return kExitRefused;
        }
        transports.push_back(t.get());
        buses.push_back(std::move(t));
    }
    can::MonotonicClock clock;
    rig::CanopenRig rig(layout, transports, clock);
    if (rig.configure() != RigResult::Ok) {
        ctx.err << "needlesteer rig-check: " << rig.lastError() << "\n";
        ctx.out << Json{{"event", "boot-failed"},
                        {"error", rig.lastError()},
                        {"statistics", statisticsJson(rig.statistics())}}
                       .dump()
                << "\n";
        return kExitRefused;
    }
    ctx.out << Json{{"event", "booted"}, {"boot_attempts", rig.statistics().bootAttempts}}.dump() << "\n" << std::flush;
    if (rig.activate() != RigResult::Ok) {
        ctx.err << "needlesteer rig-check: " << rig.lastError() << "\n";
        RigState s{};
        rig.read(s);
        ctx.out
            << Json{{"event", "activate-failed"}, {"error", rig.lastError()}, {"nodes", nodeTable(s, layout)}}.dump()
            << "\n";
        return kExitRefused;
    }
    // Run the cycle for a while holding the positions, as the control loop would.
    RigState s{};
    rig.read(s);
    const RigCommand cmd = holdCommand(s);
    const auto periodNs = static_cast<std::int64_t>(std::llround(layout.period * 1e9));
    const std::int64_t end = clock.nowNs() + static_cast<std::int64_t>(hold * 1e9);
    timespec next{};
    clock_gettime(CLOCK_MONOTONIC, &next);
    while (clock.nowNs() < end) {
        rig.read(s);
        rig.write(cmd);
        next.tv_nsec += periodNs;
        while (next.tv_nsec >= 1'000'000'000) {
            next.tv_nsec -= 1'000'000'000;
            ++next.tv_sec;
        }
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    }
    rig.read(s);
    const bool ok = allHealthy(s, layout);
    ctx.out << Json{{"event", "checked"},
                    {"ok", ok},
                    {"nodes", nodeTable(s, layout)},
                    {"leg_lengths_mm",
                     {tidy(s.legLength[0] * 1e3), tidy(s.legLength[1] * 1e3), tidy(s.legLength[2] * 1e3),
                      tidy(s.legLength[3] * 1e3)}},
                    {"master_joints_deg",
                     {tidy(rad2deg(s.masterJoint[0])), tidy(rad2deg(s.masterJoint[1])), tidy(rad2deg(s.masterJoint[2])),
                      tidy(rad2deg(s.masterJoint[3]))}},
                    {"needle_force_n", tidy(s.needleForce)},
                    {"statistics", statisticsJson(rig.statistics())}}
                   .dump()
            << "\n";
    rig.deactivate();
    if (!ok) ctx.err << "needlesteer rig-check: not every node is operational and enabled (see the node table)\n";
    return ok ? kExitOk : kExitRefused;
}

const CommandRegistration kRigSim{
    {"rig-sim", "run the simulated rig (loopback buses for another process, or in-process)",
     "usage: needlesteer rig-sim [--config FILE] [--duration S] [--bus-dir DIR] [--fault SPEC[@S]]...\n"
     "                           [--operator FILE] [--seed N] [--trace FILE] [--in-process]\n\n"
     "Runs the eleven simulated CANopen nodes of the configuration (master joint and handle drives\n"
     "on a simulated master held by a virtual operator, slave leg and needle drives, the force\n"
     "sensor on a gelatin phantom) in real time on loopback buses named after the configured\n"
     "interfaces, so that another process (needlesteer rig-check, the console) can boot and drive\n"
     "them. Prints {\"event\":\"ready\"} when the buses are open, one line per injected fault, and a\n"
     "summary when it stops (after --duration S, or on SIGINT/SIGTERM; 0 = until signalled).\n\n"
     "  --bus-dir DIR    parent directory of the loopback bus directories (default $NEEDLESTEER_BUS_DIR or /tmp)\n"
     "  --fault SPEC@S   inject a fault at S seconds (default 0): heartbeat-loss:NODE, drive-fault:NODE,\n"
     "                   sdo-silent:NODE, sdo-ignore:NODE:INDEX, power-off:NODE, pdo-silent:NODE,\n"
     "                   encoder-stuck:CHAIN, encoder-jump:CHAIN:DEG, force-overload, force-nan,\n"
     "                   force-stale, force-silent; in-process also bus-off:BUS, bus-recover:BUS,\n"
     "                   frame-loss:PERCENT, frame-delay:MS\n"
     "  --trace FILE     candump log of every frame the rig sends and receives (bus 0 in FILE, the\n"
     "                   others in FILE with the bus name before the extension); not with --in-process\n"
     "                   (use needlesteer scenario --trace there)\n"
     "  --operator FILE  virtual operator trajectory: lines 'time_s mu1_deg mu2_deg mu3_deg handle_mm'\n"
     "  --in-process     run the console's CANopen rig and the simulation in this process on virtual\n"
     "                   buses, faster than real time (ManualClock), for --duration S (default 1) of\n"
     "                   simulated time; exit 0 when every node ends operational and enabled\n",
     runRigSim}};

const CommandRegistration kRigCheck{
    {"rig-check", "boot the rig over the loopback buses, print node states",
     "usage: needlesteer rig-check [--config FILE] [--bus-dir DIR] [--hold S]\n\n"
     "Boots the CANopen network on the loopback buses of the configured interfaces as the console\n"
     "does (reset communication, boot-ups, SDO configuration, start), enables the drives, runs the\n"
     "cycle for --hold S (default 0.2) holding the positions, prints the node table as JSON and\n"
     "switches the drives off again. Exit 0 when every node is operational with a live heartbeat\n"
     "and every drive operation-enabled; 1 with the reason otherwise (e.g. a node that did not answer).\n",
     runRigCheck}};

} // namespace
} // namespace ns::cli
