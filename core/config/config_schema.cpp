#include "core/config/config_schema.hpp"

#include "core/config/json_checks.hpp"

namespace ns {

void checkConfigRoot(const Json& root)
{
    const JsonReader top(root, "");
    allowOnlyKeys(top, {"schema_version", "rig_name", "engineer", "master", "slave", "can", "phantom", "loop", "teleop",
                        "force", "safety", "procedure"});
    if (!top.has("schema_version"))
        top.fail("schema_version", "missing: the file must say \"schema_version\": " +
                                       std::to_string(kConfigSchemaVersion) + " (the schema these loaders read)");
    if (!root.at("schema_version").is_number_integer())
        top.fail("schema_version", "expected the integer " + std::to_string(kConfigSchemaVersion) + ", found " +
                                       shortText(root.at("schema_version").dump()));
    (void)top.integer("schema_version", kConfigSchemaVersion, kConfigSchemaVersion);
    if (top.has("rig_name")) (void)top.string("rig_name");
}

} // namespace ns
