#pragma once
// A synthetic session for `needlesteer-console --demo`: the paper's procedure (align, insert,
// check, steer, insert to the target, retract) as a scripted slave trajectory, with the master
// pose from the 2:1 motion scaling, both devices' joints from core's inverse kinematics and the
// needle force from the simulator's tissue model (hardware/sim) with sensor noise, at 1 kHz.
// It lets the window be looked at before the real-time loop is wired: no control loop, no CAN,
// no drives; the status numbers (loop rate, bus load) are placeholders and say so.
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
    void step(double t, std::vector<ControlSample>* samples, std::vector<SessionEvent>* events);
    void resetCycle();
    void fillState(const Script& s, double t);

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
