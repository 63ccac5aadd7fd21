#include "core/config/json_reader.hpp"

#include "core/config/json_checks.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <optional>
#include <set>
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
    // Six significant digits (as %g) when that is the exact value, else the shortest exact form:
    // "500000", "1e+06", and "360.0000000001" (not "360"); locale-free both ways.
    char buf[32];
    auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 6);
    double back = 0;
    std::from_chars(buf, r.ptr, back);
    if (back != v) r = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, r.ptr);
}

} // namespace

JsonReader::JsonReader(const Json& object, std::string path) : object_(object), path_(std::move(path))
{
    if (!object_.is_object()) throw ConfigError(path_.empty() ? "(root)" : path_, "expected a JSON object");
}

std::string keyName(std::string_view key)
{
    return key.empty() ? std::string("\"\" (an empty key)") : std::string(key);
}

std::string JsonReader::fieldPath(std::string_view key) const
{
    return path_.empty() ? keyName(key) : path_ + "." + keyName(key);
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
        fail(key, "is the string \"" + shortText(s) + "\", expected a number");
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

namespace {

/// "17", "-3" or "0x11" (CAN ids); a leading zero ("010") is refused: C reads it as octal 8.
std::optional<long long> integerFromText(const std::string& s, std::string& why)
{
    const bool hex = s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X');
    const char* first = s.data() + (hex ? 2 : 0);
    const char* last = s.data() + s.size();
    if (!hex) {
        const std::size_t digits = s.size() - (s.starts_with('-') ? 1 : 0);
        if (digits > 1 && s[s.size() - digits] == '0') {
            why = "has a leading zero (write it in decimal without the zero, or in hex as \"0x..\")";
            return std::nullopt;
        }
    }
    long long v = 0;
    const auto [end, ec] = std::from_chars(first, last, v, hex ? 16 : 10);
    if (ec == std::errc::result_out_of_range) {
        why = "does not fit a 64-bit integer";
        return std::nullopt;
    }
    if (ec != std::errc() || end != last || first == last) {
        why = "expected an integer (decimal, or hex as \"0x..\")";
        return std::nullopt;
    }
    return v;
}

} // namespace

long long JsonReader::integer(std::string_view key, long long min, long long max) const
{
    const Json& j = require(key);
    const std::string range = " out of range [" + std::to_string(min) + ", " + std::to_string(max) + "]";
    if (j.is_string()) {
        const auto s = j.get<std::string>();
        std::string why;
        const std::optional<long long> v = integerFromText(s, why);
        if (!v) fail(key, "the string \"" + shortText(s) + "\" " + why);
        if (*v < min || *v > max) fail(key, "value " + shortText(s) + range);
        return *v;
    }
    if (j.is_number_unsigned()) {
        const auto u = j.get<std::uint64_t>();
        if (max < 0 || u > static_cast<std::uint64_t>(max) || (min > 0 && u < static_cast<std::uint64_t>(min)))
            fail(key, "value " + std::to_string(u) + range);
        return static_cast<long long>(u);
    }
    if (!j.is_number_integer()) fail(key, "expected an integer");
    const long long v = j.get<long long>();
    if (v < min || v > max) fail(key, "value " + std::to_string(v) + range);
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

namespace {

/// Where the parser is: one frame per open object or array.
struct JsonFrame {
    bool array = false;
    std::size_t index = 0; ///< arrays: the element being read
    std::string key;       ///< objects: the key being read
    std::set<std::string, std::less<>> keys;
};

std::string pathOf(const std::vector<JsonFrame>& frames)
{
    std::string p;
    for (const JsonFrame& f : frames) {
        if (f.array)
            p += "[" + std::to_string(f.index) + "]";
        else if (!f.key.empty() || !f.keys.empty())
            p += (p.empty() ? "" : ".") + keyName(f.key);
    }
    return p.empty() ? "(root)" : p;
}

std::string lineColumn(const std::string& text, std::size_t offset)
{
    offset = std::min(offset, text.size());
    std::size_t line = 1, column = 1;
    for (std::size_t i = 0; i + 1 < offset; ++i) {
        if (text[i] == '\n') {
            ++line;
            column = 1;
        } else {
            ++column;
        }
    }
    return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

/// nlohmann's DOM builder plus the checks: depth, duplicate keys, and the path for errors.
template <class J> class CheckedSax {
public:
    CheckedSax(J& result, const std::string& text, const std::string& source)
        : dom_(result, true), text_(text), source_(source)
    {
    }

    bool null() { return value(dom_.null()); }
    bool boolean(bool v) { return value(dom_.boolean(v)); }
    bool number_integer(typename J::number_integer_t v) { return value(dom_.number_integer(v)); }
    bool number_unsigned(typename J::number_unsigned_t v) { return value(dom_.number_unsigned(v)); }
    bool number_float(typename J::number_float_t v, const typename J::string_t& s)
    {
        return value(dom_.number_float(v, s));
    }
    bool string(typename J::string_t& v) { return value(dom_.string(v)); }
    bool binary(typename J::binary_t& v) { return value(dom_.binary(v)); }
    bool start_object(std::size_t n) { return open(false) && dom_.start_object(n); }
    bool start_array(std::size_t n) { return open(true) && dom_.start_array(n); }
    bool end_object() { return close(dom_.end_object()); }
    bool end_array() { return close(dom_.end_array()); }
    bool key(typename J::string_t& k)
    {
        JsonFrame& f = frames_.back();
        f.key = k;
        if (!f.keys.insert(k).second)
            fail("duplicate key \"" + shortText(k) + "\" in " + source_ +
                 " (a second value would silently replace the first)");
        return dom_.key(k);
    }
    bool parse_error(std::size_t position, const std::string& token, const nlohmann::detail::exception& e)
    {
        std::string what = escapedBytes(e.what()); // it quotes the input: "last read: '...'"
        if (e.id == 406)                           // out_of_range: number overflow
            what = "the number " + shortText(token) + " does not fit a double (its magnitude exceeds 1.8e308)";
        fail("not valid JSON in " + source_ + " (" + lineColumn(text_, position) + "): " + what);
        return false; // not reached
    }

private:
    bool value(bool ok)
    {
        if (!frames_.empty() && frames_.back().array) ++frames_.back().index;
        return ok;
    }
    bool open(bool array)
    {
        if (frames_.size() >= kMaxJsonDepth)
            fail("nested more than " + std::to_string(kMaxJsonDepth) + " levels deep in " + source_ +
                 " (refused: no configuration needs it)");
        frames_.push_back(JsonFrame{array, 0, {}, {}});
        return true;
    }
    bool close(bool ok)
    {
        frames_.pop_back();
        return value(ok);
    }
    [[noreturn]] void fail(const std::string& reason) const { throw ConfigError(pathOf(frames_), reason); }

    nlohmann::detail::json_sax_dom_parser<J> dom_;
    std::vector<JsonFrame> frames_;
    const std::string& text_;
    const std::string& source_;
};

template <class J> J parseChecked(const std::string& text, const std::string& sourceName)
{
    J result;
    CheckedSax<J> sax(result, text, sourceName);
    J::sax_parse(text, &sax);
    return result;
}

} // namespace

Result<Json> parseJsonText(const std::string& text, const std::string& sourceName)
{
    return configResult([&] { return parseChecked<Json>(text, sourceName); });
}

nlohmann::ordered_json parseOrderedJsonText(const std::string& text, const std::string& sourceName)
{
    return parseChecked<nlohmann::ordered_json>(text, sourceName);
}

std::size_t editDistance(std::string_view a, std::string_view b)
{
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j)
        row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diag = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t up = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
            diag = up;
        }
    }
    return row[b.size()];
}

