#pragma once
// What a recorded session amounts to, computed from its samples and events: the procedure's
// steps and their durations, loop timing statistics, punctures and faults, the final pose.
// Shared by `needlesteer session info` and the PDF report. SI units.
//
// Insertion passes: every accepted "target set" operator event starts a pass under that plan
// (a session without such events has one pass under the stored plan). Each pass is judged from
// its own samples: the tip at the deepest point, the closest approach to the target, and the
// verdict that follows from those figures and the acceptance radius (PassVerdict).
#include "core/session/session_reader.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ns {

struct StepInterval {
    ProcedureStep step = ProcedureStep::SetTargetAndEntry;
    double start = 0; ///< s
    double end = 0;   ///< s
    double duration() const { return end - start; }
};

struct LoopStatistics {
    std::uint64_t samples = 0;
    double meanPeriod = 0; ///< s, between consecutive sample times
    double periodErrorP50 = 0, periodErrorP90 = 0, periodErrorP99 = 0, periodErrorP999 = 0, periodErrorMax = 0; ///< s
    double computeP50 = 0, computeP99 = 0, computeMax = 0;                                                      ///< s
    std::uint64_t lateCycles = 0; ///< period error above half the nominal period
    std::uint64_t gaps = 0;       ///< sample-time steps above 1.5 nominal periods
    std::uint64_t fkFailures = 0; ///< samples whose FK status is not 0
};

/// Limits the recorded loop timing is judged against (s; counts). Defaults from the nominal
/// period: a wake-up more than one period late means a missed cycle; any gap in the record means
/// cycles without a sample; more than 0.1 % late cycles means the loop did not keep its rate.
struct LoopLimits {
    double maxPeriodError = 1e-3;
    std::uint64_t maxGaps = 0;
    double maxLateFraction = 1e-3;
    double maxCompute = 0.5e-3;
    static LoopLimits forNominalPeriod(double period);
};

/// One loop-timing figure outside its limit: what was measured and what it means (plain words).
struct LoopWarning {
    std::string what;
    std::string meaning;
};

/// The warnings for loop statistics against the limits (empty: all within).
std::vector<LoopWarning> loopWarnings(const LoopStatistics& loop, double nominalPeriod, const LoopLimits& limits);

enum class PassVerdict : std::uint8_t {
    NotInserted,       ///< the needle never went past the entry under this plan
    Reached,           ///< the tip at the deepest point is within the acceptance radius
    ReachedThenPassed, ///< within the radius on the way, outside it at the deepest point
    NotReached,        ///< never within the radius
};
/// "Target reached", "Target reached, then passed", "Target NOT reached", "No insertion".
const char* toString(PassVerdict v);

/// The tip at one sample of a pass, measured against the pass's plan.
struct TipAtSample {
    ControlSample sample{};
    double toTarget = 0;      ///< m, tip to the target centre
    double lineDeviation = 0; ///< m, tip from the planned line
};

/// One plan and the insertion made under it.
struct InsertionPass {
    int number = 1;           ///< 1-based
    double start = 0;         ///< s, the plan was set
    double end = 0;           ///< s, the next plan was set or the session ended
    SessionPlan plan;         ///< entry, target, acceptance radius
    bool planRounded = false; ///< target known only from the event text (0.1 mm)
    std::size_t samples = 0;
    bool inserted = false;
    TipAtSample deepest;                      ///< the first sample at the largest depth of the pass
    TipAtSample closest;                      ///< the inserted sample closest to the target
    std::optional<double> procedureReachedAt; ///< s, the procedure's target-reached transition
    PassVerdict verdict = PassVerdict::NotInserted;
};

/// The pass verdict from its figures (the rule in PassVerdict).
PassVerdict judgePass(const InsertionPass& pass);

/// The plans of a session: accepted "target set ... (x, y, z) mm" operator events, the last one
/// taken from the stored plan when it matches; else the stored plan from `from`. Times in s.
struct TimedPlan {
    double time = 0;
    SessionPlan plan;
    bool rounded = false;
};
std::vector<TimedPlan> sessionPlans(const SessionInfo& info, const std::vector<SessionEvent>& events);

/// Parses "target set at (x, y, z) mm" / "target set: ... (x, y, z) mm" (locale-independent);
/// nullopt for anything else (a refused target, another event).
std::optional<std::array<double, 3>> parseTargetSetReason(std::string_view reason);

struct SessionSummary {
    std::vector<StepInterval> steps; ///< consecutive, from the samples' step field
    LoopStatistics loop;
    std::size_t faults = 0;
    std::size_t punctures = 0;
    double maxForce = 0; ///< N, filtered
    double maxDepth = 0; ///< m
    ControlSample finalSample{};
    /// Final tip to the planned target (m), when the plan is known.
    std::optional<double> finalTipToTarget;
    /// Final tip's distance from the planned line (m), when the plan is known.
    std::optional<double> finalLineDeviation;
    /// One per plan, in time order; a session without a plan has one pass with plan.valid false.
    std::vector<InsertionPass> passes;
    double nominalPeriod = 1e-3; ///< s
    std::vector<LoopWarning> loopWarnings;
};

/// Reads every block once; the first damaged block's error instead of a summary.
Result<SessionSummary> summarizeSession(const SessionReader& reader);

/// Distance of point p from the line through a and b, and the position along it (m).
void projectOnLine(const std::array<double, 3>& a, const std::array<double, 3>& b, const std::array<double, 3>& p,
                   double& along, double& distance);

} // namespace ns
