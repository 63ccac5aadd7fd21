#pragma once
// Shared by the libFuzzer targets: the shipped configuration (read once), and NS_FUZZ_CHECK
// (fuzz_check.hpp).
#include "core/config/config_file.hpp"
#include "fuzz_check.hpp"

#include <string>

namespace ns::fuzz {

inline const Json& shippedConfig()
{
    static const Json config = [] {
        const std::string path = std::string(NEEDLESTEER_SOURCE_DIR) + "/resources/config/default-rig.json";
        return parseJsonText(readConfigText(path).value(), path).value();
    }();
    return config;
}

} // namespace ns::fuzz
