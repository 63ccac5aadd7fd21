// needlesteer scenario NAME: the whole stack (loop, CANopen, simulated rig and phantom) with a
// scripted operator, reproducing the paper's experiments; prints a JSON summary.
#include "app/cli/cli_common.hpp"
#include "app/cli/cli_options.hpp"
#include "core/session/recorder.hpp"
#include "core/session/ring_source.hpp"
#include "hardware/sim/sim_stack.hpp"

#include <algorithm>
#include <cmath>

namespace ns::cli {
namespace {

/// The scenario's time limit (s of session time): a run ends there whatever happened.
constexpr double kScenarioLimitS = 60;

/// One --inject, parsed once: a rig fault (SimRig::parseFault) or a loop stall, and its time.
struct Injection {
    std::string text;      ///< as given, for messages
    double at = 0;         ///< s of session time
    double stallMs = 0;    ///< loop-stall:MS (> 0), else a rig fault
    sim::SimFault fault{}; ///< the rig fault, checked against the configuration
    bool done = false;
};

/// Every --inject, strictly: "KIND[:ARG]@SECONDS" with the time in [0, 60] s, loop-stall's MS in
/// (0, 5000], the rig faults checked by the simulated rig of this configuration (a bare probe:
/// no console, no trace files). UsageError names the option, the token and the reason.
std::vector<Injection> parseInjections(const Options& o, const Json& config)
{
    std::vector<Injection> out;
    std::unique_ptr<sim::SimRig> probe;
    for (const auto& value : o.all("--inject")) {
        const TimedSpec ts = parseTimedSpec("--inject", value, kScenarioLimitS, true);
        Injection inj;
        inj.text = value;
        inj.at = ts.at;
        if (ts.spec.rfind("loop-stall:", 0) == 0) {
            inj.stallMs = numberIn("--inject", value, "the stall (ms)", ts.spec.substr(11), 0, 5000);
            if (inj.stallMs <= 0) throw UsageError("--inject " + value + ": the stall must be longer than 0 ms");
        } else {
            if (!probe) probe = std::make_unique<sim::SimRig>(config);
            std::string err;
            const auto f = probe->parseFault(ts.spec, err);
            if (!f) throw UsageError("--inject: " + err);
            inj.fault = *f;
        }
        out.push_back(std::move(inj));
    }
    return out;
}

struct FaultSeen {
    FaultKind kind;
    RigNode node;
    double detectedAt;
    std::uint16_t reactions;
    std::uint32_t cyclesToSafe;
    std::uint32_t reactionCycles;
};

std::string describeReactions(std::uint16_t r)
{
    std::string s;
    const auto add = [&](std::uint16_t bit, const char* name) {
        if (r & bit) s += (s.empty() ? "" : ", ") + std::string(name);
    };
    add(kReactNeedleHold, "needle hold");
    add(kReactNeedleQuickStop, "needle quick stop");
    add(kReactSlaveHold, "slave hold");
    add(kReactSlaveQuickStop, "slave quick stop");
    add(kReactHandleRampToZero, "handle force ramped to zero");
    add(kReactMasterHold, "master joints hold");
    add(kReactMasterTorqueOff, "master torque off");
    return s.empty() ? "none" : s;
}

/// The operator at the master, scripted: moves the device through the virtual operator and
/// presses the console's buttons (the loop's command queue), looking at what the console shows.
class Operator {
public:
    Operator(sim::SimStack& stack) : stack_(stack) {}

