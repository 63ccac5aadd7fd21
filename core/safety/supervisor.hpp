#pragma once
// The safety supervisor: an explicit state machine (a transition table over enums) plus the
// per-cycle detections and their safe reactions. One update() per control cycle: fixed-size
// SafetyInputs in, fixed-size SafetyOutputs out, no allocation, no exceptions.
//
//   Off -> Booting -> Ready -> Engaged{Align, Insert, Steer, Retract} (no homing: the rig's
//   encoders are absolute, core/safety/README.md); any powered state -> Fault on a
//   detection, -> EmergencyStop on the operator's stop. Faults LATCH: the state stays Fault and
//   the fault stays listed until the operator re-arms, and a re-arm is refused while any
//   listed cause is still present (or the emergency stop is still pressed).
//
// Every transition (and every refused request, and every new fault while already in Fault)
// produces a SupervisorEvent {time, from, to, trigger, fault kind, node, value, threshold} for
// the GUI, the session and the report; formatEvent() turns one into words (no allocation).
//
// Reactions are set in the very cycle the detection is made, so they reach the rig with that
// cycle's write (1 cycle; the requirement is 2). The base reaction to any fault: needle drive
// holds its measured depth, slave legs hold their measured lengths, handle force ramps to zero,
// master joints hold (joint-space PD, see master_haptics). Escalations: a fault on a slave
// node quick-stops that drive group; a fault that makes the master's measurement or drives
// untrustworthy (its nodes, FK, encoder inconsistency) turns the master torque off instead of
// holding; non-finite data, bus-off and the emergency stop quick-stop everything.
#include "core/kinematics/master_kinematics.hpp"
#include "core/rig/rig_types.hpp"
#include "core/safety/encoder_probe.hpp"
#include "core/safety/frozen_encoder.hpp"

#include <array>
#include <cstdint>
#include <limits>
#include <string>

