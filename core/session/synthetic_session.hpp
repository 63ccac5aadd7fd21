#pragma once
// A plausible recorded procedure, made up from a simple model (not the simulator): set target,
// align the needle on the planned line, insert with a puncture-shaped force (skin tenting, drop,
// friction), check (with a clutch and a transient sensor fault), steer into the target capsule
// (second puncture), done. Deterministic for a given seed and far faster than real time (no
// simulated rig), so the session tests, the session benchmark and `needlesteer session synth`
// record and replay long sessions with it. SI units like ControlSample.
#include "core/session/sample_source.hpp"
#include "core/session/session_types.hpp"

#include <cstdint>
#include <deque>
#include <vector>

namespace ns {

struct SyntheticOptions {
    double seconds = 60;  ///< duration of the procedure (the phases scale with it)
    double rateHz = 1000; ///< loop rate
    std::uint64_t seed = 1;
};

class SyntheticProcedure {
public:
    explicit SyntheticProcedure(SyntheticOptions options = {});

    std::uint64_t totalSamples() const { return total_; }
    std::uint64_t produced() const { return index_; }
    bool done() const { return index_ >= total_; }
    /// The next cycle's sample (past the end it repeats the final pose with time going on).
    ControlSample next();
    /// Events that happened up to the last sample given by next(), oldest first.
    std::size_t popEvents(std::span<SessionEvent> out);
    std::size_t pendingEvents() const { return events_.size(); }

    SessionPlan plan() const { return plan_; }
    /// The result as judged from the final sample (valid once done()).
    SessionResult result() const;
    /// Depths (m) at which the model punctures the skin and the target capsule.
    double skinPunctureDepth() const { return skinPunctureDepth_; }
    double capsulePunctureDepth() const { return capsulePunctureDepth_; }

private:
    void pushEvent(double t, SessionEventKind kind, std::uint8_t from, std::uint8_t to, const char* reason,
                   double v0 = 0, double v1 = 0);
    double gaussian();
    double depthAt(double t) const;
    void anglesAt(double t, double& a, double& b) const;
    /// The cycle's timing (wake-up lateness, compute time) and its time stamp.
    void timeCycle(ControlSample& s, double tNominal, double dt);
    /// Milestone i of the procedure (step, supervisor mode, events) at `time`.
    void reachMilestone(int milestone, double time);
    void setMode(double time, SafetyState to, const char* reason);
    void setStep(double time, ProcedureStep to, const char* reason);
    /// The needle force (N) at `depth` (m): skin, gelatin, capsule; punctures become events.
    double needleForce(double depth, double time);

    SyntheticOptions options_;
    std::uint64_t total_ = 0;
    std::uint64_t index_ = 0;
    std::uint64_t rng_ = 0;
    SessionPlan plan_;
    double alignA_ = 0, alignB_ = 0; // aim after align (slightly off the line)
    double finalA_ = 0, finalB_ = 0; // aim after steering (on the line)
    double insertDepth_ = 0, finalDepth_ = 0;
    double skinPunctureDepth_ = 0, capsulePunctureDepth_ = 0, capsuleSurfaceDepth_ = 0;
    bool skinPunctured_ = false, capsulePunctured_ = false;
    double peakForce_ = 0;
    double filtered_ = 0;
    int nextMilestone_ = 0;
    SafetyState mode_ = SafetyState::Ready;
    std::uint8_t teleopMode_ = 0; ///< TeleopMode value (4 = Clutch)
    ProcedureStep step_ = ProcedureStep::SetTargetAndEntry;
    ControlSample last_{};
    std::deque<SessionEvent> events_;
};

/// SampleSource + EventSource over a SyntheticProcedure: gives at most `maxPerPop` samples per
/// pop (0: as many as asked) until the procedure is done. Accelerated: as fast as it is drained.
class SyntheticSource : public SampleSource, public EventSource {
public:
    explicit SyntheticSource(SyntheticProcedure& procedure, std::size_t maxPerPop = 0)
        : procedure_(procedure), maxPerPop_(maxPerPop)
    {
    }
    std::size_t pop(std::span<ControlSample> out) override;
    std::size_t pop(std::span<SessionEvent> out) override;

private:
    SyntheticProcedure& procedure_;
    std::size_t maxPerPop_;
};

} // namespace ns
