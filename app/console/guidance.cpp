#include "app/console/guidance.hpp"

#include "core/control/teleoperation.hpp"
#include "core/procedure/procedure.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <array>
#include <charconv>
#include <cmath>

namespace ns::app {

namespace {

/// exp(f log r): the teleoperation's scaled rotation (core/control/teleoperation.cpp).
Mat3 scaled(const Mat3& r, double f)
{
    const Eigen::AngleAxisd aa(r);
    if (!(aa.angle() > 1e-15)) return Mat3::Identity();
    return Eigen::AngleAxisd(aa.angle() * f, aa.axis()).toRotationMatrix();
}

Vec3 needleAxis(const Mat3& slaveRotation)
{
    return -(slaveRotation * Vec3::UnitZ()); // into the body
}

/// The modelled slave rotation for a master orientation (see the header).
struct TeleopModel {
    Mat3 offset; ///< C = image(R_s) R_m^T
    double scale;
    Mat3 slaveOf(const Vec3& masterMu) const { return scaled(eulerXyz(masterMu) * offset, 1.0 / scale); }
};

/// Components of the needle axis across the target direction: zero when aligned.
Eigen::Vector2d across(const Vec3& axis, const Vec3& u1, const Vec3& u2)
{
    return {u1.dot(axis), u2.dot(axis)};
}

/// Newton on the two master tilt angles; false if it does not converge onto the target's side.
bool solveTilt(const TeleopModel& model, const Vec3& masterMu, const Vec3& targetDir, Eigen::Vector2d& d)
{
    const Vec3 u1 = targetDir.unitOrthogonal();
    const Vec3 u2 = targetDir.cross(u1);
    const auto residual = [&](const Eigen::Vector2d& x) {
        return across(needleAxis(model.slaveOf(masterMu + Vec3(x[0], x[1], 0))), u1, u2);
    };
    d.setZero();
    constexpr double h = 1e-7;
    for (int it = 0; it < 30; ++it) {
        const Eigen::Vector2d r = residual(d);
        if (r.norm() < 1e-12) break;
        Eigen::Matrix2d j;
        j.col(0) = (residual(d + Eigen::Vector2d(h, 0)) - r) / h;
        j.col(1) = (residual(d + Eigen::Vector2d(0, h)) - r) / h;
        if (!(std::abs(j.determinant()) > 1e-12)) return false;
        Eigen::Vector2d step = -j.inverse() * r;
        if (step.norm() > 0.3) step *= 0.3 / step.norm(); // keep Newton on the near solution
        d += step;
    }
    const Vec3 axis = needleAxis(model.slaveOf(masterMu + Vec3(d[0], d[1], 0)));
    return d.allFinite() && residual(d).norm() < 1e-9 && axis.dot(targetDir) > 0;
}

/// Locale-independent fixed-point text with one decimal (the console may run in any locale).
std::string fixed1(double v)
{
    std::array<char, 32> buf{};
    const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::fixed, 1);
    return std::string(buf.data(), r.ptr);
}

std::string degrees(double rad)
{
    return fixed1(rad2deg(rad)) + "\u00b0";
}

} // namespace

ui::GuidanceParams guidanceParamsFrom(const ControlCycleConfig& config)
{
    ui::GuidanceParams p;
    p.orientationScale = config.control.teleop.orientationScale;
    p.alignmentTolerance = config.control.procedure.steps.alignmentTolerance;
    p.tiltLimit = config.slave.tiltLimit;
    return p;
}

