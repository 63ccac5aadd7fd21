#pragma once
// What the plan needs from the image (issue 12): the contrast-filled vessel (the critical
// structure, as a capsule) and the target (the almond's centroid), found in a CT by a threshold
// band and 26-connected components. LPS metres out.
#include "core/control/control_cycle.hpp"
#include "core/imaging/registration.hpp"
#include "core/imaging/volume.hpp"
#include "core/planning/segment_geometry.hpp"
#include "core/text/result.hpp"

#include <optional>

namespace ns::planning {

/// The vessel: voxels within [lower, upper] (contrast above the tissue, below bone and the beads).
struct VesselSearch {
    std::int16_t lower = 140;  ///< HU; the phantom: gelatin 30, contrast 250 (the midpoint)
    std::int16_t upper = 1000; ///< HU; the beads are 2500
    int minVoxels = 30;        ///< smaller components are noise or a bead's partial-volume shell
    double minElongation = 4;  ///< sqrt(first / second principal variance): a tube, not a blob
};

struct FoundVessel {
    Capsule capsule; ///< LPS, m: the principal axis' end points and the radius
    int voxels = 0;
    double elongation = 0;
};

/// The largest elongated component in the band, its principal-axis line fit: the axis through the
/// centroid along the first principal direction, the radius from the cross-section area of the
/// middle 60 % of its length, the end points the farthest voxels along the axis less the radius
/// (the capsule's round ends). Refused (naming the band) when no component qualifies.
Result<FoundVessel> segmentVessel(const imaging::Volume& volume, const VesselSearch& search = {});

/// The target: the 3x3x3 mean within [lower, upper] and no voxel of the 3x3x3 neighbourhood above
/// `upper` (the partial-volume rims of the vessel and the beads are not the target).
struct TargetSearch {
    std::int16_t lower = 50;  ///< HU; the phantom: gelatin 30, almond 70 (the midpoint)
    std::int16_t upper = 160; ///< HU
    int minVoxels = 50;
    std::optional<Eigen::Vector3d> seedIjk; ///< a pick: the component there (or nearest); else nearest the image centre
};

struct FoundTarget {
    Eigen::Vector3d centroidLps = Eigen::Vector3d::Zero(); ///< m
    Eigen::Vector3d centroidIjk = Eigen::Vector3d::Zero();
    int voxels = 0;
};

/// The component of the band at the seed (else the one whose centroid is nearest the seed or, with
/// no seed, the image centre) and its centroid. Refused when no component has minVoxels.
Result<FoundTarget> findTarget(const imaging::Volume& volume, const TargetSearch& search = {});

/// The critical structure as the plan check takes it: a capsule found in the image (LPS, m) in the
/// robot's base frame through the registration (a rigid map: the radius kept), named `name`.
Capsule capsuleInRobot(const Capsule& lps, const imaging::RigidTransform& imageToRobot, std::string name);
/// The same structure for the loop's breach monitor (ControlCycle measures the shaft from the RCM:
/// the base frame moved to the entry point, where the RCM sits): the SetStructure command. One
/// frame change for `scenario image-guided` and the console's Images window.
OperatorCommand loopStructureCommand(const Capsule& robot, const Vec3& entryRobot);

} // namespace ns::planning
