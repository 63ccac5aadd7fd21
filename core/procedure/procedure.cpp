#include "core/procedure/procedure.hpp"

#include "core/procedure/reach.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace ns {
namespace {

using P = ProcedureStep;
using T = ProcedureTrigger;

enum class Guard : std::uint8_t { None, PlanValid, Aligned, AtTarget, AtTargetDepth, NeedleOut };

struct Row {
    P from;
    T trigger;
    P to;
    Guard guard;
};

constexpr std::array kTable = {
    Row{P::SetTargetAndEntry, T::PlanConfirmed, P::Align, Guard::PlanValid},
    Row{P::Align, T::AlignmentReached, P::Insert, Guard::Aligned},
    Row{P::Align, T::StartRetract, P::Retract, Guard::None},
    Row{P::Insert, T::TargetReached, P::Retract, Guard::AtTarget},
    Row{P::Insert, T::DepthReached, P::Check, Guard::AtTargetDepth},
    Row{P::Insert, T::Pause, P::Check, Guard::None},
    Row{P::Insert, T::StartRetract, P::Retract, Guard::None},
    Row{P::Check, T::TargetReached, P::Retract, Guard::AtTarget},
    Row{P::Check, T::Correct, P::Steer, Guard::None},
    Row{P::Check, T::Continue, P::Insert, Guard::Aligned},
    Row{P::Check, T::StartRetract, P::Retract, Guard::None},
    Row{P::Steer, T::TargetReached, P::Retract, Guard::AtTarget},
    Row{P::Steer, T::AlignmentReached, P::Insert, Guard::Aligned},
    Row{P::Steer, T::StartRetract, P::Retract, Guard::None},
    Row{P::Retract, T::Retracted, P::Done, Guard::NeedleOut},
    Row{P::Done, T::Restart, P::SetTargetAndEntry, Guard::None},
};

constexpr std::array<StepInfo, static_cast<std::size_t>(P::Count)> kSteps = {{
    {"Mark the target and confirm the plan. The entry point is where the slave sits on the skin.", "none",
     "the plan is confirmed with a reachable target", EndingMeasurement::None},
    {"Move the master to point the needle at the target. The needle stays out of the skin.", "a confirmed plan",
     "the alignment error is below the tolerance", EndingMeasurement::AlignmentError},
    {"Push the handle to insert the needle slowly. Pause to check the tip when you need to.",
     "the needle points at the target", "the tip reaches the target, or the target's depth, or you pause",
     EndingMeasurement::TipToTarget},
    {"Hold still and compare the tip with the target: steer to correct, or continue inserting.", "inserting",
     "the tip is at the target, or you choose to steer or continue", EndingMeasurement::TipToTarget},
    {"Tilt the master gently to steer the needle about the entry point until it points at the target again.",
     "checking", "the alignment error is below the tolerance", EndingMeasurement::AlignmentError},
    {"Pull the handle back to take the needle out.", "any step once aligned or inserted",
     "the needle is out of the skin", EndingMeasurement::Depth},
    {"The needle is out. The procedure is complete.", "the needle retracted", "a new plan is started",
     EndingMeasurement::None},
}};

} // namespace

const char* toString(ProcedureStep s)
{
    switch (s) {
    case P::SetTargetAndEntry: return "set-target-and-entry";
    case P::Align: return "align";
    case P::Insert: return "insert";
    case P::Check: return "check";
    case P::Steer: return "steer";
    case P::Retract: return "retract";
    case P::Done: return "done";
    case P::Count: break;
    }
    return "unknown";
}

const char* toString(ProcedureTrigger t)
{
    switch (t) {
    case T::PlanConfirmed: return "plan-confirmed";
    case T::AlignmentReached: return "alignment-reached";
    case T::Pause: return "pause";
    case T::DepthReached: return "depth-reached";
    case T::TargetReached: return "target-reached";
    case T::Correct: return "correct";
    case T::Continue: return "continue";
    case T::StartRetract: return "start-retract";
    case T::Retracted: return "retracted";
    case T::Restart: return "restart";
    case T::Count: break;
    }
    return "unknown";
}

const char* toString(EndingMeasurement m)
{
    switch (m) {
    case EndingMeasurement::None: return "none";
    case EndingMeasurement::AlignmentError: return "alignment-error";
    case EndingMeasurement::TipToTarget: return "tip-to-target";
    case EndingMeasurement::Depth: return "depth";
    }
    return "unknown";
}

