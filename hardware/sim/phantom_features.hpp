#pragma once
// What the phantom holds for imaging (issue 12): its lateral size, 4-6 radio-opaque fiducial
// beads and one critical structure to avoid (a vessel-like tube) beside the target path. Read
// from the "phantom" section ("size_mm", "beads", "vessel"; all optional), SI inside.
#include "core/config/json_reader.hpp"
#include "core/kinematics/rotations.hpp"
#include "core/planning/segment_geometry.hpp"

#include <array>
#include <string>

namespace ns::sim {

struct PhantomParams;

constexpr int kMinPhantomBeads = 4;
constexpr int kMaxPhantomBeads = 6;
/// m, the least distance from a bead's surface, or the vessel's wall, to the target path.
constexpr double kPathClearance = 2e-3;

struct PhantomBead {
    Vec3 centre = Vec3::Zero(); ///< m, base frame
    double radius = 0;          ///< m
};

/// A straight tube (a capsule: the points within `radius` of the segment from..to).
struct PhantomVessel {
    std::string name;
    Vec3 from = Vec3::Zero(), to = Vec3::Zero(); ///< m, base frame, the axis' end points
    double radius = 0;                           ///< m
    planning::Capsule capsule() const { return {name, from, to, radius}; }
};

struct PhantomFeatures {
    /// m, the phantom block's lateral size along the base frame's x and y, centred on the entry
    /// point (the layers are slabs of this size below the surface).
    double sizeX = 0.100, sizeY = 0.100;
    std::array<PhantomBead, kMaxPhantomBeads> beads{};
    int beadCount = 0; ///< 0 (none) or kMinPhantomBeads..kMaxPhantomBeads
    bool hasVessel = false;
    PhantomVessel vessel{};

    /// The shipped beads and vessel (resources/config/*.json).
    static PhantomFeatures defaults();
    /// "size_mm": [x, y], "beads": [{"centre_mm": [x, y, z], "radius_mm": r}, ...],
    /// "vessel": {"name", "from_mm", "to_mm", "radius_mm"} of the "phantom" reader; absent keys
    /// keep the size default and give no beads / no vessel. Throws ConfigError naming the field.
    static PhantomFeatures fromJson(const JsonReader& phantom);
};

/// Point-to-segment and segment-to-segment distances (m): core/planning's, which the plan check uses too.
using planning::distanceToSegment;
using planning::segmentDistance;
/// The target path: from the entry point to the target's centre (entry straight down without a
/// target).
void targetPath(const PhantomParams& p, Vec3& from, Vec3& to);
/// p is inside the phantom block (laterally within size, between the surface and the bottom) by at
/// least `margin` (m).
bool insidePhantom(const PhantomParams& p, const Vec3& point, double margin);

/// Every bead and the vessel lie inside the phantom and off the target path by kPathClearance;
/// throws ConfigError naming the field ("<path>.beads[2].centre_mm", ...).
void validatePhantomFeatures(const PhantomParams& p, const std::string& path);

} // namespace ns::sim
