#pragma once
// What the console sends over OpenIGTLink, made from the loop's snapshot (ControlSnapshot, read
// with ControlLoop::snapshot() on the server's thread, never on the loop's). Frame "Robot" is the
// slave's base frame with the RCM at the origin; millimetres on the wire (igtl_codec). Time stamps
// are the sample's time (s since the session started), so a receiver can match them to the
// session's samples.
//
// Every call of encode():
//   TRANSFORM NeedleTipToRobot   rotation eulerXyz(slaveMu), translation the measured tip position
//   TRANSFORM NeedleBaseToRobot  the same rotation, translation the moving plate's centre (d along the axis)
//   TRANSFORM TargetToRobot      identity rotation at the target, once one is set
//   TRANSFORM ImageToRobot       the image registration, once setRegistration() was called
//   POINT     Plan               Entry and RCM (the same point on this robot: the slave sits on the
//                                skin about its RCM) and Target once set
//   STATUS    RigState           code 1 (OK), 3 (emergency stop) or 18 (fault); error name the
//                                supervisor state, message the state, step and fault count
//   SENSOR    NeedleForce        N, the filtered needle force
//   SENSOR    NeedleDepth        mm, the measured needle depth
// and when it changes since the previous call:
//   STRING    ProcedureStep      "step SetTargetAndEntry -> Align"
//   STRING    Event              "state Ready -> Align"
//   STATUS    Fault              one per newly latched fault: code 18, subcode the FaultKind, error
//                                name the kind, message "<kind> on <node>: value V, threshold T (SI)"
#include "core/control/control_cycle.hpp"
#include "hardware/igtl/igtl_codec.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

namespace ns::igtl {

class SnapshotFeed {
public:
    /// Appends the messages for `s` (see above) to `out`.
    void encode(const ControlSnapshot& s, std::vector<std::uint8_t>& out);
    /// The image-to-robot registration to stream as ImageToRobot (none: not sent).
    void setRegistration(std::optional<Transform> imageToRobot);

private:
    void encodeChanges(const ControlSnapshot& s, std::vector<std::uint8_t>& out);

    bool first_ = true;
    ProcedureStep lastStep_ = ProcedureStep::SetTargetAndEntry;
    SafetyState lastState_ = SafetyState::Off;
    std::array<FaultKind, 8> lastFaults_{};
    std::uint8_t lastFaultCount_ = 0;
    std::optional<Transform> registration_;
};

} // namespace ns::igtl

namespace ns::igtl {

/// The answer to a plan received from the navigation side (TRANSFORM TargetToRobot /
/// TargetToImage / ImageToRobot, or POINT): a received plan is never a command. Refused with the
/// reason: malformed (does not decode, not rigid), not a plan (any other message), or the wrong
/// step (only SetTargetAndEntry takes a plan). `acceptable` true means only that it may be shown to
/// the clinician for confirmation; the reply then says so (code 1, "awaiting-confirm").
struct PlanReview {
    bool acceptable = false;
    StatusMessage reply;
};
/// What a received robot-frame target (TRANSFORM TargetToRobot, the entry at the RCM) is checked
/// against: the slave's workspace and the procedure's limits (planning::checkPlan), refused
/// "out-of-workspace" with the limit and by how much. TargetToImage and ImageToRobot need the
/// image registration, which the clinician confirms in the console: they are not checked here.
struct PlanWorkspace {
    SlaveGeometry slave{};
    ProcedureConfig procedure{};
};
PlanReview reviewPlan(const Message& m, const ControlSnapshot& s, const PlanWorkspace* workspace = nullptr);

} // namespace ns::igtl
