#pragma once
// Reads one JSON object of the rig configuration with checks that name the field:
// missing keys, a value given in another unit (key suffix), non-numbers, NaN and ranges.
// Values come back in SI (angles in rad, lengths in m); the file holds deg / mm as its keys say.
// The reader throws ConfigError: it serves the section readers (the fromJson of each section),
// whose one caller at the edge (rig::validateRigConfig, configResult) turns it into an Error.
#include "core/config/config_error.hpp"

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace ns {

using Json = nlohmann::json;

class JsonReader {
public:
    JsonReader(const Json& object, std::string path);

    const std::string& path() const { return path_; }
    const Json& json() const { return object_; }
    bool has(std::string_view key) const;

    /// Child object at key (error if missing or not an object).
    JsonReader object(std::string_view key) const;
    /// Array at key; `expectedSize` < 0 accepts any size.
    const Json& array(std::string_view key, int expectedSize = -1) const;
    /// Element i of an array, as an object reader with path "path.key[i]".
    JsonReader element(std::string_view key, std::size_t i) const;

    /// A plain number (key carries its own unit suffix, e.g. "_n", "_us") within [min, max].
    double number(std::string_view key, double min, double max) const;
    double numberOr(std::string_view key, double fallback, double min, double max) const;
    /// An angle stored as "<key>" ending in "_deg", returned in radians; range in degrees.
    double angleDeg(std::string_view key, double minDeg, double maxDeg) const;
    /// A length stored as "<key>" ending in "_mm", returned in metres; range in millimetres.
    double lengthMm(std::string_view key, double minMm, double maxMm) const;
    long long integer(std::string_view key, long long min, long long max) const;
    bool boolean(std::string_view key) const;
    bool booleanOr(std::string_view key, bool fallback) const;
    std::string string(std::string_view key) const;
    std::string stringOr(std::string_view key, std::string fallback) const;

    /// Throws ConfigError for "path.key" (inside the section readers; see config_error.hpp).
    [[noreturn]] void fail(std::string_view key, const std::string& reason) const;
    std::string fieldPath(std::string_view key) const;

private:
    const Json& require(std::string_view key) const;

    const Json& object_;
    std::string path_;
};

/// A key as a field name: itself, or "\"\" (an empty key)" when empty (a field is never blank).
std::string keyName(std::string_view key);

/// Parses JSON text; a syntax error, a duplicate key or nesting deeper than kMaxJsonDepth comes
/// back as an Error naming the source (or the field) and the place (line, column).
Result<Json> parseJsonText(const std::string& text, const std::string& sourceName);

} // namespace ns
