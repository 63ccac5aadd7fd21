#pragma once
// The console's `--demo` mode: a scripted scene without a rig. The paper's procedure (align,
// insert, check, steer, insert to the target, retract, repeated every kCycle) as a scripted slave
// trajectory, the master pose from the 2:1 motion scaling, both devices' joints from core's
// inverse kinematics and the needle force from the simulator's tissue model (hardware/sim) with
// sensor noise, as 1 kHz samples, events and view states for the window (ConsoleApplication in
// app/window; `--measure-fps` with `--demo` times the window on it). No control loop, no CAN, no
// drives: the status panel's loop timing, bus loads and node states are fixed values, not
// measurements, and its backend line says "demo: synthetic trajectory, no rig".
#include "core/kinematics/master_geometry.hpp"
#include "core/kinematics/slave_geometry.hpp"
#include "hardware/sim/tissue_model.hpp"
#include "ui/phantom_geometry.hpp"
#include "ui/view_state.hpp"

#include <vector>

namespace ns::ui {

class DemoScenario {
public:
    static constexpr double kCycle = 36.0; ///< s, the scripted procedure repeats
    static constexpr double kSampleRate = 1000.0;

    DemoScenario(const MasterGeometry& master, const SlaveGeometry& slave, const sim::PhantomParams& phantom);

    /// Runs the synthetic session forward to time t (s since the start, non-decreasing). Appends
    /// the 1 kHz samples and the events produced on the way (either pointer may be null).
    void advanceTo(double t, std::vector<ControlSample>* samples = nullptr,
                   std::vector<SessionEvent>* events = nullptr);
    double time() const { return time_; }
    /// The view state at the current time.
    const ConsoleViewState& state() const { return state_; }

    /// The scripted slave pose and depth at phase tau in [0, kCycle) (for tests).
    struct Script {
        Vec3 mu = Vec3::Zero(); ///< rad
        double depth = 0;       ///< m
        ProcedureStep step = ProcedureStep::SetTargetAndEntry;
        SupervisorState mode = SupervisorState::Ready;
        int pass = 0;
    };
    static Script scriptAt(double tau);

private:
    /// One 1 kHz tick at time t: the force, the step's change, the view state, the sample.
    void step(double t, std::vector<ControlSample>* samples, std::vector<SessionEvent>* events);
    void resetCycle();
    /// The tissue model's axial force at the scripted depth, the raw (noisy) reading returned and
    /// its filtered value kept; punctures appended to `events` (may be null).
    double measureForce(const Script& s, double t, std::vector<SessionEvent>* events);
    /// Marks the previous step done and records the change when the script enters a new step.
    void noteStep(ProcedureStep step, double t, std::vector<SessionEvent>* events);
    ControlSample sampleOf(const Script& s, double t, double raw) const;
    void fillState(const Script& s);
    void fillSlave(const Script& s);
    void fillMaster(const Script& s, bool engaged);
    void fillProcedure(const Script& s, bool engaged);

    MasterGeometry master_;
    SlaveGeometry slave_;
    PhantomGeometry phantom_;
    ConsoleViewState state_;
    double time_ = 0;
    long long tick_ = 0;
    int cycle_ = -1;
    ProcedureStep lastStep_ = ProcedureStep::SetTargetAndEntry;
    std::uint32_t completed_ = 0;
    sim::PhantomParams phantomParams_;
    sim::TissueModel tissue_;
    sim::GaussianNoise noise_;
    double lastDepth_ = 0;
    double filtered_ = 0;
    Vec3 lastMasterMu_ = Vec3::Zero();
};

} // namespace ns::ui
