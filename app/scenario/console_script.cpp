#include "app/scenario/console_script.hpp"

#include <algorithm>

namespace ns::scenario {

Result<Configured> AlignInsert::configure(const ScenarioOptions& options, Json& config)
{
    if (const Status placed = placeTarget(config, {6.0, -4.0, -40.0}); !placed) return placed.error();
    return Scenario::configure(options, config);
}

void AlignInsert::step(const Observation& o, ScriptedHand& hand)
{
    const double t = o.t, u = t - stateSince();
    switch (state_) {
    case State::WaitReady:
        if (t > 0.5 && o.state == SafetyState::Ready) {
            hand.press(OperatorAction::Tare);
            hand.press(OperatorAction::SetTarget, 0, {target_.x(), target_.y(), target_.z()});
            hand.procedure(ProcedureTrigger::PlanConfirmed);
            enter(state_, State::Engage, t);
        }
        break;
    case State::Engage:
        if (u > 0.4) {
            hand.press(OperatorAction::Engage);
            enter(state_, State::Aim, t);
        }
        break;
    case State::Aim: // move the hand towards the target's image over 3 s
        if (o.state != SafetyState::Align) break;
        if (!aim_) aim_ = hand.aimPose(target_);
        hand.setPose(*aim_ * std::min(1.0, u / 3.0), hand.handle());
        if (u > 3.0 && o.step == ProcedureStep::Insert) {
            hand.press(OperatorAction::SelectInsert); // lock the orientation
            enter(state_, State::Insert, t);
        }
        break;
    case State::Insert: insert(o, hand); break;
    case State::Stopped: // the hand holds still where it stopped, for --hold (then the script ends)
        if (u > options_.holdTime + 0.5) finish();
        break;
    }
}

void AlignInsert::insert(const Observation& o, ScriptedHand& hand)
{
    // Push the handle at 10 mm/s (the needle follows at 5 mm/s).
    if (o.state != SafetyState::Insert) return;
    if (o.step == ProcedureStep::Check) // at the target's depth, still aligned: go on
        hand.procedure(ProcedureTrigger::Continue);
    if (o.step == ProcedureStep::Retract || o.step == ProcedureStep::Done) {
        // "Target reached": the hand stops where the handle is.
        hand.setPose(hand.mu(), o.sample.handlePosition);
        startHold(o.t);
        enter(state_, State::Stopped, o.t);
        if (options_.holdTime <= 0) finish();
        return;
    }
    // Slower over the last 5 mm, as an operator would.
    hand.setPose(hand.mu(), hand.handle() + (o.measurements.depthToTarget < 0.005 ? 0.003 : 0.010) * o.dt);
}

Json AlignInsert::summarize(const RunRecord&) const
{
    static constexpr const char* kStates[] = {"wait-ready", "engage", "aim", "insert", "stopped"};
    return {{"script", std::string(name())},
            {"state", kStates[static_cast<int>(state_)]},
            {"target_reached", state_ == State::Stopped}};
}

} // namespace ns::scenario
