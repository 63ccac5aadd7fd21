#include "core/config/json_reader.hpp"

#include <array>
#include <cmath>
#include <sstream>

namespace ns {
namespace {

constexpr std::array<std::string_view, 16> kUnitSuffixes = {
    "_deg", "_rad", "_mm", "_m",   "_um",       "_n",         "_mn",         "_us",
    "_ms",  "_s",   "_hz", "_bps", "_n_per_mm", "_n_per_mm2", "_n_s_per_mm", "_percent"};

std::string_view stripUnit(std::string_view key)
{
    std::string_view best = key;
    for (auto suffix : kUnitSuffixes) {
        if (key.size() > suffix.size() && key.ends_with(suffix)) {
            std::string_view base = key.substr(0, key.size() - suffix.size());
            if (base.size() < best.size()) best = base;
        }
    }
    return best;
}

std::string formatNumber(double v)
{
    std::ostringstream os;
    os << v;
    return os.str();
}

} // namespace

JsonReader::JsonReader(const Json& object, std::string path) : object_(object), path_(std::move(path))
{
    if (!object_.is_object()) throw ConfigError(path_.empty() ? "(root)" : path_, "expected a JSON object");
}

std::string JsonReader::fieldPath(std::string_view key) const
{
    return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
}

void JsonReader::fail(std::string_view key, const std::string& reason) const
{
    throw ConfigError(fieldPath(key), reason);
}

bool JsonReader::has(std::string_view key) const
{
    return object_.contains(std::string(key));
}

const Json& JsonReader::require(std::string_view key) const
{
    const std::string k(key);
    auto it = object_.find(k);
    if (it != object_.end()) return *it;
    // Same quantity under another unit suffix: name both, so the user sees the unit is wrong.
    const std::string_view base = stripUnit(key);
    if (base != key) {
        for (auto jt = object_.begin(); jt != object_.end(); ++jt) {
            const std::string& other = jt.key();
            if (other != k && stripUnit(other) == base) {
                fail(key, "missing; found \"" + other + "\" instead: wrong unit, expected the key \"" + k + "\"");
            }
        }
    }
    fail(key, "missing (required field)");
}

JsonReader JsonReader::object(std::string_view key) const
{
    const Json& j = require(key);
    if (!j.is_object()) fail(key, "expected an object");
    return JsonReader(j, fieldPath(key));
}

const Json& JsonReader::array(std::string_view key, int expectedSize) const
{
    const Json& j = require(key);
    if (!j.is_array()) fail(key, "expected an array");
    if (expectedSize >= 0 && j.size() != static_cast<std::size_t>(expectedSize)) {
        fail(key, "expected " + std::to_string(expectedSize) + " entries, found " + std::to_string(j.size()));
    }
    return j;
}

JsonReader JsonReader::element(std::string_view key, std::size_t i) const
{
    const Json& arr = array(key);
    if (i >= arr.size()) fail(key, "has no entry " + std::to_string(i));
    const std::string p = fieldPath(key) + "[" + std::to_string(i) + "]";
    if (!arr[i].is_object()) throw ConfigError(p, "expected an object");
    return JsonReader(arr[i], p);
}

double JsonReader::number(std::string_view key, double min, double max) const
{
    const Json& j = require(key);
    if (j.is_string()) {
        const auto s = j.get<std::string>();
        if (s == "NaN" || s == "nan" || s == "inf" || s == "-inf" || s == "Infinity")
            fail(key, "is " + s + ", expected a finite number");
        fail(key, "is the string \"" + s + "\", expected a number");
    }
    if (j.is_null()) fail(key, "is null (NaN?), expected a finite number");
    if (!j.is_number()) fail(key, "expected a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(key, "is not finite, expected a finite number");
    if (v < min || v > max) {
        fail(key, "value " + formatNumber(v) + " out of range [" + formatNumber(min) + ", " + formatNumber(max) + "]");
    }
    return v;
}

double JsonReader::numberOr(std::string_view key, double fallback, double min, double max) const
{
    if (!has(key)) return fallback;
    return number(key, min, max);
}

double JsonReader::angleDeg(std::string_view key, double minDeg, double maxDeg) const
{
    if (!key.ends_with("_deg")) fail(key, "internal: angle keys must end in _deg");
    return number(key, minDeg, maxDeg) * 3.14159265358979323846 / 180.0;
}

double JsonReader::lengthMm(std::string_view key, double minMm, double maxMm) const
{
    if (!key.ends_with("_mm")) fail(key, "internal: length keys must end in _mm");
    return number(key, minMm, maxMm) * 1e-3;
}

long long JsonReader::integer(std::string_view key, long long min, long long max) const
{
    const Json& j = require(key);
    if (j.is_string()) {
        // Allow hex strings for CAN ids: "0x11".
        const auto s = j.get<std::string>();
        std::size_t pos = 0;
        long long v = 0;
        try {
            v = std::stoll(s, &pos, 0);
        } catch (...) {
            fail(key, "is the string \"" + s + "\", expected an integer");
        }
        if (pos != s.size()) fail(key, "is the string \"" + s + "\", expected an integer");
        if (v < min || v > max)
            fail(key, "value " + s + " out of range [" + std::to_string(min) + ", " + std::to_string(max) + "]");
        return v;
    }
    if (!j.is_number_integer()) fail(key, "expected an integer");
    const long long v = j.get<long long>();
    if (v < min || v > max) {
        fail(key,
             "value " + std::to_string(v) + " out of range [" + std::to_string(min) + ", " + std::to_string(max) + "]");
    }
    return v;
}

bool JsonReader::boolean(std::string_view key) const
{
    const Json& j = require(key);
    if (!j.is_boolean()) fail(key, "expected true or false");
    return j.get<bool>();
}

bool JsonReader::booleanOr(std::string_view key, bool fallback) const
{
    return has(key) ? boolean(key) : fallback;
}

std::string JsonReader::string(std::string_view key) const
{
    const Json& j = require(key);
    if (!j.is_string()) fail(key, "expected a string");
    return j.get<std::string>();
}

std::string JsonReader::stringOr(std::string_view key, std::string fallback) const
{
    return has(key) ? string(key) : fallback;
}

Json parseJsonText(const std::string& text, const std::string& sourceName)
{
    try {
        return Json::parse(text);
    } catch (const Json::parse_error& e) {
        throw ConfigError(sourceName, std::string("not valid JSON: ") + e.what());
    }
}

} // namespace ns
