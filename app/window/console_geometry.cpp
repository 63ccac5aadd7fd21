#include "app/window/console_geometry.hpp"

#include "hardware/sim/tissue_model.hpp"

namespace ns::app {

Result<ui::ConsoleGeometry> consoleGeometryFromJson(const Json& config)
{
    return configResult([&] { // the section readers' errors end here
        const JsonReader root(config, "");
        ui::ConsoleGeometry g;
        g.master = MasterGeometry::fromJson(root.object("master"));
        g.slave = SlaveGeometry::fromJson(root.object("slave"));
        g.phantom = sim::PhantomParams::fromJson(root.object("phantom"));
        return g;
    });
}

} // namespace ns::app
