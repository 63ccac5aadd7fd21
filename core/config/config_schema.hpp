#pragma once
// The top level of a rig configuration file: which sections it may have and its schema version.
// Every loader of a whole configuration runs this first (check-config, the calibration panel,
// the console's and rig-sim's stacks, session from-trace), so a misspelt section ("saftey") is
// refused by name instead of being ignored while its defaults silently apply.
#include "core/config/json_reader.hpp"

namespace ns {

/// The only schema the loaders understand; the file says so with "schema_version": 1.
inline constexpr long long kConfigSchemaVersion = 1;

/// Throws ConfigError for an unknown top-level key (with "did you mean") and for a
/// schema_version that is missing, not the integer 1 (a string "1" included), or another version.
void checkConfigRoot(const Json& root);

} // namespace ns
