#pragma once
// A scenario on the whole simulated stack (loop, CANopen, simulated rig and phantom): the world
// hook shows the script what the console shows, applies the injected faults at their time,
// records the figures the summaries need, and stops the loop when the script is done.
#include "app/scenario/scenario.hpp"
#include "hardware/sim/sim_stack.hpp"

#include <string>
#include <vector>

namespace ns::scenario {

/// One --inject, parsed once: a rig fault (SimRig::parseFault) or a loop stall, and its time.
struct Injection {
    std::string text;      ///< as given, for messages
    double at = 0;         ///< s of session time
    double stallMs = 0;    ///< loop-stall:MS (> 0), else a rig fault
    sim::SimFault fault{}; ///< the rig fault, checked against the configuration
    bool done = false;
};

/// A fault as first latched by the supervisor, with the reaction it had then.
struct FaultSeen {
    FaultKind kind;
    RigNode node;
    double detectedAt;
    std::uint16_t reactions;
    std::uint32_t cyclesToSafe;
    std::uint32_t reactionCycles;
};

/// The script's hand and buttons on the stack: the loop's command queue, the simulated master's
/// virtual operator.
class StackPort : public OperatorPort {
public:
    explicit StackPort(sim::SimStack& stack) : stack_(stack) {}
    void send(const OperatorCommand& command) override;
    void moveHand(const Vec3& mu, double handle) override;

private:
    sim::SimStack& stack_;
};

class ScenarioRun {
public:
    /// A run ends at this session time (s, plus the scenario's hold) whatever happened.
    static constexpr double kLimitS = 60;

    /// Installs the world hook on the booted stack (before stack.start()); both must outlive the run.
    ScenarioRun(sim::SimStack& stack, Scenario& scenario, std::vector<Injection> injections = {});
    ScenarioRun(const ScenarioRun&) = delete;
    ScenarioRun& operator=(const ScenarioRun&) = delete;

    /// One world step at sim time t (the world hook).
    void onWorld(double t);
    /// After the loop joined: what the run recorded (end depth and corrections filled in).
    const RunRecord& finish();
    /// The summary: scenario, loop, faults, injections ([{spec, at_s, fired}]: an injection timed
    /// after the run's end has "fired": false), final state, punctures, forces, the scenario's own
    /// figures and the hold; `realTime` / `speed`: the loop's time mode (SimStackOptions).
    Json summarize(bool realTime, double speed);
    const std::vector<FaultSeen>& faults() const { return faults_; }

private:
    Observation observe(double t) const;
    void applyInjections(double t);
    void noteFaults();
    void record(double t, const ControlSample& s);
    void endWhenDone(double t, bool faulted);

    sim::SimStack& stack_;
    Scenario& scenario_;
    std::vector<Injection> injections_;
    StackPort port_;
    ScriptedHand hand_;
    RunRecord record_;
    std::vector<FaultSeen> faults_;
    ProcedureStep lastStep_ = ProcedureStep::SetTargetAndEntry;
    double sessionOrigin_ = -1; ///< simulated time of the loop's first cycle: session time 0
    bool faultEnded_ = false;
};

/// "needle hold, slave quick stop, ..." for a supervisor reaction mask ("none" for 0).
std::string describeReactions(std::uint16_t reactions);
double peakToPeak(const std::vector<double>& v);
/// The strongest frequency (Hz) of a signal sampled every `dt` s, its mean removed: the peak of a
/// discrete Fourier transform over 0.2-100 Hz in 0.05 Hz steps (0 for a constant signal).
double dominantFrequency(const std::vector<double>& v, double dt);

} // namespace ns::scenario
