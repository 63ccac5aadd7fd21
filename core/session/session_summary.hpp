#pragma once
// What a recorded session amounts to, computed from its samples and events: the procedure's
// steps and their durations, loop timing statistics, punctures and faults, the final pose.
// Shared by `needlesteer session info` and the PDF report. SI units.
#include "core/session/session_reader.hpp"

#include <cstdint>
#include <optional>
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
};

/// Reads every block once. Throws SessionError if a block is damaged.
SessionSummary summarizeSession(const SessionReader& reader);

/// Distance of point p from the line through a and b, and the position along it (m).
void projectOnLine(const std::array<double, 3>& a, const std::array<double, 3>& b, const std::array<double, 3>& p,
                   double& along, double& distance);

} // namespace ns
