#pragma once
// One cycle of the real-time loop (ARCHITECTURE.md): RigState in ->
//   master FK (warm start, redundant-chain residual) -> slave FK of the measured legs ->
//   teleoperation (scaling, modes, clamps) -> slave IK -> force path -> master haptics ->
//   safety supervisor (detections, latched faults, reactions) -> procedure and puncture
//   detection -> RigCommand out, plus one ControlSample and the cycle's events.
// Operator commands arrive as plain OperatorCommand values (the loop takes them from an SPSC
// queue) and are acted on at the start of the next cycle. Fixed-size data only: step() and
// handle() allocate nothing and throw nothing.
#include "core/config/control_config.hpp"
#include "core/control/force_path.hpp"
#include "core/control/master_haptics.hpp"
#include "core/control/pose_measurement.hpp"
#include "core/control/teleoperation.hpp"
#include "core/kinematics/master_kinematics.hpp"
#include "core/kinematics/slave_kinematics.hpp"
#include "core/planning/breach_monitor.hpp"
#include "core/procedure/force_controlled_insertion.hpp"
#include "core/procedure/procedure.hpp"
#include "core/procedure/puncture_detector.hpp"
#include "core/rig/rig_diagnostics.hpp"
#include "core/rig/rig_types.hpp"
#include "core/rt/loop_stats.hpp"
#include "core/safety/supervisor.hpp"
#include "core/session/session_types.hpp"

#include <array>
#include <cstdint>
#include <limits>

namespace ns {

enum class OperatorAction : std::uint8_t {
    Engage, ///< engage teleoperation (Align with the needle out, Insert with it in)
    Disengage,
    SelectAlign,
    SelectInsert, ///< lock orientation, the needle follows the handle
    SelectSteer,
    SelectRetract,
    ClutchPress,
    ClutchRelease,
    EmergencyStop, ///< the stop button: latched until EmergencyStopRelease and Rearm
    EmergencyStopRelease,
    Rearm, ///< leave Fault / EmergencyStop once the causes are gone
    ResetDriveFaults,
    Tare,           ///< force sensor tare
    SetTarget,      ///< value = target in the RCM frame, m
    Procedure,      ///< arg = ProcedureTrigger
    ForceControlOn, ///< value[0] = insertion speed m/s (force-controlled insertion)
    ForceControlOff,
    /// The critical structure the needle must keep clear of, a capsule in the slave's base frame
    /// (the RCM at the origin), m: value[0..2] one end of its axis, value[3..5] the other,
    /// value[6] its radius (the breach monitor, core/planning/breach_monitor.hpp)
    SetStructure,
    ClearStructure, ///< no critical structure: the breach distance is NaN, no warning, no hold
    Count
};
const char* toString(OperatorAction a);

struct OperatorCommand {
    OperatorAction action = OperatorAction::Engage;
    std::uint8_t arg = 0;
    std::array<double, 7> value{}; ///< SetTarget: [0..2]; SetStructure: all seven; others: [0]
};

/// A command with three numbers (SetTarget, ForceControlOn, ...): value[0..2], the rest zero.
inline OperatorCommand operatorCommand(OperatorAction action, std::uint8_t arg, const std::array<double, 3>& v)
{
    return OperatorCommand{action, arg, {v[0], v[1], v[2]}};
}
/// The SetStructure command for a capsule (m, the slave's base frame).
OperatorCommand setStructureCommand(const Vec3& from, const Vec3& to, double radius);

/// What the GUI draws and the CLI reports: the latest cycle, trivially copyable.
struct ControlSnapshot {
    ControlSample sample{};
    SafetyState state = SafetyState::Off;
    TeleopMode teleopMode = TeleopMode::Disengaged;
    double alignmentError = 0; ///< rad, master vs the image of the slave (engage check)
    double engageTolerance = 0;
    std::uint16_t clamps = 0;
    std::uint8_t legLimitMask = 0; ///< with kClampLegStroke: the legs at a stroke limit (TeleopOutput)
    MasterFkStatus fkStatus = MasterFkStatus::InvalidInput;
    double masterCondition = 0;
    std::array<ActiveFault, 8> faults{};
    std::uint8_t faultCount = 0;
    std::uint16_t reactions = 0;
    ProcedureStep step = ProcedureStep::SetTargetAndEntry;
    ProcedureMeasurements measurements{};
    bool targetSet = false;
    std::array<double, 3> target{}; ///< m, RCM frame
    int corrections = 0;
    int punctures = 0;
    PunctureEvent lastPuncture{};
    std::array<NodeHealth, kRigNodeCount> nodes{};
    double forceLimit = 0;       ///< N
    double handleSaturation = 0; ///< N
    bool forceControlActive = false;
    /// m, the needle's shaft (RCM -> tip) to the critical structure's wall, this cycle (NaN: no
    /// structure; negative: inside)
    double breachDistance = std::numeric_limits<double>::quiet_NaN();
    double breachMinDistance = std::numeric_limits<double>::quiet_NaN(); ///< m, least since it was set
    planning::BreachLevel breachLevel = planning::BreachLevel::Clear;
    double breachWarning = 0;         ///< m, the configured warning distance (procedure.breach_warning_mm)
    double breachHold = 0;            ///< m, the configured hold distance (procedure.breach_hold_mm)
    NeedleHoldStatus needleHold{};    ///< the supervisor's needle hold (latched: the needle only comes out)
    LoopStatsSummary loop{};          ///< filled by the loop
    std::uint64_t samplesDropped = 0; ///< recorder ring overflow (filled by the loop)
    std::uint64_t eventsDropped = 0;
    RigDiagnostics rig{}; ///< bus counters and the latest EMCYs (filled by the loop from the rig)
};

struct ControlCycleConfig {
    MasterGeometry master{};
    SlaveGeometry slave{};
    ControlConfig control{};
    PhantomLayout phantom = PhantomLayout::defaults();
};

class ControlCycle {
public:
    static constexpr std::size_t kMaxEvents = 16;