    void press(OperatorAction a, std::uint8_t arg = 0, std::array<double, 3> v = {})
    {
        stack_.loop().sendCommand(OperatorCommand{a, arg, v});
    }
    void procedure(ProcedureTrigger t) { press(OperatorAction::Procedure, static_cast<std::uint8_t>(t)); }
    /// Points the needle (slave) along `intoBody` by moving the master to that pose's image.
    void aim(const Vec3& intoBody)
    {
        const Vec3 d = intoBody.normalized();
        const Vec3 axis = -d; // the needle axis R z points out of the body
        Mat3 r = Mat3::Identity();
        const Vec3 k = Vec3::UnitZ().cross(axis);
        if (k.norm() > 1e-12)
            r = Eigen::AngleAxisd(std::asin(std::min(1.0, k.norm())), k.normalized()).toRotationMatrix();
        master_ = eulerXyzFromMatrix(stack_.cycle().teleoperation().masterImageOf(r));
        apply();
    }
    void tiltSlave(double aboutY)
    {
        master_ = eulerXyzFromMatrix(stack_.cycle().teleoperation().masterImageOf(rotY(aboutY)));
        apply();
    }
    void setHandle(double h)
    {
        handle_ = h;
        apply();
    }
    double handle() const { return handle_; }
    void startAt(double h) { handle_ = h; }

private:
    void apply() { stack_.simRig().virtualOperator().setTargetPose(master_, handle_); }
    sim::SimStack& stack_;
    Vec3 master_ = Vec3::Zero();
    double handle_ = 0;
};

struct Metrics {
    std::vector<double> forces, depths, times; // decimated 100 Hz for post-analysis
};

/// The hand held still (--hold): every cycle's filtered needle force, handle force command and
/// needle depth over the hold, after the first 0.5 s (the stop's own transient).
struct HoldRecord {
    std::vector<double> needleForce, handleForce, depth;
};

double peakToPeak(const std::vector<double>& v)
{
    if (v.empty()) return 0;
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    return *hi - *lo;
}

/// The strongest frequency (Hz) of a signal sampled every `dt` s, its mean removed: the peak of
/// a discrete Fourier transform over 0.2-100 Hz in 0.05 Hz steps (0 for a constant signal).
double dominantFrequency(const std::vector<double>& v, double dt)
{
    if (v.size() < 16) return 0;
    double mean = 0;
    for (double x : v)
        mean += x;
    mean /= static_cast<double>(v.size());
    double best = 0, bestPower = 1e-18;
    for (double f = 0.2; f <= 100.0 + 1e-9; f += 0.05) {
        double re = 0, im = 0;
        const double w = 2 * kPi * f * dt;
        for (std::size_t i = 0; i < v.size(); i += 2) { // 500 Hz is plenty below 100 Hz
            re += (v[i] - mean) * std::cos(w * static_cast<double>(i));
            im += (v[i] - mean) * std::sin(w * static_cast<double>(i));
        }
        if (re * re + im * im > bestPower) {
            bestPower = re * re + im * im;
            best = f;
        }
    }
    return best;
}

int runScenario(CommandContext& ctx)
{
    const Options o = parseOptions(ctx.args,
                                   {"--config", "--speed", "--inject", "--session", "--trace", "--seed",
                                    "--handle-speed", "--hand-rate", "--depth", "--hold"},
                                   {"--json"});
    if (o.positional.size() != 1)
        throw UsageError("expected one scenario name: insertion, rcm-steering, target-tracking");
    const std::string name = o.positional[0];
    if (name != "insertion" && name != "rcm-steering" && name != "target-tracking") {
        throw UsageError("unknown scenario '" + name + "' (insertion, rcm-steering, target-tracking)");
    }
    Json config = loadConfigJson(o);
    if (name == "target-tracking") {
        // The almond sits off the home axis: the operator must aim (paper Fig. 17).
        config["phantom"]["target"]["centre_mm"] = {6.0, -4.0, -40.0};
    }
    sim::SimStackOptions so;
    if (const auto v = numberOption(o, "--speed", 0, 4)) {
        if (*v <= 0) throw UsageError("--speed: " + *o.value("--speed") + " is out of range (0, 4]");
        so.timeMode = LoopTimeMode::RealTime;
        so.speed = *v;
    }
    so.seed = unsignedOption(o, "--seed", 0, UINT64_MAX).value_or(so.seed);
    // The scripted hand: handle speed (mm/s, the needle follows at half of it) and how often the
    // hand's target is updated (Hz; 0: every cycle; the GUI's script steps it at its ~30 Hz timer).
    const double handleSpeed = numberOption(o, "--handle-speed", 0.5, 40).value_or(10) * 1e-3; // m/s
    const double handRate = numberOption(o, "--hand-rate", 0, 1000).value_or(0);               // Hz
    const double insertDepth = numberOption(o, "--depth", 5, 75).value_or(30) * 1e-3;          // m
    // How long the hand is held still at the end (insertion: at --depth; target-tracking: at the
    // target), s; with it the summary has "hold": the force's peak-to-peak and frequency.
    const double holdTime = numberOption(o, "--hold", 0, 60).value_or(0);
    if (auto v = o.value("--trace")) so.tracePath = *v;
    // Parsed once, before the run: the world hook applies the values at their time.
    std::vector<Injection> injections = parseInjections(o, config);
    sim::SimStack stack(config, so);
    if (!stack.boot()) {
        ctx.err << "needlesteer scenario: boot failed: " << stack.error() << "\n";
        return kExitRefused;
    }
    const double period = stack.period();
    Operator op(stack);
    op.startAt(stack.simRig().groundTruth().handlePosition);

    const Vec3 target(config["phantom"]["target"]["centre_mm"][0].get<double>() * 1e-3,
                      config["phantom"]["target"]["centre_mm"][1].get<double>() * 1e-3,
                      config["phantom"]["target"]["centre_mm"][2].get<double>() * 1e-3);
    std::vector<FaultSeen> faults;
    Metrics m;
    HoldRecord hold;
    double holdStart = -1; // sim time the hand stopped (the last phase began)
    double phaseStart = 0;
    int phase = 0;
    bool finished = false;
    double finalTipError = -1;
    bool targetReached = false;
    int stepsTaken = 0;
    ProcedureStep lastStep = ProcedureStep::SetTargetAndEntry;
    double rcmDrift = 0, tipArcMin = 1e9, tipArcMax = -1e9;
    const double insertSpeed = 0.5 * handleSpeed; // m/s of needle (the handle moves twice as fast)
    double handleWanted = 0;                      // where the hand wants the handle (continuous)
    double lastHandUpdate = -1;
    // The hand's target follows handleWanted, every cycle or stepwise at --hand-rate.
    const auto pushHandle = [&](Operator& who, double t) {
        handleWanted += 2 * insertSpeed * period;
        if (handRate <= 0 || lastHandUpdate < 0 || t - lastHandUpdate >= 1.0 / handRate - 1e-9) {
            who.setHandle(handleWanted);
            lastHandUpdate = t;
        }
    };
    double scenarioEnd = 0;

    double sessionOrigin = -1; // simulated time of the loop's first cycle: session time 0
    // A run ends when its script finished, at the limit, or half a second after a fault that an
    // injection caused (whatever the phase: a fault before the operator engaged ends it too).
    const auto endWhenDone = [&](double t, bool faulted) {
        if (faulted && !injections.empty() && t - phaseStart > 0.5) finished = true;
        if (finished && scenarioEnd == 0) {
            scenarioEnd = t;
            stack.loop().requestStop();
        }
        if (t - sessionOrigin > kScenarioLimitS + holdTime) stack.loop().requestStop();
    };
    stack.setWorldHook([&](double t) {
        ControlCycle& cy = stack.cycle();
        if (sessionOrigin < 0) sessionOrigin = t;
        // Injected faults at their time, on the session clock the faults and samples are reported on.
        for (auto& inj : injections) {
            if (inj.done || t - sessionOrigin < inj.at) continue;
            inj.done = true;
            if (inj.stallMs > 0) {
                // The controller does not run for MS: the world goes on without it.
                const auto periods = static_cast<std::uint32_t>(std::ceil(inj.stallMs * 1e-3 / period));
                for (std::uint32_t i = 0; i < periods; ++i)
                    stack.simRig().step(period);
                stack.loop().reportStall(periods);
            } else {
                stack.simRig().apply(inj.fault);
            }
        }
        // New latched faults.
        const SafetyOutputs& so2 = cy.supervisor().outputs();
        for (std::size_t i = 0; i < so2.faultCount; ++i) {
            const ActiveFault& f = so2.faults[i];
            const bool known = std::any_of(faults.begin(), faults.end(),
                                           [&](const FaultSeen& s) { return s.kind == f.kind && s.node == f.node; });
            if (!known)
                faults.push_back(
                    {f.kind, f.node, f.detectedAt, so2.reactions, so2.cyclesToSafeState, so2.reactionLatencyCycles});
        }
        const ControlSample& s = cy.sample();
        if (std::lround(t / period) % 10 == 0) {
            m.times.push_back(s.time);
            m.forces.push_back(s.forceFiltered);
            m.depths.push_back(s.needleDepth);
        }
        if (holdStart >= 0 && t - holdStart >= 0.5) {
            hold.needleForce.push_back(s.forceFiltered);
            hold.handleForce.push_back(s.handleForceCommand);
            hold.depth.push_back(s.needleDepth);
        }
        if (cy.procedure().step() != lastStep) {
            lastStep = cy.procedure().step();
            ++stepsTaken;
        }
        const double depth = s.needleDepth;
        const bool faulted =
            cy.supervisor().state() == SafetyState::Fault || cy.supervisor().state() == SafetyState::EmergencyStop;
        const auto next = [&] {
            ++phase;
            phaseStart = t;
        };
        // Scripts. Phase 0..2 are common: tare, engage in Align, then the scenario's own.
        if (phase == 0 && t > 0.05) {
            op.press(OperatorAction::Tare);
            if (name == "target-tracking") {
                op.press(OperatorAction::SetTarget, 0, {target.x(), target.y(), target.z()});
                op.procedure(ProcedureTrigger::PlanConfirmed);
            }
            next();
        } else if (phase == 1 && t - phaseStart > 0.3) {
            op.press(OperatorAction::Engage);
            next();
        } else if (phase == 2 && t - phaseStart > 0.1) {
            if (cy.supervisor().state() != SafetyState::Align) {
                if (t - phaseStart > 2.0 || faulted) finished = true;
                return endWhenDone(t, faulted);
            }
            next();
        } else if (name == "insertion") {
            if (phase == 3) {
                op.press(OperatorAction::SelectInsert);
                next();
            } else if (phase == 4) {
                // Constant-speed insertion through the skin into the gelatin, to 30 mm.
                if (handleWanted == 0) handleWanted = op.handle();
                pushHandle(op, t);
                if (depth >= insertDepth || t - phaseStart > std::max(12.0, (insertDepth + 0.005) / insertSpeed) ||
                    faulted) {
                    next();
                    holdStart = t;
                }
            } else if (phase == 5 && t - phaseStart > std::max(0.5, holdTime + 0.5)) {
                finished = true; // held still for 0.5 s (or --hold)
            }
        } else if (name == "rcm-steering") {
            if (phase == 3) {
                op.press(OperatorAction::SelectInsert);
                next();
            } else if (phase == 4) {
                op.setHandle(op.handle() + 2 * insertSpeed * period);
                if (depth >= 0.025 || t - phaseStart > 10 || faulted) next();
            } else if (phase == 5 && t - phaseStart > 0.2) {
                op.press(OperatorAction::SelectSteer);
                next();
            } else if (phase >= 6) {
                // Steer left, straight, right (paper Fig. 15): 8 deg of slave tilt each way.
                const double u = t - phaseStart;
                const double angle = u < 2   ? -deg2rad(8) * u / 2
                                     : u < 4 ? -deg2rad(8) * (4 - u) / 2
                                     : u < 6 ? deg2rad(8) * (u - 4) / 2
                                             : deg2rad(8);
                op.tiltSlave(angle);
                const Vec3 tip(s.tipPosition[0], s.tipPosition[1], s.tipPosition[2]);
                tipArcMin = std::min(tipArcMin, tip.x());
                tipArcMax = std::max(tipArcMax, tip.x());
                // The entry point: where the needle line (top-plate guide to tip) crosses the skin plane.
                const auto truth = stack.simRig().groundTruth();
                const Mat3 r = eulerXyz(truth.slavePose.mu);
                const Vec3 guide = truth.slavePose.d * r.col(2);
                const Vec3 dir = (truth.tip - guide).normalized();
                if (std::abs(dir.z()) > 1e-9) {
                    const Vec3 entry = guide - (guide.z() / dir.z()) * dir;
                    rcmDrift = std::max(rcmDrift, entry.norm());
                }
                if (u > 7.5 || faulted) finished = true;
            }
        } else if (name == "target-tracking") {
            const ProcedureMeasurements pm = cy.procedure().measurements();
            if (phase == 3) {
                // (1) Align: the operator's first aim is off by about 4 degrees.
                op.aim(target + Vec3(0.003, 0.0, 0.0));
                next();
            } else if (phase == 4 && t - phaseStart > 2.0) {
                // ...reads the alignment error on the screen and corrects it.
                op.aim(target);
                next();
            } else if (phase == 5) {
                if (cy.procedure().step() == ProcedureStep::Insert) {
                    op.press(OperatorAction::SelectInsert);
                    next();
                } else if (t - phaseStart > 6) {
                    finished = true;
                }
            } else if (phase == 6) {
                // (2) Insert half way, then check.
                op.setHandle(op.handle() + 2 * insertSpeed * period);
                if (pm.depthToTarget < 0.5 * target.norm()) {
                    op.procedure(ProcedureTrigger::Pause);
                    next();
                }
            } else if (phase == 7 && t - phaseStart > 0.3) {
                // (3) Steer to correct what the check shows, about the RCM.
                op.procedure(ProcedureTrigger::Correct);
                op.press(OperatorAction::SelectSteer);
                op.aim(target); // pivot about the RCM so the axis runs through the target
                next();
            } else if (phase == 8 && t - phaseStart > 1.0) {
                if (cy.procedure().step() == ProcedureStep::Insert) {
                    op.press(OperatorAction::SelectInsert);
                    next();
                } else if (t - phaseStart > 5) {
                    finished = true;
                }
            } else if (phase == 9) {
                // (4) Insert until the console says the target is reached.
                op.setHandle(op.handle() + 2 * insertSpeed * period);
                if (cy.procedure().step() == ProcedureStep::Check) op.procedure(ProcedureTrigger::Continue);
                if (cy.procedure().step() == ProcedureStep::Retract) targetReached = true;
                // The console says "target reached" within its tolerance; the operator stops with
                // the tip level with the target centre.
                if ((targetReached && pm.depthToTarget <= 0) || pm.depthToTarget < -0.003 || faulted ||
                    t - phaseStart > 12) {
                    finalTipError = pm.tipToTarget;
                    next();
                    holdStart = t;
                }
            } else if (phase == 10 && t - phaseStart > std::max(0.3, holdTime + 0.5)) {
                finished = true;
            }
        }
        endWhenDone(t, faulted);
    });

    // The session: the recorder thread drains the loop's sample and event rings into SQLite.
    std::unique_ptr<RingSampleSource<ControlLoop::SampleRing>> sampleSource;
    std::unique_ptr<RingEventSource<ControlLoop::EventRing>> eventSource;
    std::unique_ptr<Recorder> recorder;
    if (auto path = o.value("--session")) {
        RecorderOptions ro;
        ro.path = *path;
        ro.overwrite = true;
        ro.rigName = config.value("rig_name", std::string("simulated rig"));
        ro.configJson = config.dump(2);
        ro.operatorNotes = "needlesteer scenario " + name;
        ro.nominalRateHz = 1.0 / period;
        if (name == "target-tracking") {
            ro.plan.valid = true;
            ro.plan.target = {target.x(), target.y(), target.z()};
            ro.plan.targetRadius = 0.001;
        }
        sampleSource = std::make_unique<RingSampleSource<ControlLoop::SampleRing>>(stack.loop().samples());
        eventSource = std::make_unique<RingEventSource<ControlLoop::EventRing>>(stack.loop().events());
        recorder = std::make_unique<Recorder>(ro, *sampleSource, eventSource.get());
        recorder->start();
    }
    const RtSetupStatus rt = stack.start();
    if (rt.warning[0] != '\0') ctx.err << "needlesteer scenario: " << rt.warning.data() << "\n";
    stack.loop().join();

    // Summary.
    const LoopStatsSummary ls = stack.loop().stats().summary();
    Json summary;
    summary["scenario"] = name;
    summary["sim_time_s"] = tidy(stack.simRig().simTime());
    summary["time_mode"] = so.timeMode == LoopTimeMode::RealTime ? "real-time" : "simulated";
    const auto us = [](double s) { return tidy(s * 1e6); };
    summary["loop"] = {
        {"rate_hz", tidy(1.0 / period * (so.timeMode == LoopTimeMode::RealTime ? so.speed : 1.0))},
        {"cycles", ls.cycles},
        {"deadline_misses", ls.deadlineMisses},
        {"period_error_us",
         {{"p50", us(ls.periodError.p50)},
          {"p99", us(ls.periodError.p99)},
          {"p999", us(ls.periodError.p999)},
          {"max", us(ls.periodError.max)}}},
        {"compute_us",
         {{"p50", us(ls.computeTime.p50)}, {"p99", us(ls.computeTime.p99)}, {"max", us(ls.computeTime.max)}}},
        {"fk_iterations_max", ls.fkIterations.max},
        {"samples_dropped", stack.loop().samples().overflowCount()}};
    Json fj = Json::array();
    for (const auto& f : faults) {
        fj.push_back({{"kind", toString(f.kind)},
                      {"node", f.node == RigNode::Count ? "" : toString(f.node)},
                      {"detected_at_s", tidy(f.detectedAt)},
                      {"reaction", describeReactions(f.reactions)},
                      {"reaction_cycles", f.reactionCycles},
                      {"cycles_to_safe_state", f.cyclesToSafe}});
    }
    summary["faults"] = fj;
    summary["final_state"] = toString(stack.cycle().supervisor().state());
    // Punctures from the force record (the detector's events).
    ControlSnapshot snap;
    stack.cycle().fillSnapshot(snap);
    summary["punctures"] = snap.punctures;
    // What the phantom really did (ground truth: ruptures of the skin and the target).
    summary["phantom_punctures"] = stack.simRig().groundTruth().tissue.punctureCount;
    double peak = 0;
    for (double f : m.forces)
        peak = std::max(peak, f);
    summary["max_force_n"] = tidy(peak);
    if (name == "insertion") {
        // The first puncture: the skin. Peak before it, mean force over the 3 mm after it.
        std::size_t iPeak = 0;
        for (std::size_t i = 0; i < m.forces.size() && m.depths[i] < 0.012; ++i)
            if (m.forces[i] > m.forces[iPeak]) iPeak = i;
        double sum = 0;
        int n = 0;
        std::size_t iDrop = iPeak;
        while (iDrop < m.forces.size() && m.forces[iDrop] > 0.6 * m.forces[iPeak])
            ++iDrop;
        const double dropDepth = iDrop < m.depths.size() ? m.depths[iDrop] : 0;
        for (std::size_t i = iDrop; i < m.forces.size(); ++i) {
            if (m.depths[i] > dropDepth + 0.0005 && m.depths[i] < dropDepth + 0.0035) {
                sum += m.forces[i];
                ++n;
            }
        }
        summary["peak_force_n"] = tidy(m.forces.empty() ? 0 : m.forces[iPeak]);
        summary["post_puncture_force_n"] = tidy(n ? sum / n : 0);
        summary["puncture_depth_mm"] = tidy((m.depths.empty() ? 0 : m.depths[iPeak]) * 1e3);
        summary["final_depth_mm"] = tidy(stack.simRig().groundTruth().needleDepth * 1e3);
    } else if (name == "rcm-steering") {
        summary["rcm_drift_mm"] = tidy(rcmDrift * 1e3);
        summary["tip_arc_mm"] = tidy(std::max(0.0, tipArcMax - tipArcMin) * 1e3);
        summary["depth_mm"] = tidy(stack.simRig().groundTruth().needleDepth * 1e3);
    } else {
        summary["final_tip_error_mm"] = tidy(finalTipError < 0 ? -1 : finalTipError * 1e3);
        summary["target_reached"] = targetReached;
        summary["steps_taken"] = stepsTaken;
        summary["corrections"] = stack.cycle().procedure().corrections();
        summary["time_s"] = tidy(scenarioEnd);
        summary["target_mm"] = {tidy(target.x() * 1e3), tidy(target.y() * 1e3), tidy(target.z() * 1e3)};
    }
    if (holdTime > 0) {
        summary["hold"] = {{"seconds", tidy(static_cast<double>(hold.needleForce.size()) * period)},
                           {"force_pp_n", tidy(peakToPeak(hold.needleForce))},
                           {"force_hz", tidy(dominantFrequency(hold.needleForce, period))},
                           {"handle_force_pp_n", tidy(peakToPeak(hold.handleForce))},
                           {"depth_pp_mm", tidy(peakToPeak(hold.depth) * 1e3)}};
    }
    if (!so.tracePath.empty()) {
        Json tj = Json::array();
        for (can::TracingTransport* t : stack.traces()) {
            t->close();
            const can::TraceStats ts = t->traceStats();
            tj.push_back(
                {{"path", t->path()}, {"lines", ts.written}, {"lost", ts.overflow}, {"write_errors", ts.writeErrors}});
        }
        summary["trace"] = tj;
    }
    if (recorder) {
        if (name == "target-tracking") {
            SessionResult res;
            res.valid = true;
            res.targetReached = targetReached;
            res.tipToTargetDistance = std::max(0.0, finalTipError);
            res.finalDepth = stack.simRig().groundTruth().needleDepth;
            recorder->setResult(res);
        }
        recorder->stop();
        const RecorderStatus rs = recorder->status();
        summary["session"] = {{"path", recorder->path()},
                              {"state", toString(rs.state)},
                              {"samples_written", rs.samplesWritten},
                              {"message", rs.message}};
        if (rs.state == RecorderState::Fault) {
            ctx.out << (o.has("--json") ? summary.dump() : summary.dump(2)) << "\n";
            ctx.err << "needlesteer scenario: session recording failed: " << rs.message << "\n";
            return kExitRefused;
        }
    }
    ctx.out << (o.has("--json") ? summary.dump() : summary.dump(2)) << "\n";
    return kExitOk;
}

const CommandRegistration kScenario{Command{
    "scenario", "run a headless scenario on the simulated rig (insertion, rcm-steering, target-tracking)",
    "usage: needlesteer scenario NAME [--json] [--speed N] [--inject KIND[:ARG]@SECONDS]... [--session FILE]\n"
    "                            [--trace FILE] [--config FILE] [--seed N] [--handle-speed MM_PER_S]\n"
    "                            [--hand-rate HZ] [--depth MM] [--hold S]\n\n"
    "Runs the whole stack - the control loop, CANopen, the simulated rig and the phantom - with a\n"
    "scripted operator, and prints a JSON summary (one line with --json).\n\n"
    "Scenarios (the paper's experiments):\n"
    "  insertion        constant-speed insertion through the skin into the gelatin (Fig. 14):\n"
    "                   peak_force_n, post_puncture_force_n, puncture_depth_mm\n"
    "  rcm-steering     with the needle inserted, steer left, straight, right (Fig. 15): rcm_drift_mm, tip_arc_mm\n"
    "  target-tracking  aim, insert, check, steer, insert to the almond (Fig. 17): final_tip_error_mm,\n"
    "                   target_reached, steps_taken\n"
    "Every summary has loop.period_error_us.{p50,p99,p999,max}, loop.deadline_misses, loop.compute_us.p99\n"
    "and faults: [{kind, detected_at_s, reaction, cycles_to_safe_state}].\n\n"
    "Options:\n"
    "  --speed N       pace the loop in real time at N x the configured rate (0 < N <= 4); without it the\n"
    "                  loop runs in simulated time as fast as the machine allows\n"
    "  --inject K@S    inject a fault at S s of session time (0..60): heartbeat-loss:NODE, frame-loss:PERCENT, "
    "bus-off:BUS,\n"
    "                  encoder-stuck:CHAIN, encoder-jump:CHAIN:DEG, force-overload, force-nan,\n"
    "                  drive-fault:NODE, loop-stall:MS (0 < MS <= 5000; and the rig-sim fault names)\n"
    "                  a fault before the operator engaged ends the run half a second after it is latched\n"
    "  --trace FILE    candump log of every console frame (further buses: FILE.<bus>.log)\n"
    "  --session FILE  record the session (SQLite: every sample, event and the configuration)\n"
    "  --handle-speed V  insertion: the hand pushes the handle at V mm/s (default 10; the needle follows at V/2)\n"
    "  --depth MM      insertion: stop at this needle depth and hold (default 30; the almond is 35.5-44.5)\n"
    "  --hand-rate HZ  insertion: the hand's target is moved in steps HZ times a second (the GUI script's\n"
    "                  ~30 Hz timer), not every cycle\n"
    "  --hold S        insertion, target-tracking: hold the hand still for S s at the end (at --depth, at the\n"
    "                  target) and report hold: {seconds, force_pp_n, force_hz, handle_force_pp_n, depth_pp_mm}\n"
    "                  (measured from 0.5 s after the hand stopped)\n"
    "punctures is what the console's detector reported, phantom_punctures what the phantom really did.\n",
    runScenario}};

} // namespace
} // namespace ns::cli
