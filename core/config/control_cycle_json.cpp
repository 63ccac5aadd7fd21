// The control cycle's configuration read from the whole rig configuration (edge code): here, in
// needlesteer_config, so that the control target compiles no JSON code.
#include "core/config/json_reader.hpp"
#include "core/control/control_cycle.hpp"

namespace ns {

ControlCycleConfig controlCycleConfigFromJson(const Json& root)
{
    ControlCycleConfig c;
    const JsonReader r(root, "");
    c.master = MasterGeometry::fromJson(r.object("master"));
    c.slave = SlaveGeometry::fromJson(r.object("slave"));
    c.control = ControlConfig::fromJson(root);
    if (r.has("phantom")) {
        const JsonReader ph = r.object("phantom");
        PhantomLayout layout;
        const Json& layers = ph.array("layers");
        for (std::size_t i = 0; i < layers.size(); ++i) {
            const JsonReader layer = ph.element("layers", i);
            layout.addLayer(layer.stringOr("name", "layer").c_str(), layer.lengthMm("thickness_mm", 0.01, 1000));
        }
        if (ph.has("target")) {
            const JsonReader t = ph.object("target");
            const Json& centre = t.array("centre_mm", 3);
            const Json& axes = t.array("semi_axes_mm", 3);
            if (!centre[2].is_number()) t.fail("centre_mm[2]", "expected a number");
            if (!axes[2].is_number()) t.fail("semi_axes_mm[2]", "expected a number");
            // Depth along the home axis (-z): the needle's line meets the ellipsoid there.
            const double depth = -centre[2].get<double>() * 1e-3;
            const double half = axes[2].get<double>() * 1e-3;
            layout.setTarget(t.stringOr("name", "target").c_str(), depth - half, depth + half);
        }
        c.phantom = layout;
    }
    return c;
}

} // namespace ns
