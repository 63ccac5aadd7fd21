#pragma once
// The report's "Configuration used" page as tables (issue 14.11b: it printed the raw JSON): one
// row per setting, grouped by top-level section, the unit taken from the key's suffix
// ("force_limit_n" -> force_limit, N). Secret sections are never shown.
#include <string>
#include <vector>

namespace ns::ui::report {

struct ConfigRow {
    std::string section; ///< the top-level key ("safety"); "general" for top-level values
    std::string key;     ///< the path below it without the unit suffix ("nodes[2].id", "force_limit")
    std::string value;   ///< as in the file: numbers locale-independent, arrays of numbers "a, b, c"
    std::string unit;    ///< "N", "mm/s", "N m s/rad", ... ("" when the key names none)
};

/// The rows of a configuration text, in the file's key order; empty for text that is not a
/// JSON object. Secret sections (core/config/config_secrets) are left out.
std::vector<ConfigRow> configRows(const std::string& configJson);
/// The unit a key's suffix names ("k2_n_per_mm2" -> "N/mm²") and the key without it; an
/// unknown suffix gives {key, ""}.
std::pair<std::string, std::string> splitUnit(const std::string& key);

} // namespace ns::ui::report
