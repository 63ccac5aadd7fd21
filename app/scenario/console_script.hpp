#pragma once
// The console's --script align-insert: the operator's hand and buttons on the console's ~30 Hz
// timer, looking at the snapshot: tare and set the target, engage, aim at the target over 3 s,
// lock the orientation, push the handle at 10 mm/s (3 mm/s over the last 5 mm) until the console
// says "target reached", then let go where the handle is.
#include "app/scenario/scenario.hpp"

namespace ns::scenario {

class AlignInsert : public Scenario {
public:
    enum class State { WaitReady, Engage, Aim, Insert, Stopped };
    std::string_view name() const override { return "align-insert"; }
    /// Also moves the almond off the home axis (as target-tracking): centre (6, -4, -40) mm.
    Result<Configured> configure(const ScenarioOptions& options, Json& config) override;
    void step(const Observation& o, ScriptedHand& hand) override;
    /// {"script", "state", "target_reached"}.
    Json summarize(const RunRecord& record) const override;
    std::optional<Vec3> plannedTarget() const override { return target_; }
    State state() const { return state_; }

private:
    void insert(const Observation& o, ScriptedHand& hand);
    State state_ = State::WaitReady;
    std::optional<Vec3> aim_; ///< the master pose pointing the needle at the target (rad)
};

} // namespace ns::scenario
