#include "core/kinematics/slave_geometry.hpp"

#include "core/config/config_error.hpp"
#include "core/kinematics/slave_kinematics.hpp"

#include <cmath>
#include <sstream>

namespace ns {
namespace {

std::string mm(double metres)
{
    std::ostringstream os;
    os << metres * 1e3 << " mm";
    return os.str();
}

std::string deg(double rad)
{
    std::ostringstream os;
    os << rad2deg(rad) << " deg";
    return os.str();
}

// Joint angles on a plate: (mu, 180 - mu, 180 + mu, -mu), the pattern of the paper's Fig. 6(b).
std::array<Vec3, 4> jointsOnCircle(double radius, double offset)
{
    const std::array<double, 4> angles = {offset, kPi - offset, kPi + offset, -offset};
    std::array<Vec3, 4> joints{};
    for (std::size_t i = 0; i < 4; ++i) {
        joints[i] = Vec3(radius * std::cos(angles[i]), radius * std::sin(angles[i]), 0.0);
    }
    return joints;
}

// Above this condition number (scaled Jacobian) at the nominal home pose a design is refused:
// the default has about 3.5 there, a roll-singular design (mu_b = mu_t) is unbounded.
constexpr double kMaxHomeCondition = 100.0;
// Offsets closer than this make the roll direction (nearly) singular.
constexpr double kMinOffsetDifference = deg2rad(0.5);

} // namespace

SlaveGeometry SlaveGeometry::defaults()
{
    SlaveGeometry g;
    g.baseRadius = 0.060;
    g.topRadius = 0.040;
    g.baseOffset = deg2rad(30);
    g.topOffset = deg2rad(60);
    g.tiltLimit = deg2rad(25);
    g.rollLimit = deg2rad(30);
    g.plateDistanceMin = 0.070;
    g.plateDistanceMax = 0.090;
    g.plateDistanceNominal = 0.080;
    g.legMin = 0.040;
    g.legMax = 0.130;
    g.needleStroke = 0.080;
    g.needleLength = 0.080;
    g.finalize();
    return g;
}

void SlaveGeometry::finalize()
{
    baseJoints = jointsOnCircle(baseRadius, baseOffset);
    topJoints = jointsOnCircle(topRadius, topOffset);
}

void SlaveGeometry::validate(const std::string& path) const
{
    const auto fail = [&](const char* key, const std::string& reason) {
        throw ConfigError(path.empty() ? std::string(key) : path + "." + key, reason);
    };
    const auto finitePositive = [&](const char* key, double v, double maxValue, const std::string& shown) {
        if (!std::isfinite(v)) fail(key, "is not finite, expected a finite number");
        if (v <= 0 || v > maxValue) fail(key, "value " + shown + " must be positive and at most " + mm(maxValue));
    };
    finitePositive("base_radius_mm", baseRadius, 1.0, mm(baseRadius));
    finitePositive("top_radius_mm", topRadius, 1.0, mm(topRadius));
    for (auto [key, v] : {std::pair{"base_offset_deg", baseOffset}, std::pair{"top_offset_deg", topOffset}}) {
        if (!std::isfinite(v)) fail(key, "is not finite, expected a finite number");
        if (v <= 0 || v >= kPi / 2) {
            fail(key, "value " + deg(v) + " must lie strictly between 0 and 90 deg (joints of a plate would coincide)");
        }
    }
    if (std::abs(baseOffset - topOffset) < kMinOffsetDifference) {
        fail("top_offset_deg", "value " + deg(topOffset) + " equals base_offset_deg (" + deg(baseOffset) +
                                   ") within 0.5 deg: roll about the needle axis is singular; choose offsets that "
                                   "differ (default 30 and 60 deg)");
    }
    if (!std::isfinite(tiltLimit) || tiltLimit <= 0 || tiltLimit > deg2rad(80)) {
        fail("tilt_limit_deg", "value " + deg(tiltLimit) + " out of range (0, 80] deg");
    }
    if (!std::isfinite(rollLimit) || rollLimit <= 0 || rollLimit > deg2rad(90)) {
        fail("roll_limit_deg", "value " + deg(rollLimit) + " out of range (0, 90] deg");
    }
    finitePositive("plate_distance_min_mm", plateDistanceMin, 1.0, mm(plateDistanceMin));
    finitePositive("plate_distance_max_mm", plateDistanceMax, 1.0, mm(plateDistanceMax));
    finitePositive("plate_distance_nominal_mm", plateDistanceNominal, 1.0, mm(plateDistanceNominal));
    if (!(plateDistanceMin < plateDistanceNominal)) {
        fail("plate_distance_nominal_mm", "value " + mm(plateDistanceNominal) +
                                              " must be greater than plate_distance_min_mm (" + mm(plateDistanceMin) +
                                              ")");
    }
    if (!(plateDistanceNominal < plateDistanceMax)) {
        fail("plate_distance_max_mm", "value " + mm(plateDistanceMax) +
                                          " must be greater than plate_distance_nominal_mm (" +
                                          mm(plateDistanceNominal) + ")");
    }
    finitePositive("leg_min_mm", legMin, 1.0, mm(legMin));
    finitePositive("leg_max_mm", legMax, 1.0, mm(legMax));
    if (!(legMin < legMax)) {
        fail("leg_max_mm", "value " + mm(legMax) + " must be greater than leg_min_mm (" + mm(legMin) + ")");
    }
    finitePositive("needle_stroke_mm", needleStroke, 1.0, mm(needleStroke));
    finitePositive("needle_length_mm", needleLength, 1.0, mm(needleLength));

    // The derived joints may be stale if a caller edited radii without finalize(): check a copy.
    SlaveGeometry g = *this;
    g.finalize();
    SlavePose home;
    home.d = plateDistanceNominal;
    Vec4 legs;
    for (int i = 0; i < 4; ++i) {
        legs[i] = (topJointWorld(g, home, i) - g.baseJoints[static_cast<std::size_t>(i)]).norm();
    }
    for (int i = 0; i < 4; ++i) {
        if (legs[i] < legMin) {
            fail("leg_min_mm", "value " + mm(legMin) + " is longer than leg " + std::to_string(i + 1) +
                                   " at the nominal home pose (" + mm(legs[i]) + "): home is unreachable");
        }
        if (legs[i] > legMax) {
            fail("leg_max_mm", "value " + mm(legMax) + " is shorter than leg " + std::to_string(i + 1) +
                                   " at the nominal home pose (" + mm(legs[i]) + "): home is unreachable");
        }
    }
    const double cond = slaveConditionNumber(g, slaveJacobian(g, home));
    if (!(cond <= kMaxHomeCondition)) {
        std::ostringstream os;
        os << "with base_offset_deg " << deg(baseOffset) << " and these radii the Jacobian at the nominal home pose "
           << "has condition number " << cond << " (limit " << kMaxHomeCondition
           << "): the design is (nearly) singular";
        fail("top_offset_deg", os.str());
    }
}

} // namespace ns
