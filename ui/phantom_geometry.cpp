#include "ui/phantom_geometry.hpp"

namespace ns::ui {

PhantomGeometry PhantomGeometry::fromParams(const sim::PhantomParams& params)
{
    PhantomGeometry g;
    g.entryPoint = params.entryPoint;
    for (int i = 0; i < params.layerCount; ++i) {
        const auto& l = params.layers[static_cast<std::size_t>(i)];
        g.layers.push_back({l.name, l.thickness});
    }
    g.hasTarget = params.hasTarget;
    if (params.hasTarget) {
        g.targetName = params.target.name;
        g.targetCentre = params.target.centre;
        g.targetSemiAxes = params.target.semiAxes;
    }
    return g;
}

double PhantomGeometry::totalThickness() const
{
    double t = 0;
    for (const auto& l : layers)
        t += l.thickness;
    return t;
}

} // namespace ns::ui
