#pragma once
// One scripted operator at the master: the three paper scenarios of `needlesteer scenario` and
// the console's --script, each a class with configure / step / summarize. A script sees what the
// console shows (an Observation) and acts through a ScriptedHand: the master device held by the
// hand and the console's buttons (an OperatorPort: the loop's command queue and the virtual
// operator in the CLI, the controller and the virtual-master dock in the console). No Qt.
#include "core/config/json_reader.hpp"
#include "core/control/control_cycle.hpp"
#include "core/session/session_types.hpp"
#include "core/text/number_text.hpp"
#include "core/text/result.hpp"
#include "hardware/sim/sim_rig.hpp"

#include <array>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ns::scenario {

/// What configure decided about usable options and configuration: the scenario is ready to run,
/// or (image-guided) the plan check refused its plan. A refused plan is the scenario's verdict,
/// not a bad input: the CLI exits 1 for it, 2 for an Error.
struct Configured {
    /// "image-guided" / "the plan is refused: clearance ..." (the limit and by how much); none: ready.
    std::optional<Error> planRefused;
};

/// The scripted hand's options (SI). Names in errors are the CLI's: handle-speed (mm/s),
/// hand-rate (Hz), depth (mm), hold (s).
struct ScenarioOptions {
    double handleSpeed = 0.010; ///< m/s, the hand pushes the handle (the needle follows at half of it)
    double handRate = 0;        ///< Hz, how often the hand's target moves (0: every step)
    double insertDepth = 0.030; ///< m, insertion: stop at this needle depth
    double holdTime = 0;        ///< s, insertion / target-tracking: hold the hand still at the end
};

/// What the operator sees at one step (the CLI fills it from the cycle, the console from the snapshot).
struct Observation {
    double t = 0;  ///< s, the script's clock
    double dt = 0; ///< s since the previous step (the loop period in the CLI)
    SafetyState state = SafetyState::Off;
    ProcedureStep step = ProcedureStep::SetTargetAndEntry;
    ProcedureMeasurements measurements{};
    ControlSample sample{};
    /// m, the loop's breach monitor: the shaft to the critical structure's wall (NaN: none set)
    double breachDistance = std::numeric_limits<double>::quiet_NaN();
    NeedleHoldStatus needleHold{};              ///< the supervisor's needle hold
    const sim::SimGroundTruth* truth = nullptr; ///< the simulated rig's ground truth, when the script runs beside it
    bool faulted() const { return state == SafetyState::Fault || state == SafetyState::EmergencyStop; }
};

/// Where the scripted operator's hand and buttons act.
class OperatorPort {
public:
    virtual ~OperatorPort() = default;
    virtual void send(const OperatorCommand& command) = 0;
    virtual void moveHand(const Vec3& mu, double handle) = 0; ///< rad, m
};

/// The operator's hand on the master and fingers on the buttons.
class ScriptedHand {
public:
    /// `teleop` maps a slave orientation to the master pose whose image it is; `handle` (m) is where
    /// the hand holds the handle at the start.
    ScriptedHand(OperatorPort& port, const Teleoperation& teleop, double handle = 0);
    void press(OperatorAction a, std::uint8_t arg = 0, std::array<double, 3> v = {});
    /// A whole command (e.g. setStructureCommand: seven numbers).
    void send(const OperatorCommand& command);
    void procedure(ProcedureTrigger t) { press(OperatorAction::Procedure, static_cast<std::uint8_t>(t)); }
    /// The master pose that points the needle (slave) along `intoBody` (into the body).
    Vec3 aimPose(const Vec3& intoBody) const;
    void aim(const Vec3& intoBody) { setPose(aimPose(intoBody), handle_); }
    /// The master pose whose image tilts the slave by `aboutY` (rad) about y.
    void tiltSlave(double aboutY);
    void setHandle(double h) { setPose(mu_, h); }
    void setPose(const Vec3& mu, double handle);
    double handle() const { return handle_; }
    const Vec3& mu() const { return mu_; }

private:
    OperatorPort& port_;
    const Teleoperation& teleop_;
    Vec3 mu_ = Vec3::Zero();
    double handle_ = 0;
};

