#pragma once
// Shared by the libFuzzer targets: the shipped configuration (read once), and a check that
// aborts (a finding) when an invariant the code promises does not hold.
#include "core/config/config_file.hpp"

#include <cstdio>
#include <cstdlib>
#include <string>

namespace ns::fuzz {

inline const Json& shippedConfig()
{
    static const Json config = [] {
        const std::string path = std::string(NEEDLESTEER_SOURCE_DIR) + "/resources/config/default-rig.json";
        return parseJsonText(readConfigText(path), path);
    }();
    return config;
}

#define NS_FUZZ_CHECK(cond)                                                                                            \
    do {                                                                                                               \
        if (!(cond)) {                                                                                                 \
            std::fprintf(stderr, "fuzz check failed: %s (%s:%d)\n", #cond, __FILE__, __LINE__);                        \
            std::abort();                                                                                              \
        }                                                                                                              \
    } while (0)

} // namespace ns::fuzz