namespace ns {

enum class SafetyState : std::uint8_t {
    Off,
    Booting,
    Ready = 3, ///< 2 was Homing, never entered (absolute encoders); states are stored by number
    Align,     ///< engaged: slave orientation follows, needle retracted
    Insert,    ///< engaged: orientation locked, needle depth follows the handle
    Steer,     ///< engaged: needle inserted, orientation follows about the RCM
    Retract,   ///< engaged: needle coming out
    Fault,
    EmergencyStop,
    Count
};
constexpr std::size_t kSafetyStateCount = static_cast<std::size_t>(SafetyState::Count);
const char* toString(SafetyState s);
constexpr bool isEngaged(SafetyState s)
{
    return s == SafetyState::Align || s == SafetyState::Insert || s == SafetyState::Steer || s == SafetyState::Retract;
}

enum class SafetyTrigger : std::uint8_t {
    PowerOn,
    BootComplete, ///< nodes configured and enabled: the rig is ready (absolute encoders, no homing)
    BootFailed,
    Engage, ///< to Align with the needle retracted, to Insert with it inserted
    SelectAlign,
    SelectInsert,
    SelectSteer,
    SelectRetract,
    RetractComplete,
    Disengage,
    FaultDetected,
    EmergencyStop,
    Rearm,
    PowerOff,
    ResetDriveFaults, ///< not a transition: pulses CiA 402 fault reset on faulted drives (in Fault only)
    NeedleHold,       ///< the needle's shaft within breachHold of the critical structure (steer -> insert)
    Count
};
const char* toString(SafetyTrigger t);

enum class FaultKind : std::uint8_t {
    None,
    HeartbeatLost,
    PdoStale,
    DriveFault,
    Emcy,
    BusOff,
    FkNotConverged,
    FkBranchMismatch,
    EncoderInconsistency, ///< the redundant chain disagrees; which chain is wrong cannot be known
    SlaveTrackingError,   ///< node: the leg or the needle drive
    ForceLimit,
    ForceSensorOverload,
    ForceSensorFault,
    ForceSensorStale, ///< the sensor's rolling counter stopped advancing
    NonFinite,
    LoopOverrun,
    EmergencyStop,
    LoopWatchdog, ///< one cycle came later than the watchdog limit after the previous one (appended: kinds are stored
                  ///< by number)
    RigIo,        ///< the rig's read or write failed (value: kRigReadFailed | kRigWriteFailed); appended
    /// the needle's shaft within SafetyConfig::breachHold of the critical structure's wall (value:
    /// the distance, m): not a Fault state, the needle may only come out (SafetyOutputs::needleHold); appended
    NeedleHold,
    /// a master chain's reading did not change under the engage probe's torque pulse while the other
    /// chains moved (encoder_probe.hpp; node: the chain, value: the others' motion, rad); appended
    EncoderStuck,
    Count
};
const char* toString(FaultKind k);

/// Why a request was refused (None when accepted).
enum class Refusal : std::uint8_t {
    None,
    NotAllowedInState,
    CauseStillPresent,    ///< re-arm while a latched fault's cause persists
    EmergencyStopPressed, ///< re-arm while the stop button is still pressed
    NeedleHeld            ///< steering while the needle hold is latched (retract, then re-arm)
};
const char* toString(Refusal r);

enum ReactionFlag : std::uint16_t {
    kReactNeedleHold = 1u << 0,       ///< needle depth target = depth measured at detection
    kReactNeedleQuickStop = 1u << 1,  ///< CiA 402 quick stop on the needle drive
    kReactSlaveHold = 1u << 2,        ///< leg targets = lengths measured at detection
    kReactSlaveQuickStop = 1u << 3,   ///< quick stop on the four leg drives
    kReactHandleRampToZero = 1u << 4, ///< |handle force| <= a ceiling ramping to zero
    kReactMasterHold = 1u << 5,       ///< master joints hold (PD) at the angles measured at detection
    kReactMasterTorqueOff = 1u << 6,  ///< master joint torques zero (measurement untrustworthy)
    kReactNeedleNoAdvance = 1u << 7,  ///< needle depth target <= the depth at the needle hold (retract only)
};

/// SafetyInputs::rigIoFailed bits, and the value of a RigIo fault.
enum RigIoFlag : std::uint8_t {
    kRigReadFailed = 1u << 0,  ///< this cycle's RigInterface::read() returned Error
    kRigWriteFailed = 1u << 1, ///< the previous cycle's RigInterface::write() returned Error
};

/// Fixed-size, allocation-free record of one transition or notable refusal.
struct SupervisorEvent {
    double time = 0;
    SafetyState from = SafetyState::Off;
    SafetyState to = SafetyState::Off;
    SafetyTrigger trigger = SafetyTrigger::PowerOn;
    FaultKind fault = FaultKind::None; ///< the detection behind FaultDetected / a refusal
    RigNode node = RigNode::Count;     ///< Count = not node-specific
    Refusal refusal = Refusal::None;   ///< != None: a refused request (from == to)
    double value = 0;                  ///< measured value (SI) where it applies
    double threshold = 0;              ///< its limit (SI)
};
/// The event in plain words, the one text for the session, the GUI and the report: e.g.
/// "insert -> fault: force-limit, 8.6 N > 8 N", "select-insert refused in ready: not allowed in
/// this state", "ready -> align: engage". Real-time safe (no allocation): writes at most size-1
/// characters and a NUL into out, returns how many it wrote.
std::size_t formatEvent(const SupervisorEvent& e, char* out, std::size_t size);
/// formatEvent() with the time in front, e.g. "12.345 s: insert -> fault: force-limit, ..." (edge code).
std::string describe(const SupervisorEvent& e);

struct ActiveFault {
    FaultKind kind = FaultKind::None;
    RigNode node = RigNode::Count;
    double detectedAt = 0; ///< s
    double value = 0;      ///< at detection (SI)
    double threshold = 0;
    bool causePresent = false;     ///< the condition is still detected in the latest cycle
    std::uint32_t occurrences = 0; ///< cycles in which it was detected since the latch
};

struct SafetyConfig {
    double forceLimit = 8; ///< N, |needle force|
    /// m: the needle's shaft this close to the critical structure's wall is a NeedleHold
    /// (procedure.breach_hold_mm; the control cycle copies it from ProcedureConfig::breachHold)
    double breachHold = 0.0015;
    /// rad, redundant-chain residual. With the master FK's normalisation a 3 deg encoder fault gives
    /// 0.34-0.95 deg RMS at tilts 0-40 deg about x, but as little as 0.11 deg elsewhere in the
    /// workspace (master_kinematics.hpp), where 0.5 deg only catches faults above ~14 deg.
    double residualLimit = 0.5 * 3.14159265358979323846 / 180;
    double trackingErrorLimit = 0.002; ///< m, |command - measured| of legs and needle
    std::uint32_t overrunStreak = 5;   ///< consecutive deadline misses
    /// s: a cycle that starts more than this after its period since the previous cycle is a
    /// LoopWatchdog fault, in that very cycle (dVRK's watchdog: 30 ms). Config safety.loop_watchdog_ms.
    double watchdogLimit = 0.030;
    /// rad: a master reading frozen bit-for-bit while the pose moves its joint by more than this is
    /// an EncoderInconsistency of that chain's node (frozen_encoder.hpp). Config safety.frozen_encoder_deg.
    double frozenEncoderLimit = 0.1 * 3.14159265358979323846 / 180;
    /// The engage probe of the master encoders (encoder_probe.hpp): config safety.encoder_probe_*
    /// (torque 0 turns it off).
    EncoderProbeConfig encoderProbe{};
    /// Cycles without a new sensor counter value; keep it above loop rate / sensor rate.
    std::uint32_t forceStaleCycles = 5;
    double handleRampRate = 100;        ///< N/s, ramp of the handle force to zero
    double retractedDepth = 0.0005;     ///< m, needle counts as retracted at or below
    std::uint32_t faultResetCycles = 3; ///< cycles of CiA 402 fault reset per request
    std::array<bool, kRigNodeCount> monitored = {true, true, true, true, true, true,
                                                 true, true, true, true, true}; ///< per RigNode
};

/// Everything the supervisor looks at in one cycle (assembled by the control cycle).
struct SafetyInputs {
    double period = 1e-3; ///< s, the loop period
    RigState rig{};       ///< as read this cycle (time, health, sensor flags, positions)
    /// s, the session clock the operator's requests and the recorded samples use: fault events are
    /// stamped with it (NaN: the rig's clock, rig.time, as stand-alone tests drive it).
    double time = std::numeric_limits<double>::quiet_NaN();
    double needleForce = 0;   ///< N, tared force used for the limit (the force path's tared value)
    bool fkEvaluated = false; ///< the master FK ran this cycle
    MasterFkStatus fkStatus = MasterFkStatus::Converged;
    double fkResidual = 0;                    ///< rad-equivalent redundant-chain residual
    std::array<double, 4> legTrackingError{}; ///< m, |command - measured| (valid while commanded)
    double needleTrackingError = 0;           ///< m
    bool slaveCommanded = false;              ///< the slave follows commands this cycle (tracking checked)
    std::uint32_t overrunStreak = 0;          ///< from LoopStats
    double cycleLateness =
        0; ///< s this cycle started later than one period after the previous one (the loop measures it)
    FrozenEncoderResult frozenEncoder{}; ///< the frozen-reading check of the master encoders (chain -1: none)
    EncoderProbeResult encoderProbe{};   ///< the engage probe's verdict this cycle (chain -1: none)
    bool emergencyStopPressed = false;   ///< the operator's stop (level, not edge)
    std::uint8_t rigIoFailed = 0;        ///< RigIoFlag bits: the rig's read/write failed (a RigIo fault)
    double lastHandleForce = 0;          ///< N, the previous cycle's handle command
    /// m, the needle's shaft to the critical structure's wall (the breach monitor; NaN: no structure)
    double breachDistance = std::numeric_limits<double>::quiet_NaN();
};

/// The needle hold (FaultKind::NeedleHold): latched while engaged or ready when the shaft comes
/// within SafetyConfig::breachHold of the structure; the needle may then only come out (depth
/// target <= depth, steering refused) until a re-arm, accepted once the shaft is beyond it.
struct NeedleHoldStatus {
    bool latched = false;
    bool causePresent = false; ///< the latest cycle's distance is within the hold distance
    double detectedAt = 0;     ///< s
    double distance = 0;       ///< m, at detection
    double threshold = 0;      ///< m, the hold distance
    double depth = 0;          ///< m, the needle depth at detection: the deepest allowed while latched
};

struct SafetyOutputs {
    static constexpr std::size_t kMaxFaults = 16;
    static constexpr std::size_t kMaxEvents = 8;