    /// Edge code: the configuration is validated; the cycle preallocates everything it needs.
    explicit ControlCycle(const ControlCycleConfig& config);

    /// Power on and boot results (not real-time; before the loop starts).
    void powerOn(double time);
    void bootComplete(double time, bool ok);

    /// An operator command, acted on now (real-time safe).
    void handle(const OperatorCommand& command, double time);
    /// One cycle at `time` (s since start).
    void step(double time, const RigState& state, RigCommand& command);

    const ControlSample& sample() const { return sample_; }
    void fillSnapshot(ControlSnapshot& snapshot) const;
    /// Events produced by handle()/step() since clearEvents() was last called.
    std::size_t eventCount() const { return eventCount_; }
    const SessionEvent& event(std::size_t i) const { return events_[i]; }
    void clearEvents() { eventCount_ = 0; }
    std::uint32_t eventsDropped() const { return eventsDropped_; }

    const Supervisor& supervisor() const { return supervisor_; }
    const Procedure& procedure() const { return procedure_; }
    const Teleoperation& teleoperation() const { return teleop_; }
    const ControlCycleConfig& config() const { return config_; }
    const MasterForwardResult& masterFk() const { return pose_.master; }
    const planning::BreachMonitor& breach() const { return breach_; }
    const SlavePose& slaveMeasured() const { return pose_.slave; }
    double period() const { return period_; }
    /// The engage probe of the master encoders (its counters; the loop's thread only).
    const EncoderProbe& encoderProbe() const { return encoderProbe_; }
    /// The loop reports its deadline-miss streak before each step.
    void setOverrunStreak(std::uint32_t streak) { overrunStreak_ = streak; }
    /// ...and how much later than one period after the previous cycle this one started (s).
    void setCycleLateness(double lateness) { cycleLateness_ = lateness; }
    /// The loop's rig read/write outcome for the next step() (RigIoFlag bits; 0: both fine) and,
    /// when one failed, the rig's message (copied, truncated; appended to the fault's event).
    void setRigIo(std::uint8_t failedBits, const char* message);

private:
    void pushEvent(double time, SessionEventKind kind, std::uint8_t from, std::uint8_t to, const char* reason,
                   double v0 = 0, double v1 = 0);
    void takeSupervisorEvents(const SafetyOutputs& out);
    void checkFrozenEncoders(const RigState& state);
    /// The engage probe's cycle: its torque (probeTorque_, added to the haptics) and verdict (probed_).
    void probeEncoders(const RigState& state, bool engaged);
    /// The cycle's sample: measured and commanded values, then the modes and flags.
    void recordSample(double time, const RigState& state, const RigCommand& command);
    void takeProcedureEvents();
    void setStructure(const OperatorCommand& command, double time);
    double updateBreach(double time);
    void followNeedleHold(const NeedleHoldStatus& hold);
    void syncTeleopWithSupervisor(double time);
    TeleopInput teleopInput() const;

    ControlCycleConfig config_;
    double period_;
    PoseTracker tracker_{};
    MeasuredPose pose_{}; ///< this cycle's measured pose
    Teleoperation teleop_;
    ForcePath forcePath_;
    MasterHaptics haptics_;
    Supervisor supervisor_;
    Procedure procedure_;
    PunctureDetector puncture_;
    ForceControlledInsertion forceControl_;
    planning::BreachMonitor breach_;

    double handle_ = 0;
    double needleDepth_ = 0;
    bool clutch_ = false;
    bool emergencyPressed_ = false;
    bool haveState_ = false;
    TeleopOutput teleopOut_{};
    ForcePathOutput forceOut_{};
    SafetyOutputs safetyOut_{};
    double lastHandleForce_ = 0;
    std::array<double, 4> lastLegTargets_{};
    double lastDepthTarget_ = 0;
    bool slaveCommanded_ = false;
    std::uint32_t overrunStreak_ = 0;
    double cycleLateness_ = 0;
    std::uint8_t rigIoFailed_ = 0;
    std::array<char, 96> rigIoMessage_{};
    MasterConstants masterConstants_;
    FrozenEncoderCheck frozenEncoder_;
    FrozenEncoderResult frozen_{};
    EncoderProbe encoderProbe_;
    EncoderProbeResult probed_{};
    std::array<double, 4> probeTorque_{};

    ControlSample sample_{};
    std::array<SessionEvent, kMaxEvents> events_{};
    std::size_t eventCount_ = 0;
    std::uint32_t eventsDropped_ = 0;
};

/// The cycle's configuration from the whole rig configuration (edge code; throws ConfigError).
ControlCycleConfig controlCycleConfigFromJson(const Json& root);

} // namespace ns
