// needlesteer scenario NAME: the whole stack (loop, CANopen, simulated rig and phantom) with a
// scripted operator, reproducing the paper's experiments; prints a JSON summary.
#include "app/cli/cli_common.hpp"
#include "app/cli/cli_numbers.hpp"
#include "app/cli/cli_options.hpp"
#include "app/scenario/paper_scenarios.hpp"
#include "app/scenario/scenario_run.hpp"
#include "core/session/recorder.hpp"
#include "core/session/ring_source.hpp"
#include "core/text/output_path.hpp"
#include "hardware/igtl/igtl_feed.hpp"
#include "hardware/igtl/igtl_server.hpp"
#include "hardware/sim/sim_stack.hpp"

#include <memory>

namespace ns::cli {
namespace {

using scenario::Injection;

/// Every --inject, strictly: "KIND[:ARG]@SECONDS" with the time in [0, 60] s, loop-stall's MS in
/// (0, 5000], the rig faults checked by the simulated rig of this configuration (a bare probe:
/// no console, no trace files). UsageError names the option, the token and the reason.
std::vector<Injection> parseInjections(const Options& o, const Json& config)
{
    std::vector<Injection> out;
    std::unique_ptr<sim::SimRig> probe;
    for (const auto& value : o.all("--inject")) {
        const TimedSpec ts = parseTimedSpec("--inject", value, scenario::ScenarioRun::kLimitS, true);
        Injection inj;
        inj.text = value;
        inj.at = ts.at;
        if (ts.spec.rfind("loop-stall:", 0) == 0) {
            inj.stallMs = numberIn("--inject", value, "the stall (ms)", ts.spec.substr(11), 0, 5000);
            if (inj.stallMs <= 0) throw UsageError("--inject " + value + ": the stall must be longer than 0 ms");
        } else {
            if (!probe) probe = valueOrRefuse(sim::SimRig::create(config));
            Result<sim::SimFault> f = probe->parseFault(ts.spec);
            if (!f.ok()) throw UsageError("--inject: " + f.error().message());
            inj.fault = std::move(*f);
        }
        out.push_back(std::move(inj));
    }
    return out;
}

/// The scenario NAME (the one positional argument).
std::unique_ptr<scenario::Scenario> scenarioNamed(const Options& o)
{
    if (o.positional.size() != 1)
        throw UsageError("expected one scenario name: insertion, rcm-steering, target-tracking, image-guided");
    Result<std::unique_ptr<scenario::Scenario>> made = scenario::makeScenario(o.positional[0]);
    if (!made) throw UsageError(made.error().message()); // an unknown name: a usage error here
    return std::move(made).value();
}

sim::SimStackOptions stackOptions(const Options& o)
{
    sim::SimStackOptions so;
    if (const auto v = numberOption(o, "--speed", 0, 4)) {
        if (*v <= 0) throw UsageError("--speed: " + *o.value("--speed") + " is out of range (0, 4]");
        so.timeMode = LoopTimeMode::RealTime;
        so.speed = *v;
    }
    so.seed = unsignedOption(o, "--seed", 0, UINT64_MAX).value_or(so.seed);
    if (auto v = o.value("--trace")) so.tracePath = *v;
    return so;
}

/// The scripted hand: handle speed (mm/s, the needle follows at half of it), how often the
/// hand's target is updated (Hz; 0: every cycle; the GUI's script steps it at its ~30 Hz timer),
/// the insertion depth (mm) and how long the hand is held still at the end (s).
scenario::ScenarioOptions handOptions(const Options& o)
{
    scenario::ScenarioOptions so;
    so.handleSpeed = numberOption(o, "--handle-speed", 0.5, 40).value_or(10) * 1e-3;
    so.handRate = numberOption(o, "--hand-rate", 0, 1000).value_or(0);
    so.insertDepth = numberOption(o, "--depth", 5, 75).value_or(30) * 1e-3;
    so.holdTime = numberOption(o, "--hold", 0, 60).value_or(0);
    return so;
}

/// --session: the recorder thread drains the loop's sample and event rings into SQLite.
struct SessionRecording {
    std::unique_ptr<RingSampleSource<ControlLoop::SampleRing>> samples;
    std::unique_ptr<RingEventSource<ControlLoop::EventRing>> events;
    std::unique_ptr<Recorder> recorder;

