#pragma once
// What the control loop hands to the recorder (one ControlSample per cycle) and to everyone
// who shows or stores what happened (SessionEvent). Plain, trivially copyable, SI units.
#include "core/procedure/procedure.hpp"
#include "core/safety/supervisor.hpp"

#include <array>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace ns {


struct ControlSample {
    double time = 0;                     ///< s since the session started
    std::array<double, 4> masterJoint{}; ///< rad
    std::array<double, 3> masterMu{};    ///< rad, FK result
    double masterResidual = 0;           ///< redundant-chain residual
    std::uint8_t fkIterations = 0;
    std::uint8_t fkStatus = 0;                   ///< MasterFkStatus
    double handlePosition = 0;                   ///< m
    std::array<double, 3> slaveMu{};             ///< rad, measured (slave FK)
    double slavePlateDistance = 0;               ///< m
    std::array<double, 4> legLength{};           ///< m, measured
    std::array<double, 4> legTarget{};           ///< m, commanded
    double needleDepth = 0;                      ///< m, measured
    double needleDepthTarget = 0;                ///< m, commanded
    double forceRaw = 0;                         ///< N, sensor
    double forceFiltered = 0;                    ///< N, after tare and low-pass
    double handleForceCommand = 0;               ///< N
    std::array<double, 4> masterTorqueCommand{}; ///< N m
    std::array<double, 3> tipPosition{};      ///< m, base frame (RCM at the origin)
    SafetyState mode = SafetyState::Off;         ///< supervisor state
    std::uint8_t teleopMode = 0;              ///< TeleopMode (Clutch shows here)
    ProcedureStep step = ProcedureStep::SetTargetAndEntry;
    std::uint16_t clampFlags = 0;             ///< teleoperation clamps active this cycle
    double periodError = 0;                   ///< s, wake-up lateness of this cycle
    double computeTime = 0;                   ///< s, read -> write
};
static_assert(std::is_trivially_copyable_v<ControlSample>);

enum class SessionEventKind : std::uint8_t {
    StateTransition,
    Fault,
    FaultCleared,
    Puncture,
    ProcedureStep,
    OperatorAction,
    Note
};
const char* toString(SessionEventKind k);

struct SessionEvent {
    double time = 0; ///< s since the session started
    SessionEventKind kind = SessionEventKind::Note;
    std::uint8_t from = 0;         ///< previous state/step (enum value), where it applies
    std::uint8_t to = 0;           ///< new state/step
    std::array<double, 2> value{}; ///< e.g. puncture: peak force N, depth m
    char reason[120] = {};         ///< plain words, NUL-terminated

    void setReason(const char* text)
    {
        std::strncpy(reason, text, sizeof(reason) - 1);
        reason[sizeof(reason) - 1] = '\0';
    }
};
static_assert(std::is_trivially_copyable_v<SessionEvent>);

/// The plan of a procedure, for the report: the needle enters at `entry` (the RCM, base frame)
/// and should reach `target` along the straight line between them. Metres.
struct SessionPlan {
    bool valid = false;
    std::array<double, 3> entry{};  ///< m, base frame
    std::array<double, 3> target{}; ///< m, base frame
    double targetRadius = 0;        ///< m, acceptance radius around the target centre
};
static_assert(std::is_trivially_copyable_v<SessionPlan>);

/// How the procedure ended, as the procedure logic judged it.
struct SessionResult {
    bool valid = false;
    bool targetReached = false;
    double tipToTargetDistance = 0; ///< m, final needle tip to target centre
    double finalDepth = 0;          ///< m
};
static_assert(std::is_trivially_copyable_v<SessionResult>);

} // namespace ns
