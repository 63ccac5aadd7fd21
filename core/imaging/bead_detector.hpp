#pragma once
// Radio-opaque fiducial beads found in a volume: voxels at or above a threshold, grouped into
// 26-connected components, each component's centroid weighted by (value - threshold + 1).
#include "core/imaging/volume.hpp"

#include <vector>

namespace ns::imaging {

struct BeadDetectorOptions {
    std::int16_t threshold = 1500; ///< voxel value (HU for CT) at and above which a voxel is bead
    int minVoxels = 4;             ///< smaller components are noise
    int maxVoxels = 200000;        ///< larger components are not beads (bone, metal)
};

struct DetectedBead {
    Eigen::Vector3d centroidIjk = Eigen::Vector3d::Zero();
    Eigen::Vector3d centroidLps = Eigen::Vector3d::Zero(); ///< m
    int voxels = 0;
    std::int16_t peak = 0;
};

/// The beads of `volume`, ordered by their first voxel in memory order (k, then j, then i).
std::vector<DetectedBead> detectBeads(const Volume& volume, const BeadDetectorOptions& options = {});

} // namespace ns::imaging
