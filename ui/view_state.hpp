#pragma once
// What the console's widgets draw: plain data, filled by the lead from the control loop's
// snapshot on the GUI thread (so std::string and std::vector are fine here). Widgets present
// this state; they decide nothing from it. SI units (m, rad, N, s) like the rest of the core.
#include "core/kinematics/rotations.hpp"
#include "core/rig/rig_types.hpp"
#include "core/session/session_types.hpp"
#include "ui/guidance_view.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace ns::ui {

/// What the status panel shows as the rig's mode: the supervisor's state, with Clutch shown
/// while the operator holds the clutch in an engaged state (the core keeps those apart:
/// SafetyState and TeleopMode).
enum class SupervisorState : std::uint8_t {
    Off,
    Booting,
    Ready,
    Align,
    Insert,
    Steer,
    Clutch,
    Retract,
    Fault,
    EmergencyStop
};

/// The slave robot, the needle and the plan, as shown in the slave view.
struct SlaveViewState {
    Vec3 mu = Vec3::Zero();            ///< rad, measured orientation (slave FK)
    double plateDistance = 0.080;      ///< m, top-plate centre along the needle axis
    std::array<double, 4> legLength{}; ///< m, measured (labels; the drawn legs follow the pose)
    std::uint8_t legLimitMask = 0;     ///< bit i set: leg i at a stroke limit (warning colour)
    double needleDepth = 0;            ///< m past the RCM, positive into the body
    Vec3 target{0.0, 0.0, -0.040};     ///< m, planned target in the base (RCM) frame
    bool targetSet = true;             ///< false: no plan yet (no planned line, no distance)
    std::uint32_t trajectoryEpoch = 0; ///< a change clears the drawn tip trajectory

    bool operator==(const SlaveViewState& o) const
    {
        return mu.cwiseEqual(o.mu).all() && plateDistance == o.plateDistance && legLength == o.legLength &&
               legLimitMask == o.legLimitMask && needleDepth == o.needleDepth && target.cwiseEqual(o.target).all() &&
               targetSet == o.targetSet && trajectoryEpoch == o.trajectoryEpoch;
    }
};

enum class MasterHandleState : std::uint8_t {
    Free,   ///< nobody holds the handle / teleoperation not engaged
    Held,   ///< engaged, the operator drives the slave
    AtLimit ///< a workspace or stroke limit is active (clamped)
};

/// The master device as shown in the master view.
struct MasterViewState {
    Vec3 mu = Vec3::Zero();      ///< rad, platform orientation (master FK)
    std::array<double, 4> phi{}; ///< rad, actuated base joint angles phi1 of chains 1..4
    double handlePosition = 0;   ///< m along the handle stroke
    MasterHandleState state = MasterHandleState::Free;
    bool encoderInconsistent = false; ///< redundant-chain check failed (shown as a warning)

    bool operator==(const MasterViewState& o) const
    {
        return mu.cwiseEqual(o.mu).all() && phi == o.phi && handlePosition == o.handlePosition && state == o.state &&
               encoderInconsistent == o.encoderInconsistent;
    }
};

/// Operator actions the procedure panel offers; the core says which are accepted now.
enum ProcedureAction : std::uint32_t {
    kActionEngage = 1u << 0,
    kActionClutch = 1u << 1,
    kActionLockOrientation = 1u << 2,
    kActionNextStep = 1u << 3,
    kActionRetract = 1u << 4,
    kActionSetTarget = 1u << 5,
    kActionReleaseStop = 1u << 6, ///< release the latched emergency stop (shown while stopped)
    kActionRearm = 1u << 7,       ///< leave Fault / EmergencyStop (no cause left)
};

constexpr int kProcedureStepCount = static_cast<int>(ProcedureStep::Done) + 1;

