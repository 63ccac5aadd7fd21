#include "app/scenario/paper_scenarios.hpp"

#include <algorithm>
#include <cmath>

namespace ns::scenario {

void PaperScenario::step(const Observation& o, ScriptedHand& hand)
{
    const double t = o.t;
    switch (start_) {
    case Start::Tare:
        if (t > 0.05) {
            hand.press(OperatorAction::Tare);
            onTare(hand);
            enter(start_, Start::Engage, t);
        }
        return;
    case Start::Engage: pressAfter(0.3, OperatorAction::Engage, start_, Start::CheckAlign, t, hand); return;
    case Start::CheckAlign:
        if (t - stateSince() > 0.1) {
            if (o.state != SafetyState::Align) {
                if (t - stateSince() > 2.0 || o.faulted()) finish();
                return;
            }
            enter(start_, Start::Done, t);
        }
        return;
    case Start::Done: stepOwn(o, hand); return;
    }
}

// --- insertion ---------------------------------------------------------------------------------

void Insertion::stepOwn(const Observation& o, ScriptedHand& hand)
{
    const double t = o.t;
    switch (state_) {
    case State::SelectInsert: pressNow(OperatorAction::SelectInsert, state_, State::Insert, t, hand); break;
    case State::Insert: {
        // Constant-speed insertion through the skin into the gelatin, to --depth.
        if (handleWanted_ == 0) handleWanted_ = hand.handle();
        pushHandle(o, hand);
        const double limit = std::max(12.0, (options_.insertDepth + 0.005) / insertSpeed());
        if (o.sample.needleDepth >= options_.insertDepth || t - stateSince() > limit || o.faulted()) {
            enter(state_, State::Hold, t);
            startHold(t);
        }
        break;
    }
    case State::Hold:
        if (t - stateSince() > std::max(0.5, options_.holdTime + 0.5)) finish(); // held still 0.5 s (or --hold)
        break;
    }
}

void Insertion::pushHandle(const Observation& o, ScriptedHand& hand)
{
    handleWanted_ += handleStep(o);
    const double rate = options_.handRate;
    if (rate <= 0 || lastHandUpdate_ < 0 || o.t - lastHandUpdate_ >= 1.0 / rate - 1e-9) {
        hand.setHandle(handleWanted_);
        lastHandUpdate_ = o.t;
    }
}

Json Insertion::summarize(const RunRecord& record) const
{
    // The first puncture: the skin. Peak before it, mean force over the 3 mm after it.
    const std::vector<double>& f = record.forces;
    const std::vector<double>& d = record.depths;
    std::size_t iPeak = 0;
    for (std::size_t i = 0; i < f.size() && d[i] < 0.012; ++i)
        if (f[i] > f[iPeak]) iPeak = i;
    std::size_t iDrop = iPeak;
    while (iDrop < f.size() && f[iDrop] > 0.6 * f[iPeak])
        ++iDrop;
    const double dropDepth = iDrop < d.size() ? d[iDrop] : 0;
    double sum = 0;
    int n = 0;
    for (std::size_t i = iDrop; i < f.size(); ++i) {
        if (d[i] > dropDepth + 0.0005 && d[i] < dropDepth + 0.0035) {
            sum += f[i];
            ++n;
        }
    }
    Json s;
    s["peak_force_n"] = tidy(f.empty() ? 0 : f[iPeak]);
    s["post_puncture_force_n"] = tidy(n ? sum / n : 0);
    s["puncture_depth_mm"] = tidy((d.empty() ? 0 : d[iPeak]) * 1e3);
    s["final_depth_mm"] = tidy(record.finalDepth * 1e3);
    return s;
}

// --- rcm-steering ------------------------------------------------------------------------------

void RcmSteering::stepOwn(const Observation& o, ScriptedHand& hand)
{
    const double t = o.t;
    switch (state_) {
    case State::SelectInsert: pressNow(OperatorAction::SelectInsert, state_, State::Insert, t, hand); break;
    case State::Insert:
        hand.setHandle(hand.handle() + handleStep(o));
        if (o.sample.needleDepth >= 0.025 || t - stateSince() > 10 || o.faulted()) {
            enter(state_, State::Settle, t);
        }
        break;
    case State::Settle: pressAfter(0.2, OperatorAction::SelectSteer, state_, State::Steer, t, hand); break;
    case State::Steer: steer(o, hand); break;
    }
}

void RcmSteering::steer(const Observation& o, ScriptedHand& hand)
{
    // Steer left, straight, right (paper Fig. 15): 8 deg of slave tilt each way.
    const double u = o.t - stateSince();
    const double angle = u < 2   ? -deg2rad(8) * u / 2
                         : u < 4 ? -deg2rad(8) * (4 - u) / 2
                         : u < 6 ? deg2rad(8) * (u - 4) / 2
                                 : deg2rad(8);
    hand.tiltSlave(angle);
    const Vec3 tip(o.sample.tipPosition[0], o.sample.tipPosition[1], o.sample.tipPosition[2]);
    tipArcMin_ = std::min(tipArcMin_, tip.x());
    tipArcMax_ = std::max(tipArcMax_, tip.x());
    if (o.truth) {
        // The entry point: where the needle line (top-plate guide to tip) crosses the skin plane.
        const Mat3 r = eulerXyz(o.truth->slavePose.mu);
        const Vec3 guide = o.truth->slavePose.d * r.col(2);
        const Vec3 dir = (o.truth->tip - guide).normalized();
        if (std::abs(dir.z()) > 1e-9) {
            const Vec3 entry = guide - (guide.z() / dir.z()) * dir;
            rcmDrift_ = std::max(rcmDrift_, entry.norm());
        }
    }
    if (u > 7.5 || o.faulted()) finish();
}

Json RcmSteering::summarize(const RunRecord& record) const
{
    Json s;
    s["rcm_drift_mm"] = tidy(rcmDrift_ * 1e3);
    s["tip_arc_mm"] = tidy(std::max(0.0, tipArcMax_ - tipArcMin_) * 1e3);
    s["depth_mm"] = tidy(record.finalDepth * 1e3);
    return s;
}

// --- target-tracking ---------------------------------------------------------------------------

Result<Configured> TargetTracking::configure(const ScenarioOptions& options, Json& config)
{
    // The almond sits off the home axis: the operator must aim (paper Fig. 17).
    if (const Status placed = placeTarget(config, {6.0, -4.0, -40.0}); !placed) return placed.error();
    return Scenario::configure(options, config);
}

void TargetTracking::onTare(ScriptedHand& hand)
{
    hand.press(OperatorAction::SetTarget, 0, {target_.x(), target_.y(), target_.z()});
    hand.procedure(ProcedureTrigger::PlanConfirmed);
}

void TargetTracking::stepOwn(const Observation& o, ScriptedHand& hand)
{
    const double t = o.t, u = t - stateSince();
    switch (state_) {
    case State::FirstAim: // (1) Align: the operator's first aim is off by about 4 degrees...
        hand.aim(target_ + Vec3(0.003, 0.0, 0.0));
        enter(state_, State::CorrectAim, t);
        break;
    case State::CorrectAim: // ...reads the alignment error on the screen and corrects it.
        if (u > 2.0) {
            hand.aim(target_);
            enter(state_, State::WaitInsert, t);
        }
        break;
    case State::WaitInsert:
    case State::WaitReinsert:
        if (state_ == State::WaitReinsert && u <= 1.0) break;
        if (o.step == ProcedureStep::Insert) {
            hand.press(OperatorAction::SelectInsert);
            enter(state_, state_ == State::WaitInsert ? State::InsertHalf : State::InsertToTarget, t);
        } else if (u > (state_ == State::WaitInsert ? 6 : 5)) {
            finish();
        }
        break;
    case State::InsertHalf: // (2) Insert half way, then check.
        hand.setHandle(hand.handle() + handleStep(o));
        if (o.measurements.depthToTarget < 0.5 * target_.norm()) {
            hand.procedure(ProcedureTrigger::Pause);
            enter(state_, State::Check, t);
        }
        break;
    case State::Check: // (3) Steer to correct what the check shows, about the RCM.
        if (u > 0.3) {
            hand.procedure(ProcedureTrigger::Correct);
            hand.press(OperatorAction::SelectSteer);
            hand.aim(target_); // pivot about the RCM so the axis runs through the target
            enter(state_, State::WaitReinsert, t);
        }
        break;
    case State::InsertToTarget: insertToTarget(o, hand); break;
    case State::Hold:
        if (u > std::max(0.3, options_.holdTime + 0.5)) finish();
        break;
    }
}

void TargetTracking::insertToTarget(const Observation& o, ScriptedHand& hand)
{
    // (4) Insert until the console says the target is reached.
    const ProcedureMeasurements& pm = o.measurements;
    hand.setHandle(hand.handle() + handleStep(o));
    if (o.step == ProcedureStep::Check) hand.procedure(ProcedureTrigger::Continue);
    if (o.step == ProcedureStep::Retract) targetReached_ = true;
    // The console says "target reached" within its tolerance; the operator stops with the tip
    // level with the target centre.
    if ((targetReached_ && pm.depthToTarget <= 0) || pm.depthToTarget < -0.003 || o.faulted() ||
        o.t - stateSince() > 12) {
        finalTipError_ = pm.tipToTarget;
        enter(state_, State::Hold, o.t);
        startHold(o.t);
    }
}

Json TargetTracking::summarize(const RunRecord& record) const
{
    Json s;
    s["final_tip_error_mm"] = tidy(finalTipError_ < 0 ? -1 : finalTipError_ * 1e3);
    s["target_reached"] = targetReached_;
    s["steps_taken"] = record.stepsTaken;
    s["corrections"] = record.corrections;
    s["time_s"] = tidy(record.endTime);
    s["target_mm"] = {tidy(target_.x() * 1e3), tidy(target_.y() * 1e3), tidy(target_.z() * 1e3)};
    return s;
}

std::optional<SessionResult> TargetTracking::result(const RunRecord& record) const
{
    SessionResult res;
    res.valid = true;
    res.targetReached = targetReached_;
    res.tipToTargetDistance = std::max(0.0, finalTipError_);
    res.finalDepth = record.finalDepth;
    return res;
}

} // namespace ns::scenario
