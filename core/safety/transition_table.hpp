#pragma once
// The safety supervisor's transition table, queried from outside: which transitions a state
// allows, with the table's guards (the GUI's buttons follow it instead of a copy of its rules).
// The table itself lives in supervisor.cpp; Supervisor::request() goes through the same function.
#include "core/safety/supervisor.hpp"

#include <cstdint>

namespace ns {

/// What the table's guards look at (besides the state and the trigger).
struct TransitionFacts {
    bool needleRetracted = true; ///< needle depth <= SafetyConfig::retractedDepth
    bool booted = true;          ///< the boot completed (re-arm then leads to Ready, else to Off)
    bool needleHeld = false;     ///< the needle hold is latched (NeedleHoldStatus): no steering; re-arm releases it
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

/// One trigger's bit in an allowedTriggers() mask.
constexpr std::uint32_t triggerBit(SafetyTrigger trigger)
{
    return std::uint32_t{1} << static_cast<unsigned>(trigger);
}
static_assert(static_cast<unsigned>(SafetyTrigger::Count) <= 32, "a trigger mask holds every trigger");

/// Every trigger the table accepts from `from` with these guard facts (triggerBit() bits): the
/// operator's allowed actions are read from here, not re-derived. Real-time safe.
inline std::uint32_t allowedTriggers(SafetyState from, const TransitionFacts& facts = {})
{
    std::uint32_t mask = 0;
    for (unsigned t = 0; t < static_cast<unsigned>(SafetyTrigger::Count); ++t)
        if (isAllowed(from, static_cast<SafetyTrigger>(t), facts)) mask |= triggerBit(static_cast<SafetyTrigger>(t));
    return mask;
}

} // namespace ns
