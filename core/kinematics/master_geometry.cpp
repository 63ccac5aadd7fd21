#include "core/kinematics/master_geometry.hpp"

#include "core/config/config_error.hpp"
#include "core/kinematics/rotations.hpp"

#include <cmath>
#include <sstream>
#include <string>

namespace ns {
namespace {

using master_limits::kGammaLimitDeg;
using master_limits::kOffsetLimitDeg;
// Home must not only be reachable but regular: |sin psi2| at home at least this (about 1 deg away
// from the chain's stretched/folded configuration), otherwise the FK starts at a singularity.
constexpr double kHomeMinSinPsi2 = 0.0174524064372835; // sin(1 deg)

std::string fmt(double v)
{
    std::ostringstream os;
    os.precision(6);
    os << v;
    return os.str();
}

std::string chainPath(const std::string& path, std::size_t i)
{
    return path + ".chains[" + std::to_string(i) + "]";
}

void requireOpenInterval(double value, const std::string& field, double lo, double hi, const char* unitName)
{
    if (!std::isfinite(value) || !(value > lo && value < hi)) {
        throw ConfigError(field, "value " + fmt(rad2deg(value)) + " out of range (" + fmt(rad2deg(lo)) + ", " +
                                     fmt(rad2deg(hi)) + ") " + unitName + ", bounds excluded");
    }
}

void requireClosedInterval(double value, const std::string& field, double lo, double hi, double scale,
                           const char* unitName)
{
    if (!std::isfinite(value) || value < lo || value > hi) {
        throw ConfigError(field, "value " + fmt(value * scale) + " out of range [" + fmt(lo * scale) + ", " +
                                     fmt(hi * scale) + "] " + unitName);
    }
}

void requireSign(int value, const std::string& field)
{
    if (value != 1 && value != -1) throw ConfigError(field, "value " + std::to_string(value) + " must be +1 or -1");
}

} // namespace

MasterGeometry MasterGeometry::defaults()
{
    MasterGeometry g;
    constexpr int kElbow[4] = {1, -1, 1, -1};
    for (int m = 0; m < 4; ++m) {
        MasterChainGeometry& c = g.chains[static_cast<std::size_t>(m)];
        c.alpha01 = deg2rad(60);
        c.alpha12 = deg2rad(90);
        c.alpha23 = deg2rad(80);
        c.alpha34 = deg2rad(25);
        c.gamma01 = deg2rad(90.0 * m);
        c.gamma34 = deg2rad(std::fmod(90.0 * m + 180.0, 360.0)); // gamma01 + 180 deg, as the shipped config
        c.elbow = kElbow[m];
        c.encoderOffset = 0;
        c.encoderDirection = 1;
    }
    g.workspaceTiltLimit = deg2rad(50);
    g.workspaceRollLimit = deg2rad(60);
    g.handleStroke = 0.130;
    return g;
}

void MasterGeometry::validate(const std::string& path) const
{
    requireClosedInterval(workspaceTiltLimit, path + ".workspace_tilt_deg", 0, deg2rad(90), rad2deg(1.0), "deg");
    requireClosedInterval(workspaceRollLimit, path + ".workspace_roll_deg", 0, kPi, rad2deg(1.0), "deg");
    requireClosedInterval(handleStroke, path + ".handle_stroke_mm", 0, 1.0, 1e3, "mm");
    for (std::size_t i = 0; i < 4; ++i) {
        const MasterChainGeometry& c = chains[i];
        const std::string p = chainPath(path, i);
        requireOpenInterval(c.alpha01, p + ".alpha01_deg", 0, kPi, "deg");
        requireOpenInterval(c.alpha12, p + ".alpha12_deg", 0, kPi, "deg");
        requireOpenInterval(c.alpha23, p + ".alpha23_deg", 0, kPi, "deg");
        requireOpenInterval(c.alpha34, p + ".alpha34_deg", 0, kPi, "deg");
        requireClosedInterval(c.gamma01, p + ".gamma01_deg", -deg2rad(kGammaLimitDeg), deg2rad(kGammaLimitDeg),
                              rad2deg(1.0), "deg");
        requireClosedInterval(c.gamma34, p + ".gamma34_deg", -deg2rad(kGammaLimitDeg), deg2rad(kGammaLimitDeg),
                              rad2deg(1.0), "deg");
        requireSign(c.elbow, p + ".elbow");
        requireClosedInterval(c.encoderOffset, p + ".encoder_offset_deg", -deg2rad(kOffsetLimitDeg),
                              deg2rad(kOffsetLimitDeg), rad2deg(1.0), "deg");
        requireSign(c.encoderDirection, p + ".encoder_direction");

        // Home pose R = I: S_3 = Rz(gamma34) Rx(alpha34) z seen from the chain's base frame
        // R0b = Rz(gamma01) Rx(alpha01); the chain closes iff |C| <= s12 * rho (KINEMATICS.md).
        const Vec3 s3 = rotZ(c.gamma34) * rotX(c.alpha34) * Vec3::UnitZ();
        const Vec3 r = (rotZ(c.gamma01) * rotX(c.alpha01)).transpose() * s3;
        const double s12 = std::sin(c.alpha12), c12 = std::cos(c.alpha12), c23 = std::cos(c.alpha23);
        const double s23 = std::sin(c.alpha23);
        const double rho = std::hypot(r.x(), r.y());
        const double bigC = c23 - c12 * r.z();
        if (std::abs(bigC) > s12 * rho) {
            throw ConfigError(p + ".alpha23_deg", "home pose unreachable on this chain (|C| > s12*rho: |C| = " +
                                                      fmt(std::abs(bigC)) + ", s12*rho = " + fmt(s12 * rho) +
                                                      "); the twist angles alpha01/alpha12/alpha23/alpha34 of "
                                                      "this chain cannot close the loop at R = I");
        }
        // sin psi2 at home on either branch: (s12 * rho * cos(delta)) / (s12 * s23).
        const double sinPsi2 = std::sqrt(std::max(0.0, s12 * s12 * rho * rho - bigC * bigC)) / (s12 * s23);
        if (sinPsi2 < kHomeMinSinPsi2) {
            throw ConfigError(p + ".alpha23_deg",
                              "home pose is (within 1 deg of) a singularity of this chain (|sin psi2| = " +
                                  fmt(sinPsi2) + "): the chain is stretched or folded at R = I");
        }
    }
}

double MasterGeometry::jointFromEncoder(int chain, double encoderAngle) const
{
    const MasterChainGeometry& c = chains[static_cast<std::size_t>(chain)];
    return wrapAngle(c.encoderDirection * encoderAngle + c.encoderOffset);
}

double MasterGeometry::encoderFromJoint(int chain, double jointAngle) const
{
    const MasterChainGeometry& c = chains[static_cast<std::size_t>(chain)];
    // encoderDirection is +1 or -1, its own inverse.
    return wrapAngle(c.encoderDirection * (jointAngle - c.encoderOffset));
}

} // namespace ns