const char* toString(ProcedureRefusal r)
{
    switch (r) {
    case ProcedureRefusal::None: return "none";
    case ProcedureRefusal::NotAllowedInStep: return "not allowed in this step";
    case ProcedureRefusal::PlanNotSet: return "no target set";
    case ProcedureRefusal::TargetUnreachable: return "target unreachable through the entry point";
    case ProcedureRefusal::Misaligned: return "the needle does not point at the target";
    case ProcedureRefusal::NotRetracted: return "the needle is not out";
    }
    return "unknown";
}

StepInfo stepInfo(ProcedureStep s)
{
    const auto i = static_cast<std::size_t>(s);
    return i < kSteps.size() ? kSteps[i] : StepInfo{"", "", "", EndingMeasurement::None};
}

ProcedureMeasurements measureProcedure(const SlavePose& pose, double depth, const Vec3& target)
{
    ProcedureMeasurements m;
    const Vec3 axis = -(eulerXyz(pose.mu) * Vec3::UnitZ()); // into the body
    const double dist = target.norm();
    // atan2 of |cross| and dot: accurate for small angles, where acos is not.
    m.alignmentError = dist > 0 ? std::atan2(axis.cross(target).norm(), axis.dot(target)) : 0.0;
    m.depth = depth;
    m.tipToTarget = (depth * axis - target).norm();
    m.depthToTarget = axis.dot(target) - depth;
    return m;
}

std::string describe(const ProcedureEvent& e)
{
    char buf[200];
    int n = std::snprintf(buf, sizeof buf, "%.3f s: %s -> %s (%s", e.time, toString(e.from), toString(e.to),
                          toString(e.trigger));
    if (n < 0) return {};
    auto rest = [&] { return sizeof buf - std::min(sizeof buf, static_cast<std::size_t>(n)); };
    if (e.refusal != ProcedureRefusal::None) n += std::snprintf(buf + n, rest(), ": refused, %s", toString(e.refusal));
    switch (e.measurement) {
    case EndingMeasurement::AlignmentError:
        n += std::snprintf(buf + n, rest(), ", alignment error %.2f deg", e.value * 180 / 3.14159265358979323846);
        break;
    case EndingMeasurement::TipToTarget:
        n += std::snprintf(buf + n, rest(), ", tip to target %.2f mm", e.value * 1e3);
        break;
    case EndingMeasurement::Depth: n += std::snprintf(buf + n, rest(), ", depth %.2f mm", e.value * 1e3); break;
    case EndingMeasurement::None: break;
    }
    std::snprintf(buf + n, rest(), ")");
    return std::string(buf);
}

Procedure::Procedure(const ProcedureConfig& config) : config_(config) {}

ReachCheck checkReach(const Vec3& target, const ProcedureConfig& config)
{
    ReachCheck r;
    if (!target.allFinite()) {
        r.limit = ReachCheck::Limit::NotFinite;
        return r;
    }
    const double dist = target.norm();
    if (!(dist > 0)) {
        r.limit = ReachCheck::Limit::AtEntryPoint;
        return r;
    }
    const double tilt = std::acos(std::clamp(-target.z() / dist, -1.0, 1.0));
    if (tilt > config.tiltLimit) {
        r = {ReachCheck::Limit::Tilt, tilt, config.tiltLimit};
    } else if (dist > config.needleStroke) {
        r = {ReachCheck::Limit::Stroke, dist, config.needleStroke};
    }
    return r;
}

ProcedureTrigger procedureTriggerNamed(const std::string& name)
{
    for (int i = 0; i < static_cast<int>(T::Count); ++i)
        if (name == toString(static_cast<T>(i))) return static_cast<T>(i);
    return T::Count;
}

ProcedureRefusal procedureRefusalNamed(const std::string& name)
{
    for (int i = 0; i <= static_cast<int>(ProcedureRefusal::NotRetracted); ++i)
        if (name == toString(static_cast<ProcedureRefusal>(i))) return static_cast<ProcedureRefusal>(i);
    return ProcedureRefusal::None;
}

bool Procedure::targetReachable(const Vec3& target) const
{
    return checkReach(target, config_).reachable();
}

bool Procedure::setPlan(const Vec3& entry, const Vec3& target)
{
    if (step_ != P::SetTargetAndEntry || !target.allFinite() || !entry.allFinite()) return false;
    plan_.entry = entry;
    plan_.target = target;
    plan_.set = true;
    return true;
}

void Procedure::pushEvent(const ProcedureEvent& e)
{
    if (eventCount_ < events_.size()) {
        events_[eventCount_++] = e;
    } else {
        ++eventsDropped_;
    }
}

double Procedure::endingValue() const
{
    switch (stepInfo(step_).measurement) {
    case EndingMeasurement::AlignmentError: return m_.alignmentError;
    case EndingMeasurement::TipToTarget: return m_.tipToTarget;
    case EndingMeasurement::Depth: return m_.depth;
    case EndingMeasurement::None: break;
    }
    return 0;
}

