#include "app/scenario/scenario.hpp"

#include "app/scenario/paper_scenarios.hpp"
#include "core/config/config_error.hpp"
#include "core/text/number_text.hpp"

#include <charconv>
#include <cmath>

namespace ns::scenario {
namespace {

/// Error{NAME, "VALUE UNIT is out of range [LO, HI]"} unless lo <= value <= hi (shown in `scale` units).
Status checkRange(const char* name, double value, double lo, double hi, double scale, const char* unit)
{
    if (value >= lo && value <= hi) return {};
    return Error{name, formatDecimal(value * scale) + " " + unit + " is out of range [" + formatDecimal(lo * scale) +
                           ", " + formatDecimal(hi * scale) + "]"};
}

/// m, the almond's centre: phantom.target.centre_mm (a section reader: ConfigError naming the field).
Vec3 configuredTarget(const Json& config)
{
    const JsonReader target = JsonReader(config, "").object("phantom").object("target");
    const Json& c = target.array("centre_mm", 3);
    Vec3 v = Vec3::Zero();
    for (int i = 0; i < 3; ++i) {
        const Json& x = c.at(static_cast<std::size_t>(i));
        if (!x.is_number() || !std::isfinite(x.get<double>()))
            throw ConfigError(target.fieldPath("centre_mm") + "[" + std::to_string(i) + "]",
                              "expected a finite number (mm)");
        v[i] = x.get<double>() * 1e-3;
    }
    return v;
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

Result<Configured> Scenario::configure(const ScenarioOptions& options, Json& config)
{
    for (const Status& s : {checkRange("handle-speed", options.handleSpeed, 0.5e-3, 40e-3, 1e3, "mm/s"),
                            checkRange("hand-rate", options.handRate, 0, 1000, 1, "Hz"),
                            checkRange("depth", options.insertDepth, 5e-3, 75e-3, 1e3, "mm"),
                            checkRange("hold", options.holdTime, 0, 60, 1, "s")})
        if (!s) return s.error();
    Result<Vec3> target = configResult([&] { return configuredTarget(config); });
    if (!target) return target.error();
    options_ = options;
    target_ = *target;
    return Configured{};
}

Status placeTarget(Json& config, const std::array<double, 3>& centreMm)
{
    Json* at = &config;
    std::string field = "the configuration";
    for (const char* key : {"phantom", "target", "centre_mm"}) {
        if (!at->is_object() && !at->is_null()) return Error{field, "expected an object"};
        field = at == &config ? std::string(key) : field + "." + key;
        at = &(*at)[key];
    }
    *at = centreMm;
    return {};
}

const std::vector<std::string>& paperScenarioNames()
{
    static const std::vector<std::string> names{"insertion", "rcm-steering", "target-tracking", "image-guided"};
    return names;
}

Result<std::unique_ptr<Scenario>> makeScenario(std::string_view name)
{
    std::unique_ptr<Scenario> made;
    if (name == "insertion") made = std::make_unique<Insertion>();
    if (name == "rcm-steering") made = std::make_unique<RcmSteering>();
    if (name == "target-tracking") made = std::make_unique<TargetTracking>();
    if (name == "image-guided") made = std::make_unique<ImageGuided>();
    if (made) return made;
    return Error{"", "unknown scenario '" + std::string(name) +
                         "' (insertion, rcm-steering, target-tracking, image-guided)"};
}

} // namespace ns::scenario
