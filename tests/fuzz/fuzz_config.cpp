// The configuration loader: any bytes as the configuration file, through the checked JSON
// parser and every section's validation (check-config's validateRigConfig: root, can and the
// rig layout, master, slave, the control sections, phantom, engineer). The only exception a
// bad file may raise is ConfigError, and it must name a field and a reason.
#include "core/config/control_config.hpp"
#include "fuzz_support.hpp"
#include "hardware/rig/rig_config.hpp"

#include <cstdint>

using namespace ns;

namespace {

void validate(const Json& root)
{
    if (const auto check = rig::validateRigConfig(root); !check)
        NS_FUZZ_CHECK(!check.error().what.empty() && !check.error().why.empty());
    try {
        (void)ControlConfig::fromJson(root); // the stack reads the control sections on its own
    } catch (const ConfigError& e) {
        NS_FUZZ_CHECK(!e.field().empty() && !e.reason().empty());
    }
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    const std::string text(reinterpret_cast<const char*>(data), size);
    Json root;
    try {
        root = parseJsonText(text, "fuzz.json");
    } catch (const ConfigError& e) {
        NS_FUZZ_CHECK(!e.reason().empty());
        return 0;
    }
    validate(root);
    // The same bytes spliced into the shipped file as one section's value (reaches the deep
    // checks that a random document never gets to).
    if (size > 0) {
        static const char* kSections[] = {"can",   "master", "slave",     "phantom",  "loop",           "teleop",
                                          "force", "safety", "procedure", "engineer", "schema_version", "rig_name"};
        Json spliced = fuzz::shippedConfig();
        spliced[kSections[data[0] % (sizeof kSections / sizeof *kSections)]] = root;
        validate(spliced);
    }
    return 0;
}