bool Procedure::fire(ProcedureTrigger trigger, double time, ProcedureRefusal& why)
{
    why = ProcedureRefusal::NotAllowedInStep;
    for (const Row& row : kTable) {
        if (row.from != step_ || row.trigger != trigger) continue;
        ProcedureRefusal fail = ProcedureRefusal::None;
        switch (row.guard) {
        case Guard::None: break;
        case Guard::PlanValid:
            if (!plan_.set)
                fail = ProcedureRefusal::PlanNotSet;
            else if (!targetReachable(plan_.targetFromRcm()))
                fail = ProcedureRefusal::TargetUnreachable;
            break;
        case Guard::Aligned:
            if (!(m_.alignmentError < config_.alignmentTolerance)) fail = ProcedureRefusal::Misaligned;
            break;
        case Guard::AtTarget:
            if (!(m_.tipToTarget <= config_.targetTolerance)) fail = ProcedureRefusal::NotAllowedInStep;
            break;
        case Guard::AtTargetDepth:
            if (!(m_.depthToTarget <= config_.targetTolerance)) fail = ProcedureRefusal::NotAllowedInStep;
            break;
        case Guard::NeedleOut:
            if (!(m_.depth <= config_.retractedDepth)) fail = ProcedureRefusal::NotRetracted;
            break;
        }
        if (fail != ProcedureRefusal::None) {
            why = fail;
            continue;
        }
        ProcedureEvent e;
        e.time = time;
        e.from = step_;
        e.to = row.to;
        e.trigger = trigger;
        e.measurement = stepInfo(step_).measurement;
        e.value = endingValue();
        if (trigger == T::TargetReached) {
            e.measurement = EndingMeasurement::TipToTarget;
            e.value = m_.tipToTarget;
        } else if (trigger == T::DepthReached) {
            e.measurement = EndingMeasurement::Depth;
            e.value = m_.depth;
        } else if (trigger == T::AlignmentReached || trigger == T::Continue) {
            e.measurement = EndingMeasurement::AlignmentError;
            e.value = m_.alignmentError;
        }
        pushEvent(e);
        if (row.to == P::Steer) ++corrections_;
        if (row.to == P::SetTargetAndEntry) {
            plan_ = ProcedurePlan{};
            corrections_ = 0;
        }
        step_ = row.to;
        depthArmed_ = m_.depthToTarget > config_.targetTolerance;
        why = ProcedureRefusal::None;
        return true;
    }
    return false;
}

ProcedureRequestResult Procedure::request(ProcedureTrigger trigger, double time)
{
    ProcedureRequestResult r;
    ProcedureRefusal why = ProcedureRefusal::None;
    r.accepted = fire(trigger, time, why);
    r.refusal = r.accepted ? ProcedureRefusal::None : why;
    if (!r.accepted) {
        ProcedureEvent e;
        e.time = time;
        e.from = e.to = step_;
        e.trigger = trigger;
        e.refusal = r.refusal;
        e.measurement = stepInfo(step_).measurement;
        e.value = endingValue();
        pushEvent(e);
    }
    r.step = step_;
    return r;
}

ProcedureStep Procedure::update(const ProcedureMeasurements& m, double time)
{
    if (std::isfinite(m.alignmentError) && std::isfinite(m.tipToTarget) && std::isfinite(m.depth) &&
        std::isfinite(m.depthToTarget)) {
        m_ = m;
    } else {
        return step_; // keep the last good measurements; the supervisor deals with NaN
    }
    ProcedureRefusal why;
    switch (step_) {
    case P::Align:
        if (m_.alignmentError < config_.alignmentTolerance) fire(T::AlignmentReached, time, why);
        break;
    case P::Insert:
        if (m_.tipToTarget <= config_.targetTolerance) {
            fire(T::TargetReached, time, why);
        } else if (m_.depthToTarget > config_.targetTolerance) {
            depthArmed_ = true;
        } else if (depthArmed_) {
            fire(T::DepthReached, time, why); // fires on the crossing, not again after Continue
        }
        break;
    case P::Check:
        if (m_.tipToTarget <= config_.targetTolerance) fire(T::TargetReached, time, why);
        break;
    case P::Steer:
        if (m_.tipToTarget <= config_.targetTolerance) {
            fire(T::TargetReached, time, why);
        } else if (m_.alignmentError < config_.alignmentTolerance) {
            fire(T::AlignmentReached, time, why);
        }
        break;
    case P::Retract:
        if (m_.depth <= config_.retractedDepth) fire(T::Retracted, time, why);
        break;
    default: break;
    }
    return step_;
}

} // namespace ns