    SafetyState state = SafetyState::Off;
    std::uint16_t reactions = 0; ///< ReactionFlag bits to apply this cycle
    std::array<ActiveFault, kMaxFaults> faults{};
    std::uint8_t faultCount = 0;
    std::uint32_t faultsDropped = 0; ///< latched faults beyond kMaxFaults (counted, never silent)
    double detectedAt = 0;           ///< s, first detection of the current fault episode (0: none)
    std::uint32_t cyclesSinceDetection = 0;
    std::uint32_t reactionLatencyCycles =
        0; ///< cycles from detection to the reaction reaching the rig (1: this cycle's write)
    std::uint32_t cyclesToSafeState =
        0;                            ///< at detection: cycles until every reaction is complete (handle ramp included)
    double handleForceCeiling = 0;    ///< N, |handle force| allowed while ramping
    std::array<double, 4> holdLegs{}; ///< m, captured at detection
    double holdNeedleDepth = 0;       ///< m
    std::array<double, 4> holdMasterJoints{}; ///< rad
    std::array<DriveRequest, kRigNodeCount> driveRequests{};
    std::array<SupervisorEvent, kMaxEvents> events{}; ///< produced since the previous update
    std::uint8_t eventCount = 0;
    std::uint32_t eventsDropped = 0; ///< beyond kMaxEvents in one cycle (counted)
    NeedleHoldStatus needleHold{};   ///< kept apart from faults: no Fault state, the rig keeps working

