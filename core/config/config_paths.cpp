#include "core/config/config_paths.hpp"

#include <cstdlib>
#include <filesystem>

namespace ns {

std::string defaultRigConfigPath()
{
    namespace fs = std::filesystem;
    if (const char* env = std::getenv("NEEDLESTEER_CONFIG"); env && *env) return env;
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) {
        const fs::path installed = exe.parent_path().parent_path() / "share/needlesteer/config/default-rig.json";
        if (fs::exists(installed, ec)) return installed.string();
    }
    return std::string(NEEDLESTEER_RESOURCE_DIR) + "/config/default-rig.json";
}

} // namespace ns
