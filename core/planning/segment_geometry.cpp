#include "core/planning/segment_geometry.hpp"

#include <algorithm>

namespace ns::planning {

SegmentClosest closestBetweenSegments(const Vec3& a0, const Vec3& a1, const Vec3& b0, const Vec3& b1)
{
    // Minimise |a0 + s d1 - b0 - t d2| over s, t in [0, 1].
    constexpr double kTiny = 1e-18;
    const Vec3 d1 = a1 - a0, d2 = b1 - b0, r = a0 - b0;
    const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
    double s = 0, t = 0;
    if (a <= kTiny && e > kTiny) {
        t = std::clamp(f / e, 0.0, 1.0);
    } else if (a > kTiny) {
        const double c = d1.dot(r);
        if (e <= kTiny) {
            s = std::clamp(-c / a, 0.0, 1.0);
        } else {
            const double b = d1.dot(d2), denom = a * e - b * b;
            s = denom > kTiny ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
            t = (b * s + f) / e;
            if (t < 0) {
                t = 0;
                s = std::clamp(-c / a, 0.0, 1.0);
            } else if (t > 1) {
                t = 1;
                s = std::clamp((b - c) / a, 0.0, 1.0);
            }
        }
    }
    SegmentClosest out;
    out.s = s;
    out.t = t;
    out.onA = a0 + s * d1;
    out.onB = b0 + t * d2;
    out.distance = (out.onA - out.onB).norm();
    return out;
}

double segmentDistance(const Vec3& a0, const Vec3& a1, const Vec3& b0, const Vec3& b1)
{
    return closestBetweenSegments(a0, a1, b0, b1).distance;
}

double distanceToSegment(const Vec3& p, const Vec3& a, const Vec3& b)
{
    const Vec3 ab = b - a;
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    return (p - (a + t * ab)).norm();
}

double distanceToWall(const Vec3& p, const Capsule& c)
{
    return distanceToSegment(p, c.from, c.to) - c.radius;
}

} // namespace ns::planning
