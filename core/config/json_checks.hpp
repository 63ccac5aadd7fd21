#pragma once
// The checks of the configuration reader beyond one field: the depth-limited parser for JSON in
// file order, unknown keys refused with a "did you mean". parseJsonText (json_reader.hpp) is
// the same parser for plain documents; every reader of outside JSON (the configuration file,
// the configuration stored in a session) goes through one of them.
#include "core/config/json_reader.hpp"
#include "core/config/short_text.hpp"

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace ns {

/// Nesting deeper than this is refused while parsing (every reader after the parser recurses:
/// dump, diff, the validators). The rig configuration nests 5 deep.
inline constexpr std::size_t kMaxJsonDepth = 64;

/// parseJsonText keeping the keys in file order (for editing a file in place).
nlohmann::ordered_json parseOrderedJsonText(const std::string& text, const std::string& sourceName);

/// Levenshtein distance (for "did you mean").
std::size_t editDistance(std::string_view a, std::string_view b);

/// "did you mean" help for an unknown key: the known key nearest by edit distance (a typo,
/// a swapped letter, another unit suffix), or empty when none is close.
std::string nearestKey(std::string_view key, const std::vector<std::string_view>& known);

/// Refuses any key of the object not in `known`, by name (ConfigError "path.key: unknown key
/// (did you mean ...?); known here: ..."), the key quoted as a short escaped excerpt.
void allowOnlyKeys(const JsonReader& r, const std::vector<std::string_view>& known);

} // namespace ns
