#include "app/scenario/scenario_run.hpp"

#include <algorithm>
#include <cmath>

namespace ns::scenario {
namespace {

Json loopJson(const LoopStatsSummary& ls, double rateHz, std::uint64_t samplesDropped)
{
    const auto us = [](double s) { return tidy(s * 1e6); };
    return {{"rate_hz", tidy(rateHz)},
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
            {"samples_dropped", samplesDropped}};
}

Json faultsJson(const std::vector<FaultSeen>& faults)
{
    Json fj = Json::array();
    for (const auto& f : faults) {
        fj.push_back({{"kind", toString(f.kind)},
                      {"node", f.node == RigNode::Count ? "" : toString(f.node)},
                      {"detected_at_s", tidy(f.detectedAt)},
                      {"reaction", describeReactions(f.reactions)},
                      {"reaction_cycles", f.reactionCycles},
                      {"cycles_to_safe_state", f.cyclesToSafe}});
    }
    return fj;
}

Json holdJson(const RunRecord& r, double period)
{
    return {{"seconds", tidy(static_cast<double>(r.holdForce.size()) * period)},
            {"force_pp_n", tidy(peakToPeak(r.holdForce))},
            {"force_hz", tidy(dominantFrequency(r.holdForce, period))},
            {"handle_force_pp_n", tidy(peakToPeak(r.holdHandleForce))},
            {"depth_pp_mm", tidy(peakToPeak(r.holdDepth) * 1e3)}};
}

} // namespace

void StackPort::send(const OperatorCommand& command)
{
    stack_.loop().sendCommand(command);
}

void StackPort::moveHand(const Vec3& mu, double handle)
{
    stack_.simRig().virtualOperator().setTargetPose(mu, handle);
}

ScenarioRun::ScenarioRun(sim::SimStack& stack, Scenario& scenario, std::vector<Injection> injections)
    : stack_(stack), scenario_(scenario), injections_(std::move(injections)), port_(stack),
      hand_(port_, stack.cycle().teleoperation(), stack.simRig().groundTruth().handlePosition)
{
    stack_.setWorldHook([this](double t) { onWorld(t); });
}

Observation ScenarioRun::observe(double t) const
{
    const ControlCycle& cy = stack_.cycle();
    Observation o;
    o.t = t;
    o.dt = stack_.period();
    o.state = cy.supervisor().state();
    o.step = cy.procedure().step();
    o.measurements = cy.procedure().measurements();
    o.sample = cy.sample();
    if (cy.breach().hasStructure()) o.breachDistance = cy.breach().distance();
    o.needleHold = cy.supervisor().outputs().needleHold;
    return o;
}

void ScenarioRun::onWorld(double t)
{
    if (sessionOrigin_ < 0) sessionOrigin_ = t;
    applyInjections(t);
    noteFaults();
    Observation o = observe(t);
    record(t, o.sample);
    const sim::SimGroundTruth truth = stack_.simRig().groundTruth();
    o.truth = &truth;
    scenario_.step(o, hand_);
    endWhenDone(t, o.faulted());
}

void ScenarioRun::applyInjections(double t)
{
    // Injected faults at their time, on the session clock the faults and samples are reported on.
    const double period = stack_.period();
    for (auto& inj : injections_) {
        if (inj.done || t - sessionOrigin_ < inj.at) continue;
        inj.done = true;
        if (inj.stallMs > 0) {
            // The controller does not run for MS: the world goes on without it.
            const auto periods = static_cast<std::uint32_t>(std::ceil(inj.stallMs * 1e-3 / period));
            for (std::uint32_t i = 0; i < periods; ++i)
                stack_.simRig().step(period);
            stack_.loop().reportStall(periods);
        } else {
            stack_.simRig().apply(inj.fault);
        }
    }
}

void ScenarioRun::noteFaults()
{
    const SafetyOutputs& so = stack_.cycle().supervisor().outputs();
    for (std::size_t i = 0; i < so.faultCount; ++i) {
        const ActiveFault& f = so.faults[i];
        const bool known = std::any_of(faults_.begin(), faults_.end(),
                                       [&](const FaultSeen& s) { return s.kind == f.kind && s.node == f.node; });
        if (!known)
            faults_.push_back(
                {f.kind, f.node, f.detectedAt, so.reactions, so.cyclesToSafeState, so.reactionLatencyCycles});
    }
}

void ScenarioRun::record(double t, const ControlSample& s)
{
    if (std::lround(t / stack_.period()) % 10 == 0) {
        record_.times.push_back(s.time);
        record_.forces.push_back(s.forceFiltered);
        record_.depths.push_back(s.needleDepth);
    }
    const double holdStart = scenario_.holdSince();
    if (holdStart >= 0 && t - holdStart >= 0.5) {
        record_.holdForce.push_back(s.forceFiltered);
        record_.holdHandleForce.push_back(s.handleForceCommand);
        record_.holdDepth.push_back(s.needleDepth);
    }
    const ProcedureStep step = stack_.cycle().procedure().step();
    if (step != lastStep_) {
        lastStep_ = step;
        ++record_.stepsTaken;
    }
}

void ScenarioRun::endWhenDone(double t, bool faulted)
{
    // A run ends when its script finished, at the limit, or half a second after a fault that an
    // injection caused (whatever the state: a fault before the operator engaged ends it too).
    if (faulted && !injections_.empty() && t - scenario_.stateSince() > 0.5) faultEnded_ = true;
    if ((scenario_.finished() || faultEnded_) && record_.endTime == 0) {
        record_.endTime = t;
        stack_.loop().requestStop();
    }
    if (t - sessionOrigin_ > kLimitS + scenario_.options().holdTime) stack_.loop().requestStop();
}

const RunRecord& ScenarioRun::finish()
{
    record_.finalDepth = stack_.simRig().groundTruth().needleDepth;
    record_.corrections = stack_.cycle().procedure().corrections();
    return record_;
}

Json ScenarioRun::summarize(bool realTime, double speed)
{
    const RunRecord& r = finish();
    const double period = stack_.period();
    Json s = scenario_.summarize(r);
    s["scenario"] = std::string(scenario_.name());
    s["sim_time_s"] = tidy(stack_.simRig().simTime());
    s["time_mode"] = realTime ? "real-time" : "simulated";
    s["loop"] = loopJson(stack_.loop().stats().summary(), 1.0 / period * (realTime ? speed : 1.0),
                         stack_.loop().samples().overflowCount());
    s["faults"] = faultsJson(faults_);
    // Every --inject and whether it fired: one timed after the run's end never does (issue 16).
    s["injections"] = Json::array();
    for (const Injection& inj : injections_)
        s["injections"].push_back({{"spec", inj.text}, {"at_s", tidy(inj.at)}, {"fired", inj.done}});
    s["final_state"] = toString(stack_.cycle().supervisor().state());
    // Punctures from the force record (the detector's events) and what the phantom really did.
    ControlSnapshot snap;
    stack_.cycle().fillSnapshot(snap);
    s["punctures"] = snap.punctures;
    s["phantom_punctures"] = stack_.simRig().groundTruth().tissue.punctureCount;
    double peak = 0;
    for (double f : r.forces)
        peak = std::max(peak, f);
    s["max_force_n"] = tidy(peak);
    if (scenario_.options().holdTime > 0) s["hold"] = holdJson(r, period);
    return s;
}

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

double peakToPeak(const std::vector<double>& v)
{
    if (v.empty()) return 0;
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    return *hi - *lo;
}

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

} // namespace ns::scenario
