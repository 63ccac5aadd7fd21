#pragma once
// The layout of a session file (one SQLite database per procedure, WAL mode).
//
//   PRAGMA application_id = kSessionApplicationId ("NSS1"), PRAGMA user_version = kSessionSchemaVersion
//   meta(key TEXT PRIMARY KEY, value TEXT)           schema_version, software_version, rig_name,
//                                                    start_time_utc, start_time_unix_s, operator_notes,
//                                                    nominal_rate_hz, block_samples, sample_codec,
//                                                    plan_*, result_*, end_state, end_reason, ...
//   config(name TEXT PRIMARY KEY, json TEXT)         the configuration used, whole text ("rig")
//   sample_blocks(id INTEGER PRIMARY KEY, t_start REAL, t_end REAL, sample_count INTEGER,
//                 codec INTEGER, data BLOB)          blocks of samples, see sample_codec.hpp
//   events(id INTEGER PRIMARY KEY, time_s REAL, kind INTEGER, kind_name TEXT, from_value INTEGER,
//          to_value INTEGER, value0 REAL, value1 REAL, reason TEXT)
// Times are seconds since the session start (t_start/t_end: first/last sample of a block).
#include <array>
#include <cstdint>
#include <optional>
#include <string>

namespace ns {

constexpr int kSessionSchemaVersion = 1;
constexpr std::int32_t kSessionApplicationId = 0x4E535331; // "NSS1"

/// Statements that create an empty version-1 session (run inside one transaction).
const char* sessionSchemaSql();

/// Meta values are text: numbers with round-trip precision, vectors as "[x, y, z]".
std::string metaNumber(double v);
std::string metaVector(const std::array<double, 3>& v);
std::optional<double> parseMetaNumber(const std::string& text);
std::optional<std::array<double, 3>> parseMetaVector(const std::string& text);
/// Current UTC time as ISO 8601 ("2026-12-12T21:10:55Z") and as Unix seconds.
std::string utcNowIso();
double unixNow();

} // namespace ns
