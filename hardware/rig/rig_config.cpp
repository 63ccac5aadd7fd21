#include "hardware/rig/rig_config.hpp"

#include "core/config/config_file.hpp"
#include "core/config/config_schema.hpp"

#include <utility>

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
    if (top.has("phantom")) check.phantom = sim::PhantomParams::fromJson(top.object("phantom"));
    if (top.has("engineer")) check.engineer = EngineerConfig::fromJson(top.object("engineer"));
    return check;
}

} // namespace

Result<RigConfigCheck> validateRigConfig(const Json& root)
{
    return configResult([&] { return validate(root); }); // the section readers' ConfigError ends here
}

Result<RigConfig> rigConfigFromText(std::string text, const std::string& sourceName)
{
    Result<Json> root = parseJsonText(text, sourceName);
    if (!root) return root.error();
    Result<RigConfigCheck> checked = validateRigConfig(*root);
    if (!checked) return checked.error();
    return RigConfig{sourceName, std::move(text), std::move(*root), std::move(*checked)};
}

Result<RigConfig> loadRigConfig(const std::string& path)
{
    Result<std::string> text = readConfigText(path);
    if (!text) return text.error();
    return rigConfigFromText(std::move(*text), path);
}

} // namespace ns::rig
