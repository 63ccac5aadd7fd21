#include "hardware/igtl/igtl_feed.hpp"

#include "core/kinematics/rotations.hpp"
#include "core/planning/plan_check.hpp"
#include "core/text/number_text.hpp"

#include <algorithm>
#include <optional>
#include <string>

namespace ns::igtl {

namespace {

Transform poseAt(const Eigen::Matrix3d& r, const std::array<double, 3>& positionM)
{
    Transform t;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            t.rotation[static_cast<std::size_t>(i * 3 + j)] = r(i, j);
    t.translationM = positionM;
    return t;
}

std::uint16_t statusCodeOf(SafetyState s)
{
    if (s == SafetyState::EmergencyStop) return kStatusPanic;
    if (s == SafetyState::Fault) return kStatusHardwareFailure;
    return kStatusOk;
}

std::string number(double v)
{
    return formatDecimal(v, 6);
}

} // namespace

void SnapshotFeed::setRegistration(std::optional<Transform> imageToRobot)
{
    registration_ = std::move(imageToRobot);
}

void SnapshotFeed::encode(const ControlSnapshot& s, std::vector<std::uint8_t>& out)
{
    const ControlSample& x = s.sample;
    const double t = x.time;
    const Eigen::Matrix3d r = eulerXyz(Vec3(x.slaveMu[0], x.slaveMu[1], x.slaveMu[2]));
    encodeTransform(out, "NeedleTipToRobot", t, poseAt(r, x.tipPosition));
    const Vec3 base = x.slavePlateDistance * r.col(2);
    encodeTransform(out, "NeedleBaseToRobot", t, poseAt(r, {base[0], base[1], base[2]}));
    if (s.targetSet) encodeTransform(out, "TargetToRobot", t, poseAt(Eigen::Matrix3d::Identity(), s.target));
    if (registration_) encodeTransform(out, "ImageToRobot", t, *registration_);

    std::vector<PointElement> plan(2);
    plan[0].name = "Entry";
    plan[1].name = "RCM";
    if (s.targetSet) {
        plan.emplace_back();
        plan.back().name = "Target";
        plan.back().positionM = s.target;
    }
    for (PointElement& p : plan) {
        p.group = "Plan";
        p.owner = "Robot";
    }
    encodePoints(out, "Plan", t, plan);

    const std::string state = toString(s.state);
    encodeStatus(
        out, "RigState", t,
        {statusCodeOf(s.state), static_cast<std::int64_t>(s.state), state,
         "state " + state + ", step " + toString(s.step) + ", " + std::to_string(s.faultCount) + " fault(s) latched"});
    const double force[1] = {x.forceFiltered};
    encodeSensor(out, "NeedleForce", t, force, newtons());
    const double depthMm[1] = {x.needleDepth * 1000.0};
    encodeSensor(out, "NeedleDepth", t, depthMm, millimetres());
    encodeChanges(s, out);
}

void SnapshotFeed::encodeChanges(const ControlSnapshot& s, std::vector<std::uint8_t>& out)
{
    const double t = s.sample.time;
    if (!first_ && s.step != lastStep_)
        encodeString(out, "ProcedureStep", t, std::string("step ") + toString(lastStep_) + " -> " + toString(s.step));
    if (!first_ && s.state != lastState_)
        encodeString(out, "Event", t, std::string("state ") + toString(lastState_) + " -> " + toString(s.state));
    const auto known = lastFaults_.begin() + lastFaultCount_;
    const std::uint8_t count = std::min<std::uint8_t>(s.faultCount, static_cast<std::uint8_t>(s.faults.size()));
    for (std::uint8_t i = 0; i < count; ++i) {
        const ActiveFault& f = s.faults[i];
        if (std::find(lastFaults_.begin(), known, f.kind) != known) continue;
        const std::string kind = toString(f.kind);
        const std::string node = f.node == RigNode::Count ? "the rig" : toString(f.node);
        encodeStatus(
            out, "Fault", t,
            {kStatusHardwareFailure, static_cast<std::int64_t>(f.kind), kind,
             kind + " on " + node + ": value " + number(f.value) + ", threshold " + number(f.threshold) + " (SI)"});
    }
    for (std::uint8_t i = 0; i < count; ++i)
        lastFaults_[i] = s.faults[i].kind;
    lastFaultCount_ = count;
    lastStep_ = s.step;
    lastState_ = s.state;
    first_ = false;
}

} // namespace ns::igtl

namespace ns::igtl {

namespace {

PlanReview refuse(std::uint16_t code, const char* name, std::string why)
{
    return {false, {code, 0, name, std::move(why)}};
}

} // namespace

PlanReview reviewPlan(const Message& m, const ControlSnapshot& s, const PlanWorkspace* workspace)
{
    const std::string what = m.header.type + " '" + m.header.device + "'";
    const bool transformPlan =
        m.header.type == "TRANSFORM" &&
        (m.header.device == "TargetToRobot" || m.header.device == "TargetToImage" || m.header.device == "ImageToRobot");
    if (!transformPlan && m.header.type != "POINT")
        return refuse(kStatusUnknownInstruction, "not-a-plan",
                      what + " is not a plan (TRANSFORM TargetToRobot, TargetToImage, ImageToRobot or POINT)");
    std::optional<Vec3> robotTarget;
    if (transformPlan) {
        const auto t = decodeTransform(m);
        if (!t.ok()) return refuse(kStatusInvalid, "malformed", t.error().message());
        if (const double e = rotationError(*t); e > 1e-3)
            return refuse(kStatusInvalid, "malformed",
                          what + ": the rotation is not rigid (deviation " + formatDecimal(e, 3) + ")");
        if (m.header.device == "TargetToRobot")
            robotTarget = Vec3(t->translationM[0], t->translationM[1], t->translationM[2]);
    } else if (const auto p = decodePoints(m); !p.ok()) {
        return refuse(kStatusInvalid, "malformed", p.error().message());
    }
    if (s.step != ProcedureStep::SetTargetAndEntry)
        return refuse(kStatusAccessDenied, "wrong-step",
                      what + " refused: the procedure is in step " + toString(s.step) +
                          "; a plan is taken only in step " + toString(ProcedureStep::SetTargetAndEntry));
    if (workspace && robotTarget) {
        planning::Plan plan; // the entry point is where the slave's RCM sits: the robot's origin
        plan.targetRobot = *robotTarget;
        const planning::PlanCheck check = planning::checkPlan(plan, workspace->slave, workspace->procedure);
        if (!check.ok())
            return refuse(kStatusConfigError, "out-of-workspace", what + " refused: " + planning::describe(check));
    }
    return {true, {kStatusOk, 0, "awaiting-confirm", what + " received: shown for the clinician to confirm"}};
}

} // namespace ns::igtl