    Status start(const std::string& path, const Json& config, sim::SimStack& stack, const scenario::Scenario& sc)
    {
        RecorderOptions ro;
        ro.path = path;
        ro.overwrite = true;
        ro.rigName = config.value("rig_name", std::string("simulated rig"));
        ro.configJson = config.dump(2);
        ro.operatorNotes = "needlesteer scenario " + std::string(sc.name());
        ro.nominalRateHz = 1.0 / stack.period();
        if (const auto target = sc.plannedTarget()) {
            ro.plan.valid = true;
            ro.plan.target = {target->x(), target->y(), target->z()};
            ro.plan.targetRadius = 0.001;
        }
        samples = std::make_unique<RingSampleSource<ControlLoop::SampleRing>>(stack.loop().samples());
        events = std::make_unique<RingEventSource<ControlLoop::EventRing>>(stack.loop().events());
        recorder = std::make_unique<Recorder>(ro, *samples, events.get());
        return recorder->start();
    }
    /// Stops the recorder and adds "session" to the summary; false when the recording failed.
    bool finish(Json& summary, const scenario::Scenario& sc, const scenario::RunRecord& record)
    {
        if (!recorder) return true;
        if (const auto res = sc.result(record)) recorder->setResult(*res);
        recorder->stop();
        const RecorderStatus rs = recorder->status();
        summary["session"] = {{"path", recorder->path()},
                              {"state", toString(rs.state)},
                              {"samples_written", rs.samplesWritten},
                              {"message", rs.message}};
        return rs.state != RecorderState::Fault;
    }
};

/// --igtl [HOST:]PORT: the OpenIGTLink server, fed from the loop's snapshot on the server's own
/// thread (hardware/igtl). A plan received from the network is reviewed and always refused here:
/// a headless scenario has no clinician to confirm it (nothing received moves the robot).
struct IgtlLink {
    igtl::SnapshotFeed feed;
    igtl::PlanWorkspace workspace; // a robot-frame target out of it is refused with the limit
    std::unique_ptr<igtl::IgtlServer> server;
    std::uint64_t plansRefused = 0;

    void start(const Options& o, sim::SimStack& stack, std::ostream& err)
    {
        const auto value = o.value("--igtl");
        if (!value) return;
        igtl::ServerConfig config;
        if (const Status s = igtl::parseHostPort(*value, config); !s.ok()) throw UsageError(s.error().message());
        config.rateHz = numberOption(o, "--igtl-rate", 1, 1000).value_or(30);
        workspace = {stack.cycle().config().slave, stack.cycle().config().control.procedure.steps};
        server = std::make_unique<igtl::IgtlServer>(config, [this, &stack](std::vector<std::uint8_t>& out) {
            const ControlSnapshot snap = stack.loop().snapshot();
            feed.encode(snap, out);
            for (const auto& r : server->takeReceived()) {
                igtl::PlanReview review = igtl::reviewPlan(r.message, snap, &workspace);
                if (review.acceptable)
                    review.reply = {igtl::kStatusAccessDenied, 0, "no-clinician",
                                    "headless scenario: a plan needs the clinician's confirmation in the console"};
                ++plansRefused;
                std::vector<std::uint8_t> reply;
                igtl::encodeStatus(reply, r.message.header.device, snap.sample.time, review.reply);
                server->sendTo(r.clientId, std::move(reply));
            }
        });
        if (const Status s = server->start(); !s.ok()) throw UsageError(s.error().message());
        for (const auto& w : server->warnings())
            err << "needlesteer scenario: warning: " << w << "\n";
    }

