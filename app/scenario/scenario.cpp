#include "app/scenario/scenario.hpp"

#include "app/scenario/paper_scenarios.hpp"
#include "core/text/number_text.hpp"

#include <charconv>
#include <cmath>

namespace ns::scenario {
namespace {

/// ScenarioError "NAME: VALUE UNIT is out of range [LO, HI]" unless lo <= value <= hi (shown in `scale` units).
void checkRange(const char* name, double value, double lo, double hi, double scale, const char* unit)
{
    if (value >= lo && value <= hi) return;
    throw ScenarioError(std::string(name) + ": " + formatDecimal(value * scale) + " " + unit + " is out of range [" +
                        formatDecimal(lo * scale) + ", " + formatDecimal(hi * scale) + "]");
}

} // namespace

ScriptedHand::ScriptedHand(OperatorPort& port, const Teleoperation& teleop, double handle)
    : port_(port), teleop_(teleop), handle_(handle)
{
}

void ScriptedHand::press(OperatorAction a, std::uint8_t arg, std::array<double, 3> v)
{
    port_.send(operatorCommand(a, arg, v));
}

void ScriptedHand::send(const OperatorCommand& command)
{
    port_.send(command);
}

Vec3 ScriptedHand::aimPose(const Vec3& intoBody) const
{
    const Vec3 axis = -intoBody.normalized(); // the needle axis R z points out of the body
    Mat3 r = Mat3::Identity();
    const Vec3 k = Vec3::UnitZ().cross(axis);
    if (k.norm() > 1e-12) r = Eigen::AngleAxisd(std::asin(std::min(1.0, k.norm())), k.normalized()).toRotationMatrix();
    return eulerXyzFromMatrix(teleop_.masterImageOf(r));
}

void ScriptedHand::tiltSlave(double aboutY)
{
    setPose(eulerXyzFromMatrix(teleop_.masterImageOf(rotY(aboutY))), handle_);
}

void ScriptedHand::setPose(const Vec3& mu, double handle)
{
    mu_ = mu;
    handle_ = handle;
    port_.moveHand(mu_, handle_);
}

void Scenario::configure(const ScenarioOptions& options, Json& config)
{
    checkRange("handle-speed", options.handleSpeed, 0.5e-3, 40e-3, 1e3, "mm/s");
    checkRange("hand-rate", options.handRate, 0, 1000, 1, "Hz");
    checkRange("depth", options.insertDepth, 5e-3, 75e-3, 1e3, "mm");
    checkRange("hold", options.holdTime, 0, 60, 1, "s");
    options_ = options;
    const Json& c = config.at("phantom").at("target").at("centre_mm");
    target_ = Vec3(c.at(0).get<double>() * 1e-3, c.at(1).get<double>() * 1e-3, c.at(2).get<double>() * 1e-3);
}

const std::vector<std::string>& paperScenarioNames()
{
    static const std::vector<std::string> names{"insertion", "rcm-steering", "target-tracking", "image-guided"};
    return names;
}

std::unique_ptr<Scenario> makeScenario(std::string_view name)
{
    if (name == "insertion") return std::make_unique<Insertion>();
    if (name == "rcm-steering") return std::make_unique<RcmSteering>();
    if (name == "target-tracking") return std::make_unique<TargetTracking>();
    if (name == "image-guided") return std::make_unique<ImageGuided>();
    throw ScenarioError("unknown scenario '" + std::string(name) +
                        "' (insertion, rcm-steering, target-tracking, image-guided)");
}

} // namespace ns::scenario
