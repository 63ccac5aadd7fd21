#pragma once
// The phantom's shape as the slave view draws it: layers stacked below the entry point (skin on
// top, then gelatin) and the ellipsoidal target. Taken from the simulator's PhantomParams (read
// from the configuration's "phantom" section); the mechanics there are not drawn. Metres.
#include "core/kinematics/rotations.hpp"
#include "hardware/sim/tissue_model.hpp"

#include <string>
#include <vector>

namespace ns::ui {

struct PhantomLayerGeometry {
    std::string name;
    double thickness = 0; ///< m
};

struct PhantomGeometry {
    Vec3 entryPoint = Vec3::Zero();           ///< m, the phantom surface point under the RCM
    std::vector<PhantomLayerGeometry> layers; ///< from the surface down
    bool hasTarget = true;
    std::string targetName = "target";
    Vec3 targetCentre{0.0, 0.0, -0.040};       ///< m, base frame
    Vec3 targetSemiAxes{0.011, 0.007, 0.0045}; ///< m, along x, y, z
    double halfWidth = 0.085;                  ///< m, drawn lateral half size of the block

    static PhantomGeometry fromParams(const sim::PhantomParams& params);
    /// The defaults of design/TISSUE_MODEL.md (1.5 mm skin, 60 mm gelatin, 22 x 14 x 9 mm almond).
    static PhantomGeometry defaults() { return fromParams(sim::PhantomParams::defaults()); }

    double totalThickness() const;
    /// z of the phantom's bottom face (m).
    double bottom() const { return entryPoint.z() - totalThickness(); }
};

} // namespace ns::ui
