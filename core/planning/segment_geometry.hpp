#pragma once
// Points, segments and capsules (a tube with round ends: the points within a radius of a segment),
// the geometry of the plan's clearance check and of the phantom's vessel. Metres.
#include "core/kinematics/rotations.hpp"

#include <string>

namespace ns::planning {

/// The closest points of two segments a0..a1 and b0..b1: onA = a0 + s (a1 - a0), onB = b0 + t (b1 - b0).
struct SegmentClosest {
    double s = 0, t = 0; ///< in [0, 1]
    double distance = 0; ///< m, |onA - onB|
    Vec3 onA = Vec3::Zero(), onB = Vec3::Zero();
};
/// Least distance between the segments (Ericson, Real-Time Collision Detection, 5.1.9); a
/// degenerate segment (both ends equal) is a point.
SegmentClosest closestBetweenSegments(const Vec3& a0, const Vec3& a1, const Vec3& b0, const Vec3& b1);
/// Least distance (m) between the segments a0..a1 and b0..b1.
double segmentDistance(const Vec3& a0, const Vec3& a1, const Vec3& b0, const Vec3& b1);
/// Distance (m) from p to the segment a..b.
double distanceToSegment(const Vec3& p, const Vec3& a, const Vec3& b);

/// A critical structure as a capsule: the points within `radius` of the axis from..to.
struct Capsule {
    std::string name;
    Vec3 from = Vec3::Zero(), to = Vec3::Zero(); ///< m, the axis' end points
    double radius = 0;                           ///< m
};
/// Distance (m) from p to the capsule's wall: positive outside, negative inside.
double distanceToWall(const Vec3& p, const Capsule& c);

} // namespace ns::planning
