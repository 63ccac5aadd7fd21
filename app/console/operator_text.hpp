#pragma once
// The console's words and buttons from the loop's snapshot, as plain functions (GUI thread, edge
// code): which operator actions are accepted now (from the supervisor's transition table and the
// procedure step), the Now panel's instruction and measurement with their tolerances, the notice
// an event gives (a refusal with its reason and what to do, "Target reached"), fault reasons per
// kind, which steps count as done, and the question before quitting. Degrees and millimetres here
// (the edge); the snapshot is SI.
#include "core/control/control_cycle.hpp"
#include "core/procedure/reach.hpp"
#include "core/safety/transition_table.hpp"
#include "ui/view_state.hpp"

#include <cstdint>
#include <string>

namespace ns::app {

/// The configured limits the snapshot does not carry (from the cycle's configuration).
struct OperatorLimits {
    ProcedureConfig procedure{};                           ///< tolerances, reach limits
    double retractedDepth = SafetyConfig{}.retractedDepth; ///< m, the supervisor's guard
};

/// A snapshot with what the words and buttons need besides it.
struct OperatorState : ControlSnapshot {
    TransitionFacts transitionFacts{}; ///< the table's guard facts (booted: true from Ready on)
    bool emergencyStopPressed = false; ///< the stop is latched (its fault's cause present)
    ProcedureConfig procedureLimits{};
};
/// The guard facts from the needle depth (booted: the console's rig has absolute encoders, no
/// homing; re-arm has a row for every case), the stop's latch from
/// the emergency-stop fault's cause.
OperatorState operatorStateOf(const ControlSnapshot& snapshot, const OperatorLimits& limits);

/// The procedure trigger the "next step" button sends in a step (Count: none for that step).
ProcedureTrigger nextStepTrigger(ProcedureStep step);

/// The operator actions accepted now (ProcedureAction bits): the safety transitions from the
/// supervisor's own table (ns::isAllowed with the snapshot's guard facts), narrowed by the
/// procedure step (e.g. Lock orientation from Align once the step says the needle is aligned).
std::uint32_t operatorActions(const OperatorState& snapshot);
/// What the Now panel tells the operator to do, current in every state (stop, fault, clutch,
/// engaged or not, the step); plain words with the keys.
std::string operatorInstruction(const OperatorState& snapshot);
/// The step's numbers with their tolerances ("Alignment error 1.41 deg (tolerance 1.00 deg); ...").
std::string operatorMeasurement(const OperatorState& snapshot);
/// "Alignment tolerance 1.0 deg; target acceptance radius 1.0 mm".
std::string toleranceText(const ProcedureConfig& limits);
/// The notice an event gives the operator (a refusal with its reason and what to do, "Target
/// reached ..."); empty when the event has nothing the operator must read.
std::string noticeFor(const SessionEvent& event, const OperatorState& snapshot);
/// "Distance to vessel: 4.2 mm" from the loop's breach monitor ("" without a critical structure).
std::string clearanceText(const OperatorState& snapshot);
/// The breach warning or the needle hold with what to do ("" when clear).
std::string clearanceAlertText(const OperatorState& snapshot);
/// What was measured for a latched fault, per kind ("" when the kind carries no value).
std::string faultReason(const ActiveFault& fault);
/// What to do about a fault of this kind before re-arming.
std::string faultRemedyText(FaultKind kind);
/// Whether leaving `from` by `trigger` means the step's ending condition was met (ticked as
/// done); depth: the needle depth then (m).
bool stepCompletedBy(ProcedureStep from, ProcedureTrigger trigger, double depth, const ProcedureConfig& limits);
/// The question asked before the console quits (needle inserted or robot engaged): what the rig
/// will do. Empty: quit without asking.
std::string quitWarning(const OperatorState& snapshot);

} // namespace ns::app