/// What the run recorded for the summaries (the runner fills it: scenario_run.hpp).
struct RunRecord {
    std::vector<double> forces, depths, times;                 ///< every 10th cycle: filtered force N, depth m, s
    std::vector<double> holdForce, holdHandleForce, holdDepth; ///< every cycle of the hold after its first 0.5 s
    int stepsTaken = 0;                                        ///< procedure step changes
    double endTime = 0;                                        ///< s (sim time) the script finished (0: it did not)
    double finalDepth = 0;                                     ///< m, the true needle depth at the end
    int corrections = 0;                                       ///< the procedure's corrections
};

class Scenario {
public:
    virtual ~Scenario() = default;
    virtual std::string_view name() const = 0;
    /// Checks the options and adapts the rig configuration (e.g. where the almond sits), reading
    /// the target from it. An Error names the option ("handle-speed") or the field and the
    /// reason ("100 mm/s is out of range [0.5, 40]"); nothing is thrown.
    virtual Result<Configured> configure(const ScenarioOptions& options, Json& config);
    /// One step of the script: what the operator sees, the hand that acts.
    virtual void step(const Observation& o, ScriptedHand& hand) = 0;
    /// The scenario's own figures (the runner adds the loop, the faults and the hold).
    virtual Json summarize(const RunRecord& record) const = 0;
    /// The planned target to record in the session, if the scenario plans one.
    virtual std::optional<Vec3> plannedTarget() const { return std::nullopt; }
    /// The session result to record, if the scenario has one.
    virtual std::optional<SessionResult> result(const RunRecord&) const { return std::nullopt; }

    bool finished() const { return finished_; }
    double stateSince() const { return since_; }    ///< s, when the script's current state began
    double holdSince() const { return holdSince_; } ///< s, when the hand stopped for the hold (< 0: not yet)
    const ScenarioOptions& options() const { return options_; }
    const Vec3& target() const { return target_; } ///< m, RCM frame: the configured almond

protected:
    void enterAt(double t) { since_ = t; }
    /// Moves a script's state machine on: `state` becomes `next`, begun at t.
    template <typename State> void enter(State& state, State next, double t)
    {
        state = next;
        enterAt(t);
    }
    /// The operator's "wait, press, move on": once `wait` s have passed in the current state,
    /// presses `action` and enters `next`.
    template <typename State>
    void pressAfter(double wait, OperatorAction action, State& state, State next, double t, ScriptedHand& hand)
    {
        if (t - stateSince() <= wait) return;
        pressNow(action, state, next, t, hand);
    }
    /// Press `action` and enter `next`.
    template <class State> void pressNow(OperatorAction action, State& state, State next, double t, ScriptedHand& hand)
    {
        hand.press(action);
        enter(state, next, t);
    }
    void finish() { finished_ = true; }
    void startHold(double t) { holdSince_ = t; }
    ScenarioOptions options_;
    Vec3 target_ = Vec3::Zero();

private:
    bool finished_ = false;
    double since_ = 0;
    double holdSince_ = -1;
};

/// The names makeScenario knows, in the CLI's order.
const std::vector<std::string>& paperScenarioNames();
/// insertion, rcm-steering, target-tracking, image-guided (an Error "unknown scenario 'NAME' (the
/// names)" for another name); align-insert is the console's script (console_script.hpp).
Result<std::unique_ptr<Scenario>> makeScenario(std::string_view name);

/// Sets phantom.target.centre_mm to `centreMm` (the scripts that move the almond off the home
/// axis); an Error naming "phantom" or "phantom.target" when it is there and not an object.
Status placeTarget(Json& config, const std::array<double, 3>& centreMm);

/// The summaries print values as ns::tidy rounds them (core/text/number_text.hpp).
using ns::tidy;

} // namespace ns::scenario
