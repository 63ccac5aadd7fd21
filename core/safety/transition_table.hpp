#pragma once
// The safety supervisor's transition table, queried from outside: which transitions a state
// allows, with the table's guards (the GUI's buttons follow it instead of a copy of its rules).
// The table itself lives in supervisor.cpp; Supervisor::request() goes through the same function.
#include "core/safety/supervisor.hpp"

namespace ns {

/// What the table's guards look at (besides the state and the trigger).
struct TransitionFacts {
    bool needleRetracted = true; ///< needle depth <= SafetyConfig::retractedDepth
    bool booted = true;          ///< the boot completed (re-arm then leads to Ready, else to Off)
};

/// The state the table leads to from `from` on `trigger` (its first row whose guard holds), or
/// SafetyState::Count when there is no such row (a request would be refused as
/// NotAllowedInState). The re-arm's own refusals (a cause still present, the stop still pressed)
/// are not rows: Supervisor::request() checks them before the table. Real-time safe.
SafetyState transitionTarget(SafetyState from, SafetyTrigger trigger, const TransitionFacts& facts);
inline bool isAllowed(SafetyState from, SafetyTrigger trigger, const TransitionFacts& facts)
{
    return transitionTarget(from, trigger, facts) != SafetyState::Count;
}

} // namespace ns
