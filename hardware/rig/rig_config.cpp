#include "hardware/rig/rig_config.hpp"

#include "core/config/config_schema.hpp"
#include "hardware/sim/tissue_model.hpp"

namespace ns::rig {

namespace {

RigConfigCheck validate(const Json& root)
{
    checkConfigRoot(root);
    const JsonReader top(root, "");
    RigConfigCheck check;
    check.can = can::CanConfig::fromJson(top.object("can"));
    check.layout = RigLayout::fromCanConfig(check.can, top);
    check.cycle = controlCycleConfigFromJson(root);
    if (top.has("phantom")) (void)sim::PhantomParams::fromJson(top.object("phantom"));
    check.engineer = EngineerConfig::fromRoot(root);
    return check;
}

} // namespace

Result<RigConfigCheck> validateRigConfig(const Json& root)
{
    try {
        return validate(root); // the section readers throw ConfigError; it ends here
    } catch (const ConfigError& e) {
        return Error{e.field(), e.reason()};
    }
}

} // namespace ns::rig
