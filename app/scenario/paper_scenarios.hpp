#pragma once
// The paper's three experiments as scripted operators (Figs. 14, 15, 17): each starts the same
// way (tare, engage, the robot in Align), then runs its own script, a state machine.
#include "app/scenario/scenario.hpp"
#include "core/planning/breach_monitor.hpp"

namespace ns::scenario {

/// The common start: tare, engage 0.3 s later, and 0.1 s after that the robot must be in Align
/// (else the run ends, at once on a fault, else after 2 s).
class PaperScenario : public Scenario {
public:
    enum class Start { Tare, Engage, CheckAlign, Done };
    void step(const Observation& o, ScriptedHand& hand) final;
    Start start() const { return start_; }

protected:
    /// The scenario's own script, once the robot is aligned.
    virtual void stepOwn(const Observation& o, ScriptedHand& hand) = 0;
    /// What the operator enters with the tare (target-tracking: the plan).
    virtual void onTare(ScriptedHand&) {}
    double insertSpeed() const { return 0.5 * options_.handleSpeed; } ///< m/s of needle
    /// The handle's travel in one step at the scenario's speed (the handle moves twice as fast as the needle).
    double handleStep(const Observation& o) const { return 2 * insertSpeed() * o.dt; }

private:
    Start start_ = Start::Tare;
};

/// Constant-speed insertion through the skin into the gelatin to --depth, then hold (Fig. 14).
class Insertion : public PaperScenario {
public:
    enum class State { SelectInsert, Insert, Hold };
    std::string_view name() const override { return "insertion"; }
    Json summarize(const RunRecord& record) const override;
    State state() const { return state_; }

protected:
    void stepOwn(const Observation& o, ScriptedHand& hand) override;

private:
    /// The hand's target follows the wanted handle, every step or stepwise at --hand-rate.
    void pushHandle(const Observation& o, ScriptedHand& hand);
    State state_ = State::SelectInsert;
    double handleWanted_ = 0;    ///< m, where the hand wants the handle (continuous)
    double lastHandUpdate_ = -1; ///< s
};

/// With the needle 25 mm in, steer left, straight, right by 8 deg of slave tilt about the
/// entry point (Fig. 15): the entry point's drift and the tip's arc.
class RcmSteering : public PaperScenario {
public:
    enum class State { SelectInsert, Insert, Settle, Steer };
    std::string_view name() const override { return "rcm-steering"; }
    Json summarize(const RunRecord& record) const override;
    State state() const { return state_; }

protected:
    void stepOwn(const Observation& o, ScriptedHand& hand) override;

private:
    void steer(const Observation& o, ScriptedHand& hand);
    State state_ = State::SelectInsert;
    double rcmDrift_ = 0; ///< m, the farthest the needle line crossed the skin plane from the RCM
    double tipArcMin_ = 1e9, tipArcMax_ = -1e9;
};

/// Aim (off by ~4 deg, then corrected), insert half way, check, steer about the RCM, insert to
/// the almond placed off the home axis (Fig. 17).
class TargetTracking : public PaperScenario {
public:
    enum class State { FirstAim, CorrectAim, WaitInsert, InsertHalf, Check, WaitReinsert, InsertToTarget, Hold };
    std::string_view name() const override { return "target-tracking"; }
    /// Also moves the almond off the home axis: centre (6, -4, -40) mm.
    Result<Configured> configure(const ScenarioOptions& options, Json& config) override;
    Json summarize(const RunRecord& record) const override;
    std::optional<Vec3> plannedTarget() const override { return target_; }
    std::optional<SessionResult> result(const RunRecord& record) const override;
    State state() const { return state_; }
    bool targetReached() const { return targetReached_; }

protected:
    void stepOwn(const Observation& o, ScriptedHand& hand) override;
    void onTare(ScriptedHand& hand) override;

private:
    void insertToTarget(const Observation& o, ScriptedHand& hand);
    State state_ = State::FirstAim;
    double finalTipError_ = -1; ///< m (< 0: the insertion did not end)
    bool targetReached_ = false;
};

/// Target tracking with its target from the whole imaging chain, headless (issue 12): the
/// phantom's CT in memory, the beads found in it registered to their robot positions (on the
/// simulated rig they are where the configuration puts them), the target = the almond's centroid
/// found in the image, mapped to the robot, the plan checked against the slave and the vessel
/// segmented from the image (core/planning), then the run. The final tip error is against the
/// phantom's true almond; min_clearance_mm is the true tip's least distance to the true vessel's
/// wall over the run.
class ImageGuided : public TargetTracking {
public:
    std::string_view name() const override { return "image-guided"; }
    /// TargetTracking's almond, then the imaging chain: Configured::planRefused when the plan check
    /// refuses the plan; an Error "image-guided: ..." when the image yields no beads, target or
    /// registration, or naming the field of a configuration section it cannot read.
    Result<Configured> configure(const ScenarioOptions& options, Json& config) override;
    Json summarize(const RunRecord& record) const override;
    /// The breach warning on the true tip against the true vessel (warnings, holds, least distance).
    const planning::BreachMonitor& breach() const { return breach_; }

protected:
    void stepOwn(const Observation& o, ScriptedHand& hand) override;
    /// The vessel found in the CT goes to the loop (SetStructure) before the target.
    void onTare(ScriptedHand& hand) override;

private:
    Vec3 trueTarget_ = Vec3::Zero();   ///< m, the phantom's almond centre
    planning::BreachMonitor breach_{}; ///< the true tip against the phantom's vessel (robot frame)
    /// The vessel found in the CT, registered, for the loop (planning::loopStructureCommand); none: not found.
    std::optional<OperatorCommand> loopStructure_;
    double loopMinClearance_ = 1e9; ///< m, the least of the loop's breachDistance
    int loopHolds_ = 0;             ///< needle holds the loop's supervisor latched
    bool held_ = false;
    NeedleHoldStatus firstHold_{}; ///< the first needle hold latched (its distance, threshold, depth)
    Json imaging_;                 ///< the chain's figures (registration, plan), for the summary
    Vec3 finalTip_ = Vec3::Zero(); ///< m, the true tip when the insertion ended
    bool finalTipKnown_ = false;
};

} // namespace ns::scenario