    Json finish()
    {
        server->stop();
        const igtl::ServerStats s = server->stats();
        return {{"port", server->port()},        {"clients_accepted", s.accepted},      {"messages_sent", s.sent},
                {"messages_dropped", s.dropped}, {"protocol_closed", s.protocolClosed}, {"skipped", s.skipped},
                {"received", s.received},        {"plans_refused", plansRefused}};
    }
};

Json traceSummary(sim::SimStack& stack)
{
    Json tj = Json::array();
    for (can::TracingTransport* t : stack.traces()) {
        t->close();
        const can::TraceStats ts = t->traceStats();
        tj.push_back(
            {{"path", t->path()}, {"lines", ts.written}, {"lost", ts.overflow}, {"write_errors", ts.writeErrors}});
    }
    return tj;
}

/// --session and --trace (core/text/output_path): neither the configuration, nor each other, nor
/// anything but a regular file; an existing file only with --overwrite.
Status checkScenarioOutputs(const Options& o)
{
    const std::vector<OutputInput> config{{"the input", o.value("--config").value_or(defaultConfigPath())}};
    const auto session = o.value("--session");
    const auto trace = o.value("--trace");
    if (session && trace && *session == *trace)
        return Error{*session, "--session and --trace name the same file; nothing written"};
    OutputPathRules rules{"--session", config, true, o.has("--overwrite")};
    if (trace) rules.inputs.push_back({"the --trace output", *trace});
    if (session)
        if (Status s = checkOutputPath(*session, rules); !s.ok()) return s;
    rules.option = "--trace";
    rules.inputs = config;
    if (session) rules.inputs.push_back({"the --session output", *session});
    if (trace) return checkOutputPath(*trace, rules);
    return {};
}

int runScenario(CommandContext& ctx)
{
    const Options o = parseOptions(ctx.args,
                                   {"--config", "--speed", "--inject", "--session", "--trace", "--seed",
                                    "--handle-speed", "--hand-rate", "--depth", "--hold", "--igtl", "--igtl-rate"},
                                   {"--json", "--overwrite"});
    if (const Status s = checkScenarioOutputs(o); !s.ok()) {
        ctx.err << "needlesteer scenario: " << s.error().message() << "\n";
        return kExitRefused;
    }
    const std::unique_ptr<scenario::Scenario> sc = scenarioNamed(o);
    Json config = valueOrRefuse(loadConfigJson(o));
    const sim::SimStackOptions so = stackOptions(o);
    const scenario::Configured configured = valueOrRefuse(sc->configure(handOptions(o), config)); // a bad option: 2
    if (configured.planRefused) { // the image-guided plan refused by the plan check: exit 1
        ctx.err << "needlesteer scenario: " << configured.planRefused->message() << "\n";
        return kExitRefused;
    }
    // Parsed once, before the run: the world hook applies the values at their time.
    std::vector<Injection> injections = parseInjections(o, config);
    const std::unique_ptr<sim::SimStack> made = valueOrRefuse(sim::SimStack::create(config, so));
    sim::SimStack& stack = *made;
    if (const Status booted = stack.boot(); !booted.ok()) {
        ctx.err << "needlesteer scenario: " << booted.error().message() << "\n";
        return kExitRefused;
    }
    scenario::ScenarioRun run(stack, *sc, std::move(injections));
    SessionRecording session;
    if (auto path = o.value("--session")) {
        if (const Status s = session.start(*path, config, stack, *sc); !s) {
            ctx.err << "needlesteer scenario: " << s.error().message() << "\n";
            return kExitUsage; // as when the recorder threw to main
        }
    }
    IgtlLink igtlLink;
    igtlLink.start(o, stack, ctx.err);
    const RtSetupStatus rt = stack.start();
    if (rt.warning[0] != '\0') ctx.err << "needlesteer scenario: " << rt.warning.data() << "\n";
    stack.loop().join();

    Json summary = run.summarize(so.timeMode == LoopTimeMode::RealTime, so.speed);
    for (const Json& inj : summary["injections"])
        if (!inj["fired"].get<bool>())
            ctx.err << "needlesteer scenario: warning: --inject '" << inj["spec"].get<std::string>()
                    << "' never fired: the run ended at " << numberText(summary["sim_time_s"].get<double>())
                    << " s, before its time (" << numberText(inj["at_s"].get<double>()) << " s)\n";
    if (!so.tracePath.empty()) summary["trace"] = traceSummary(stack);
    if (igtlLink.server) summary["igtl"] = igtlLink.finish();
    const bool recorded = session.finish(summary, *sc, run.finish());
    ctx.out << (o.has("--json") ? summary.dump() : summary.dump(2)) << "\n";
    if (!recorded) {
        ctx.err << "needlesteer scenario: session recording failed: "
                << summary["session"]["message"].get<std::string>() << "\n";
        return kExitRefused;
    }
    return kExitOk;
}

const CommandRegistration kScenario{Command{
    "scenario", "run a headless scenario on the simulated rig (insertion, rcm-steering, target-tracking, image-guided)",
    "usage: needlesteer scenario NAME [--json] [--speed N] [--inject KIND[:ARG]@SECONDS]... [--session FILE]\n"
    "                            [--trace FILE] [--overwrite] [--config FILE] [--seed N] [--handle-speed MM_PER_S]\n"
    "                            [--hand-rate HZ] [--depth MM] [--hold S] [--igtl [HOST:]PORT] [--igtl-rate HZ]\n\n"
    "Runs the whole stack - the control loop, CANopen, the simulated rig and the phantom - with a\n"
    "scripted operator, and prints a JSON summary (one line with --json).\n\n"
    "Scenarios (the paper's experiments):\n"
    "  insertion        constant-speed insertion through the skin into the gelatin (Fig. 14):\n"
    "                   peak_force_n, post_puncture_force_n, puncture_depth_mm\n"
    "  rcm-steering     with the needle inserted, steer left, straight, right (Fig. 15): rcm_drift_mm, tip_arc_mm\n"
    "  target-tracking  aim, insert, check, steer, insert to the almond (Fig. 17): final_tip_error_mm,\n"
    "                   target_reached, steps_taken\n"
    "  image-guided     target-tracking with the target from the phantom's CT (in memory): the beads found in\n"
    "                   it registered to their robot positions, the almond's centroid found in it, the plan\n"
    "                   checked against the slave and the vessel segmented from it (exit 1 when refused):\n"
    "                   fre_mm, tre_estimate_mm, final_tip_error_mm (against the phantom's true almond),\n"
    "                   min_clearance_mm (the true tip to the true vessel's wall over the run), plan,\n"
    "                   path_clearance_mm, margin_mm, planned_target_error_mm\n"
    "Every summary has loop.period_error_us.{p50,p99,p999,max}, loop.deadline_misses, loop.compute_us.p99\n"
    "and faults: [{kind, detected_at_s, reaction, cycles_to_safe_state}].\n\n"
    "Options:\n"
    "  --speed N       pace the loop in real time at N x the configured rate (0 < N <= 4); without it the\n"
    "                  loop runs in simulated time as fast as the machine allows\n"
    "  --inject K@S    inject a fault at S s of session time (0..60): heartbeat-loss:NODE, frame-loss:PERCENT, "
    "bus-off:BUS,\n"
    "                  encoder-stuck:CHAIN, encoder-jump:CHAIN:DEG, force-overload, force-nan,\n"
    "                  drive-fault:NODE, loop-stall:MS (0 < MS <= 5000; and the rig-sim fault names)\n"
    "                  a fault before the operator engaged ends the run half a second after it is latched;\n"
    "                  one timed after the run's end never fires: a warning on stderr and \"fired\": false\n"
    "                  in the summary's injections: [{spec, at_s, fired}]\n"
    "  --trace FILE    candump log of every console frame (further buses: FILE.<bus>.log)\n"
    "  --session FILE  record the session (SQLite: every sample, event and the configuration)\n"
    "  --overwrite     replace an existing --session or --trace file (without it an existing one is refused;\n"
    "                  the configuration, a directory or a FIFO are refused always)\n"
    "  --handle-speed V  insertion: the hand pushes the handle at V mm/s (default 10; the needle follows at V/2)\n"
    "  --depth MM      insertion: stop at this needle depth and hold (default 30; the almond is 35.5-44.5)\n"
    "  --hand-rate HZ  insertion: the hand's target is moved in steps HZ times a second (the GUI script's\n"
    "                  ~30 Hz timer), not every cycle\n"
    "  --hold S        insertion, target-tracking: hold the hand still for S s at the end (at --depth, at the\n"
    "                  target) and report hold: {seconds, force_pp_n, force_hz, handle_force_pp_n, depth_pp_mm}\n"
    "                  (measured from 0.5 s after the hand stopped)\n"
    "  --igtl [HOST:]PORT  serve OpenIGTLink during the run (HOST default 127.0.0.1; another address is\n"
    "                  warned about): the needle, target and plan, the rig state, force and depth (see\n"
    "                  hardware/igtl/README.md); received plans are refused with a STATUS (no clinician);\n"
    "                  the summary's igtl: {port, clients_accepted, messages_sent, messages_dropped, ...}\n"
    "  --igtl-rate HZ  the OpenIGTLink send rate (1..1000, default 30)\n"
    "punctures is what the console's detector reported, phantom_punctures what the phantom really did.\n",
    runScenario}};

} // namespace
} // namespace ns::cli