    bool hasFault(FaultKind k) const;
};

struct RequestResult {
    bool accepted = false;
    Refusal refusal = Refusal::None;
    FaultKind blockingFault = FaultKind::None; ///< with CauseStillPresent: one that persists
    SafetyState state = SafetyState::Off;      ///< state after the request
};

class Supervisor {
public:
    explicit Supervisor(const SafetyConfig& config = {});

    /// An operator or system request (a table transition). Real-time safe. The event it produces
    /// is delivered in the next update()'s outputs.
    RequestResult request(SafetyTrigger trigger, double time);
    /// One cycle: detections, latching, reactions, drive requests. Real-time safe.
    const SafetyOutputs& update(const SafetyInputs& in);

    SafetyState state() const { return state_; }
    /// The needle counts as out of the body (depth at most safety.retracted_depth_mm) in the
    /// depth of the last update(): the fact the NeedleRetracted guards of the table check.
    bool needleRetracted() const { return needleDepth_ <= config_.retractedDepth; }
    const SafetyOutputs& outputs() const { return out_; }
    const SafetyConfig& config() const { return config_; }

private:
    struct Detection {
        FaultKind kind;
        RigNode node;
        double value;
        double threshold;
    };
    void detect(const SafetyInputs& in);
    void detectNeedleHold(const SafetyInputs& in, double now);
    void addDetection(FaultKind kind, RigNode node, double value, double threshold);
    bool latched(FaultKind kind, RigNode node) const;
    /// Adds (or refreshes) a latched fault; true when it is new.
    bool addLatched(FaultKind kind, RigNode node, double time, double value, double threshold, bool causePresent);
    void clearFaults();
    void computeReactions(const SafetyInputs& in);
    void pushEvent(const SupervisorEvent& e);
    bool transition(SafetyTrigger trigger, double time, FaultKind fault, RigNode node, double value, double threshold);
    void captureHolds(const RigState& rig, double lastHandleForce, double period);
    void rememberFinite(const RigState& rig);

    SafetyConfig config_;
    SafetyState state_ = SafetyState::Off;
    bool booted_ = false;
    bool emergencyPressed_ = false;
    double needleDepth_ = 0;
    RigState lastRig_{};
    std::array<double, 4> finiteLegs_{};
    std::array<double, 4> finiteMasterJoints_{};
    double finiteNeedleDepth_ = 0;
    double lastHandleForce_ = 0;
    double period_ = 1e-3;

    std::array<Detection, 48> detections_{};
    std::size_t detectionCount_ = 0;
    std::array<std::uint32_t, kRigNodeCount> lastEmcyCount_{};
    bool emcyInitialised_ = false;
    std::uint8_t lastForceCounter_ = 0;
    std::uint32_t forceCounterSame_ = 0;
    bool forceCounterSeen_ = false;
    std::uint32_t faultResetRemaining_ = 0;
    double rampStartForce_ = 0;

    std::array<SupervisorEvent, SafetyOutputs::kMaxEvents> pending_{};
    std::uint8_t pendingCount_ = 0;
    std::uint32_t pendingDropped_ = 0;

    SafetyOutputs out_;
};

/// Applies the supervisor's reactions to a command (after teleoperation and the force path):
/// holds, quick stops, the handle-force ceiling, master torque off; the drive requests always.
/// MasterHold is NOT rendered here (it needs the PD of MasterHaptics with holdMasterJoints).
void applySafetyReactions(const SafetyOutputs& out, RigCommand& command);

} // namespace ns
