#pragma once
// Elementary rotations, the x-y-z Euler convention of the paper's eq. (1), and angle helpers.
// All angles in radians.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace ns {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

constexpr double kPi = std::numbers::pi;
constexpr double deg2rad(double deg) { return deg * kPi / 180.0; }
constexpr double rad2deg(double rad) { return rad * 180.0 / kPi; }

inline Mat3 rotX(double a)
{
    const double c = std::cos(a), s = std::sin(a);
    Mat3 r;
    r << 1, 0, 0, 0, c, -s, 0, s, c;
    return r;
}
inline Mat3 rotY(double a)
{
    const double c = std::cos(a), s = std::sin(a);
    Mat3 r;
    r << c, 0, s, 0, 1, 0, -s, 0, c;
    return r;
}
inline Mat3 rotZ(double a)
{
    const double c = std::cos(a), s = std::sin(a);
    Mat3 r;
    r << c, -s, 0, s, c, 0, 0, 0, 1;
    return r;
}

/// R = Rot(X, mu1) Rot(Y, mu2) Rot(Z, mu3) (moving axes), the paper's eq. (1).
inline Mat3 eulerXyz(const Vec3& mu) { return rotX(mu[0]) * rotY(mu[1]) * rotZ(mu[2]); }

/// Inverse of eulerXyz with mu2 in [-pi/2, pi/2]; near gimbal lock (|cos mu2| < 1e-12) mu3 = 0.
inline Vec3 eulerXyzFromMatrix(const Mat3& r)
{
    const double s2 = std::clamp(r(0, 2), -1.0, 1.0);
    const double mu2 = std::asin(s2);
    if (std::abs(std::cos(mu2)) < 1e-12) {
        return {std::atan2(r(2, 1), r(1, 1)), mu2, 0.0};
    }
    return {std::atan2(-r(1, 2), r(2, 2)), mu2, std::atan2(-r(0, 1), r(0, 0))};
}

/// E(mu): angular velocity (base frame) = E(mu) * d(mu)/dt for the x-y-z moving-axis convention.
inline Mat3 eulerXyzRateMatrix(const Vec3& mu)
{
    Mat3 e;
    const Mat3 r1 = rotX(mu[0]);
    const Mat3 r12 = r1 * rotY(mu[1]);
    e.col(0) = Vec3::UnitX();
    e.col(1) = r1 * Vec3::UnitY();
    e.col(2) = r12 * Vec3::UnitZ();
    return e;
}

/// Tilt of the axis R z from z: acos(cos mu1 cos mu2).
inline double tiltOf(const Vec3& mu) { return std::acos(std::clamp(std::cos(mu[0]) * std::cos(mu[1]), -1.0, 1.0)); }

/// Wrap to [-pi, pi).
inline double wrapAngle(double a)
{
    a = std::fmod(a + kPi, 2.0 * kPi);
    if (a < 0) a += 2.0 * kPi;
    return a - kPi;
}

} // namespace ns
