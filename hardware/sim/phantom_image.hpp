#pragma once
// A synthetic CT of the simulated phantom (issue 12): air around a block of skin over gelatin with
// the almond, the radio-opaque fiducial beads and the contrast-filled vessel, seeded Gaussian
// noise, placed in an image (scanner, LPS) frame that is not the robot's. Voxels are classified
// by supersampling (partial volume at the boundaries), so bead centroids are sub-voxel accurate.
#include "core/imaging/registration.hpp"
#include "core/imaging/volume.hpp"
#include "hardware/sim/tissue_model.hpp"

#include <cstdint>

namespace ns::sim {

/// Hounsfield values of the phantom's materials.
struct PhantomHu {
    double air = -1000;
    double skin = 40;    ///< the outermost layer when it is named "skin"
    double gelatin = 30; ///< every other layer
    double almond = 70;  ///< the target
    double vessel = 250; ///< with contrast
    double bead = 2500;  ///< radio-opaque fiducials
};

struct PhantomImageOptions {
    double pixelSize = 0.5e-3;   ///< m, in-plane (i, j)
    double sliceSpacing = 1e-3;  ///< m, along k
    double margin = 8e-3;        ///< m of air around the block, on every side
    double noiseHu = 12;         ///< RMS Gaussian noise added to every voxel
    std::uint64_t seed = 0x5eed; ///< of the noise
    int supersample = 3;         ///< sub-samples per voxel edge at material boundaries
    PhantomHu hu{};
};

/// The fixed image frame of the phantom's CT (the "patient on the scanner table"): robot (the
/// slave's base frame, z out of the body) to LPS. The robot's x is the patient's left, its y the
/// patient's superior, its z anterior (out of the supine patient's front), then turned 10 deg
/// about LPS z and 6 deg about LPS x, and the robot's origin placed at LPS (35, -120, -410) mm.
imaging::RigidTransform phantomRobotToImage();

/// The CT of `phantom` (m, robot frame) in the image frame of phantomRobotToImage(): the voxel
/// grid follows the phantom block (i along the robot's x, j along y, k along z, bottom slice
/// first), so its direction cosines in LPS are the rotation of that transform and its origin the
/// block's corner (less the margin) in LPS. Modality "CT".
imaging::Volume makePhantomCt(const PhantomParams& phantom, const PhantomImageOptions& options = {});

} // namespace ns::sim
