// The configuration loader: any bytes as the configuration file's text, through the edge the
// loaders use (rig::rigConfigFromText: loadRigConfig after the file is read): the checked JSON
// parser and every section's validation (root, can and the rig layout, master, slave, the
// control sections, phantom, engineer). A bad file comes back as an Error, never an exception,
// and the Error names a field (or the source) and a reason.
#include "fuzz_support.hpp"
#include "hardware/rig/rig_config.hpp"

#include <cstdint>

using namespace ns;

namespace {

void check(const Result<rig::RigConfig>& r)
{
    if (!r) NS_FUZZ_CHECK(!r.error().what.empty() && !r.error().why.empty());
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    const std::string text(reinterpret_cast<const char*>(data), size);
    const Result<Json> root = parseJsonText(text, "fuzz.json");
    if (!root) NS_FUZZ_CHECK(!root.error().why.empty());
    check(rig::rigConfigFromText(text, "fuzz.json"));
    // The same bytes spliced into the shipped file as one section's value (reaches the deep
    // checks that a random document never gets to).
    if (root && size > 0) {
        static const char* kSections[] = {"can",   "master", "slave",     "phantom",  "loop",           "teleop",
                                          "force", "safety", "procedure", "engineer", "schema_version", "rig_name"};
        Json spliced = fuzz::shippedConfig();
        spliced[kSections[data[0] % (sizeof kSections / sizeof *kSections)]] = *root;
        check(rig::rigConfigFromText(spliced.dump(), "fuzz.json"));
    }
    return 0;
}