std::string nearestKey(std::string_view key, const std::vector<std::string_view>& known)
{
    std::string best;
    std::size_t bestScore = std::numeric_limits<std::size_t>::max();
    const std::string_view base = stripUnit(key);
    for (std::string_view k : known) {
        // Same quantity under another unit suffix counts as a near miss.
        const std::size_t d = stripUnit(k) == base ? 1 : editDistance(key, k);
        if (d < bestScore) {
            bestScore = d;
            best = std::string(k);
        }
    }
    // Close enough to be a typo: at most a third of the key's letters wrong.
    if (bestScore > std::max<std::size_t>(2, key.size() / 3)) return {};
    return best;
}

void allowOnlyKeys(const JsonReader& r, const std::vector<std::string_view>& known)
{
    for (auto it = r.json().begin(); it != r.json().end(); ++it) {
        const std::string& key = it.key();
        if (std::find(known.begin(), known.end(), key) != known.end()) continue;
        // The same quantity under another unit suffix: named against the expected key, as a
        // missing field with this key beside it says it (JsonReader::require).
        const std::string_view base = stripUnit(key);
        for (std::string_view k : known)
            if (base != key && k != key && stripUnit(k) == base && !r.has(k))
                throw ConfigError(r.fieldPath(k), "missing; found \"" + shortText(key) +
                                                      "\" instead: wrong unit, expected the key \"" + std::string(k) +
                                                      "\"");
        std::string reason = "unknown key";
        if (const std::string near = nearestKey(key, known); !near.empty())
            reason += " (did you mean \"" + near + "\"?)";
        std::string list;
        for (std::string_view k : known)
            list += (list.empty() ? "" : ", ") + std::string(k);
        reason += "; known here: " + list;
        throw ConfigError(r.fieldPath(shortText(key)), reason);
    }
}

} // namespace ns
