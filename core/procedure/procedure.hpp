#pragma once
// The procedure of the paper's experiment (section IV.C) as an explicit state machine:
//   SetTargetAndEntry -> Align -> Insert -> Check -> Steer -> Insert ... until the tip is at the
//   target -> Retract -> Done.
// Each step has entry conditions, an instruction for the operator in plain words, and the
// measurement that ends it (alignment error angle, tip-to-target distance, depth). The
// procedure guides and measures; it does not move the robot (the teleoperation mode is chosen
// by the operator, the safety supervisor has the last word). Real-time safe: update() and
// request() allocate nothing; events are fixed-size.
//
// Geometry (KINEMATICS.md, slave): the RCM is the entry point on the skin and the origin; the
// needle points along -R z into the body and its tip is at -depth R z.
#include "core/kinematics/slave_kinematics.hpp"

#include <array>
#include <cstdint>
#include <string>

namespace ns {

enum class ProcedureStep : std::uint8_t { SetTargetAndEntry, Align, Insert, Check, Steer, Retract, Done, Count };
const char* toString(ProcedureStep s);

enum class ProcedureTrigger : std::uint8_t {
    PlanConfirmed,    ///< operator: target and entry set (checked: reachable through the RCM)
    AlignmentReached, ///< measured: alignment error below the tolerance
    Pause,            ///< operator: stop inserting and check
    DepthReached,     ///< measured: the tip is level with the target (or past it)
    TargetReached,    ///< measured: tip-to-target distance within the tolerance
    Correct,          ///< operator, in Check: steer
    Continue,         ///< operator, in Check: insert further (only while aligned)
    StartRetract,     ///< operator: retract (done, or abort)
    Retracted,        ///< measured: needle out
    Restart,          ///< operator, when Done: a new plan
    Count
};
const char* toString(ProcedureTrigger t);

enum class EndingMeasurement : std::uint8_t { None, AlignmentError, TipToTarget, Depth };
const char* toString(EndingMeasurement m);

enum class ProcedureRefusal : std::uint8_t {
    None,
    NotAllowedInStep,
    PlanNotSet,
    TargetUnreachable, ///< outside the needle's stroke or the slave's tilt cone
    Misaligned,        ///< Continue / Insert while the needle does not point at the target
    NotRetracted
};
const char* toString(ProcedureRefusal r);

struct StepInfo {
    const char* instruction;    ///< what the operator does now, in plain words
    const char* entryCondition; ///< what must hold to enter the step
    const char* endsWhen;       ///< the measurement that ends it
    EndingMeasurement measurement;
};
StepInfo stepInfo(ProcedureStep s);

struct ProcedureConfig {
    double alignmentTolerance =
        1.0 * 3.14159265358979323846 / 180; ///< rad, needle axis vs direction to target (1 deg: 0.7 mm at 40 mm)
    double targetTolerance = 0.001;         ///< m, tip-to-target distance
    double retractedDepth = 0.0005;         ///< m
    double needleStroke = 0.080;            ///< m, reach along the needle
    double tiltLimit = 25.0 * 3.14159265358979323846 / 180; ///< rad, the slave's tilt cone
    /// m, the least distance the planned path may pass a critical structure's wall (the plan check,
    /// core/planning; key clearance_margin_mm)
    double clearanceMargin = 0.003;
    /// m, the breach warning (core/planning/breach_monitor): warn when the tip is within
    /// breachWarning of the structure's wall, hold the needle within breachHold (keys
    /// breach_warning_mm, breach_hold_mm; hold < warning)
    double breachWarning = 0.003;
    double breachHold = 0.0015;
};

/// The plan: the entry point (where the slave's RCM sits on the skin) and the target, both in
/// one frame whose axes are the slave base frame's (e.g. the phantom's), m.
struct ProcedurePlan {
    Vec3 entry = Vec3::Zero();
    Vec3 target = Vec3::Zero();
    bool set = false;
    /// The target as the slave sees it: relative to the RCM.
    Vec3 targetFromRcm() const { return target - entry; }
};

struct ProcedureMeasurements {
    double alignmentError = 0; ///< rad, angle between the needle axis and the RCM -> target direction
    double tipToTarget = 0;    ///< m
    double depth = 0;          ///< m, needle depth past the RCM
    double depthToTarget = 0;  ///< m, along the needle: target's projection - depth (> 0: still ahead)
};

/// Measurements from the slave pose, the needle depth and the plan's target.
ProcedureMeasurements measureProcedure(const SlavePose& pose, double depth, const Vec3& target);

struct ProcedureEvent {
    double time = 0;
    ProcedureStep from = ProcedureStep::SetTargetAndEntry;
    ProcedureStep to = ProcedureStep::SetTargetAndEntry;
    ProcedureTrigger trigger = ProcedureTrigger::PlanConfirmed;
    ProcedureRefusal refusal = ProcedureRefusal::None; ///< != None: refused (from == to)
    EndingMeasurement measurement = EndingMeasurement::None;
    double value = 0; ///< the measurement behind the transition (SI: rad or m)
};
std::string describe(const ProcedureEvent& e);

struct ProcedureRequestResult {
    bool accepted = false;
    ProcedureRefusal refusal = ProcedureRefusal::None;
    ProcedureStep step = ProcedureStep::SetTargetAndEntry;
};

class Procedure {
public:
    static constexpr std::size_t kMaxEvents = 8;

    explicit Procedure(const ProcedureConfig& config = {});

    /// Sets the plan (SetTargetAndEntry only). Not a transition: confirm it with PlanConfirmed.
    bool setPlan(const Vec3& entry, const Vec3& target);
    /// The same with the entry point at the origin (target given relative to the RCM).
    bool setTarget(const Vec3& target) { return setPlan(Vec3::Zero(), target); }
    /// Operator requests; entry conditions checked against the latest measurements.
    ProcedureRequestResult request(ProcedureTrigger trigger, double time);
    /// One cycle: takes the measurements and fires the measured transitions. Returns the step.
    ProcedureStep update(const ProcedureMeasurements& m, double time);

    ProcedureStep step() const { return step_; }
    const ProcedurePlan& plan() const { return plan_; }
    const ProcedureMeasurements& measurements() const { return m_; }
    /// The current step's ending measurement value (rad or m), for the GUI's progress display.
    double endingValue() const;
    /// Number of Insert/Steer rounds so far (the paper's "repeat (2) and (3)").
    int corrections() const { return corrections_; }

    /// Events since the last take (fixed-size; overflow counted).
    std::size_t eventCount() const { return eventCount_; }
    const ProcedureEvent& event(std::size_t i) const { return events_[i]; }
    std::uint32_t eventsDropped() const { return eventsDropped_; }
    void clearEvents()
    {
        eventCount_ = 0;
        eventsDropped_ = 0;
    }

private:
    bool fire(ProcedureTrigger trigger, double time, ProcedureRefusal& why);
    void pushEvent(const ProcedureEvent& e);
    bool targetReachable(const Vec3& target) const;

    ProcedureConfig config_;
    ProcedureStep step_ = ProcedureStep::SetTargetAndEntry;
    ProcedurePlan plan_{};
    ProcedureMeasurements m_{};
    int corrections_ = 0;
    bool depthArmed_ = false; ///< DepthReached fires on the crossing only
    std::array<ProcedureEvent, kMaxEvents> events_{};
    std::size_t eventCount_ = 0;
    std::uint32_t eventsDropped_ = 0;
};

} // namespace ns