ui::Guidance computeGuidance(const ui::GuidanceInput& in, const ui::GuidanceParams& params)
{
    ui::Guidance g;
    g.tolerance = params.alignmentTolerance;
    const Mat3 rs = eulerXyz(in.slaveMu);
    SlavePose pose;
    pose.mu = in.slaveMu;
    const ProcedureMeasurements m = measureProcedure(pose, in.depth, in.target);
    const Vec3 axis = needleAxis(rs);
    g.targetDistance = in.target.norm();
    g.alignmentError = m.alignmentError;
    g.axialDistance = axis.dot(in.target);
    g.depthToTarget = m.depthToTarget;
    const Vec3 lateral = in.target - g.axialDistance * axis;
    g.lateralOffset = lateral.norm();
    g.offsetNeedle = rs.transpose() * lateral;
    g.offsetNeedle.z() = 0;
    g.toleranceRadius = g.targetDistance * std::sin(g.tolerance);
    g.aligned = g.alignmentError < g.tolerance;
    g.valid = g.targetDistance > 1e-6 && std::isfinite(g.alignmentError);
    if (!g.valid) return g;

    SlaveGeometry geometry = SlaveGeometry::defaults(); // the image does not depend on the geometry
    TeleopConfig tc;
    tc.orientationScale = params.orientationScale;
    const Teleoperation teleop(tc, geometry, 1e-3);
    const TeleopModel model{teleop.masterImageOf(rs) * eulerXyz(in.masterMu).transpose(), params.orientationScale};
    Eigen::Vector2d d;
    g.solved = solveTilt(model, in.masterMu, in.target / g.targetDistance, d);
    if (!g.solved) return g;
    g.masterTiltX = d[0];
    g.masterTiltY = d[1];
    g.right = d[1];
    g.forward = -d[0];
    const Mat3 aligned = model.slaveOf(in.masterMu + Vec3(d[0], d[1], 0));
    g.reachable = std::acos(std::clamp(aligned(2, 2), -1.0, 1.0)) <= params.tiltLimit;
    const double n = std::hypot(g.right, g.forward);
    if (n > 1e-12) {
        g.dirRight = g.right / n;
        g.dirForward = g.forward / n;
    }
    return g;
}

std::string guidanceLine(const ui::Guidance& g, const ui::GuidanceParams& params)
{
    if (!g.valid) return "No direction: the target is at the entry point";
    const std::string tail = "error " + degrees(g.alignmentError) + ", tolerance " + degrees(g.tolerance);
    if (g.aligned) return "Aligned: error " + degrees(g.alignmentError) + " (tolerance " + degrees(g.tolerance) + ")";
    if (!g.solved) return "No tilt brings the needle onto the target (" + tail + ")";
    struct Part {
        double amount;
        const char* word;
    };
    std::array<Part, 2> parts{Part{std::abs(g.right), g.right >= 0 ? "right" : "left"},
                              Part{std::abs(g.forward), g.forward >= 0 ? "forward" : "back"}};
    if (parts[1].amount > parts[0].amount) std::swap(parts[0], parts[1]);
    std::string line = "Tilt ";
    line += std::string(parts[0].word) + " " + degrees(parts[0].amount);
    if (parts[1].amount >= 0.5 * params.keyStep)
        line += std::string(" and ") + parts[1].word + " " + degrees(parts[1].amount);
    line += " (" + tail + ")";
    if (!g.reachable) line += ": beyond the slave's tilt limit " + degrees(params.tiltLimit);
    return line;
}

void fillGuidanceView(const ControlSnapshot& snap, ui::GuidanceViewState& view)
{
    const ControlSample& s = snap.sample;
    view.depth = s.needleDepth;
    ui::GuidanceInput in;
    in.slaveMu = Vec3(s.slaveMu[0], s.slaveMu[1], s.slaveMu[2]);
    in.masterMu = Vec3(s.masterMu[0], s.masterMu[1], s.masterMu[2]);
    in.depth = s.needleDepth;
    in.target = Vec3(snap.target[0], snap.target[1], snap.target[2]);
    view.guidance = snap.targetSet ? computeGuidance(in, view.params) : ui::Guidance{};

    const bool stopped = snap.state == SafetyState::Fault || snap.state == SafetyState::EmergencyStop;
    const std::string error = snap.targetSet && view.guidance.valid
                                  ? " (error " + degrees(view.guidance.alignmentError) + ", tolerance " +
                                        degrees(view.guidance.tolerance) + ")"
                                  : std::string();
    if (!snap.targetSet) {
        view.mode = ui::GuidanceMode::NoTarget;
        view.line = "No target set: set a target to get alignment guidance";
    } else if (stopped) {
        view.mode = ui::GuidanceMode::Stopped;
        view.line = "Stopped: guidance resumes once re-armed and engaged" + error;
    } else {
        switch (snap.teleopMode) {
        case TeleopMode::Align:
        case TeleopMode::Steer:
            view.mode = ui::GuidanceMode::Aligning;
            view.line = guidanceLine(view.guidance, view.params);
            break;
        case TeleopMode::Clutch:
            view.mode = ui::GuidanceMode::Clutch;
            view.line = "Clutch held: release the clutch to align" + error;
            break;
        case TeleopMode::Insert:
        case TeleopMode::Retract:
            view.mode = ui::GuidanceMode::Locked;
            view.line = "Orientation locked" + error;
            break;
        case TeleopMode::Disengaged:
            view.mode = ui::GuidanceMode::NotEngaged;
            view.line = "Engage to align" + error;
            break;
        }
    }
}

} // namespace ns::app