struct ProcedureViewState {
    ProcedureStep current = ProcedureStep::SetTargetAndEntry;
    std::uint32_t completedSteps = 0; ///< bit per ProcedureStep value: done at least once
    int insertionPass = 0;            ///< rounds of insert/check/steer so far (the paper repeats them)
    std::string instruction;          ///< what the operator should do now (from the procedure)
    std::string measurement;          ///< e.g. the last check's tip-to-target numbers
    std::string tolerances;           ///< the alignment tolerance and the target's acceptance radius
    std::string notice;               ///< the latest refusal or announcement, with reason and remedy
    std::string clearance;            ///< "Distance to vessel: 4.2 mm" (the loop's breach monitor; "" = no structure)
    std::string clearanceAlert;       ///< the breach warning or the needle hold in words ("" = clear)
    bool needleHeld = false;          ///< the supervisor's needle hold is latched (the alert is the hold's)
    bool stopped = false;             ///< Fault / EmergencyStop: the Now panel offers the way back
    std::uint32_t enabledActions = 0; ///< ProcedureAction bits accepted in this state
    bool engaged = false;
    bool clutchActive = false;
    bool orientationLocked = false;
    Vec3 target{0.0, 0.0, -0.040}; ///< m, the current target (pre-fills the editor)
};

struct FaultView {
    std::string name;    ///< short name, e.g. "heartbeat lost"
    std::string reason;  ///< what was detected, with numbers
    std::string remedy;  ///< what to do to re-arm
    double time = 0;     ///< s since the session started
    bool active = true;  ///< condition still present
    bool latched = true; ///< needs an explicit re-arm

    bool operator==(const FaultView&) const = default;
};

struct BusView {
    std::string name; ///< e.g. "master"
    double load = 0;  ///< fraction of the bit rate in use, 0..1
    bool busOff = false;
    std::uint32_t errorFrames = 0;
};

struct LoopView {
    double rateHz = 0;            ///< measured cycle rate
    double periodErrorMedian = 0; ///< s, wake-up lateness
    double periodErrorP99 = 0;    ///< s
    double periodErrorMax = 0;    ///< s
    double timerBaselineP99 = 0;  ///< s, a bare timer loop's p99 in the same run (0 = not measured)
    double computeTimeP99 = 0;    ///< s, read -> write
    std::uint64_t deadlineMisses = 0;
    std::uint64_t samplesDropped = 0; ///< recorder ring overflow
};

/// The OpenIGTLink link's counters (app/console/igtl_link), shown while the link is on.
struct LinkView {
    bool enabled = false;
    std::string address; ///< where it listens, "127.0.0.1:18944"
    std::size_t clients = 0;
    std::uint64_t sent = 0;           ///< messages written to clients
    std::uint64_t dropped = 0;        ///< messages a full client queue could not take
    std::uint64_t protocolClosed = 0; ///< connections closed: the stream could not be framed (malformed)
    std::uint64_t skipped = 0;        ///< whole messages skipped (bad CRC, unknown type, ...)
    std::uint64_t plansReceived = 0;
    std::uint64_t plansRefused = 0;
};

struct StatusViewState {
    std::string backend; ///< e.g. "simulated rig", "SocketCAN can0"
    std::string session; ///< the session file: "Recording to FILE (...)", "Replay of FILE" ("" = none)
    SupervisorState state = SupervisorState::Off;
    std::string stateReason; ///< reason of the last transition
    bool emergencyStopActive = false;
    bool rearmAllowed = false;   ///< the re-arm button is offered
    bool releaseAllowed = false; ///< the emergency stop is latched: "Release emergency stop" is offered
    std::string notice;          ///< the status bar's message (same text as the Now panel's notice)
    std::string quitWarning;     ///< what quitting now would do (needle in / engaged); "" = quit freely
    std::string rearmHint;       ///< what to do before re-arming
    std::vector<FaultView> faults;
    LoopView loop;
    std::vector<BusView> buses;
    std::array<NodeHealth, kRigNodeCount> nodes{};
    bool nodesKnown = true; ///< false in a replay: node health is not recorded, the table says so
    LinkView link;          ///< the navigation link (OpenIGTLink), when on
    /// "Distance to vessel: 4.2 mm" (the loop's breach monitor, as in the Now panel; "" = no structure)
    std::string clearance;
    bool clearanceAlert = false; ///< the breach warning or the needle hold is on
};

/// Everything the main window shows at display rate.
struct ConsoleViewState {
    SlaveViewState slave;
    MasterViewState master;
    ProcedureViewState procedure;
    StatusViewState status;
    GuidanceViewState guidance; ///< the targeting view (app/console/guidance: fillGuidanceView)
    double forceLimit = 4.0;    ///< N, drawn as the limit line on the force plot
};

} // namespace ns::ui
