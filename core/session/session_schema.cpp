#include "core/session/session_schema.hpp"

#include "core/text/number_text.hpp"

#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>

namespace ns {

const char* sessionSchemaSql()
{
    return "CREATE TABLE meta(key TEXT PRIMARY KEY NOT NULL, value TEXT NOT NULL);"
           "CREATE TABLE config(name TEXT PRIMARY KEY NOT NULL, json TEXT NOT NULL);"
           "CREATE TABLE sample_blocks(id INTEGER PRIMARY KEY, t_start REAL NOT NULL, t_end REAL NOT NULL,"
           " sample_count INTEGER NOT NULL, codec INTEGER NOT NULL, data BLOB NOT NULL);"
           "CREATE INDEX sample_blocks_t_end ON sample_blocks(t_end);"
           "CREATE TABLE events(id INTEGER PRIMARY KEY, time_s REAL NOT NULL, kind INTEGER NOT NULL,"
           " kind_name TEXT NOT NULL, from_value INTEGER NOT NULL, to_value INTEGER NOT NULL,"
           " value0 REAL NOT NULL, value1 REAL NOT NULL, reason TEXT NOT NULL);"
           "CREATE INDEX events_time ON events(time_s);";
}

// Locale-independent both ways (to_chars / from_chars): the console runs with Qt's LC_NUMERIC,
// under which printf and strtod write and expect "0,5" in a decimal-comma locale.
std::string metaNumber(double v)
{
    return formatDecimal(v);
}

std::string metaVector(const std::array<double, 3>& v)
{
    std::string out("[");
    out.append(metaNumber(v[0])).append(", ").append(metaNumber(v[1])).append(", ").append(metaNumber(v[2]));
    out.push_back(']');
    return out;
}

std::optional<double> parseMetaNumber(const std::string& text)
{
    return parseDecimal(text, -HUGE_VAL, HUGE_VAL);
}

std::optional<std::array<double, 3>> parseMetaVector(const std::string& text)
{
    // "[x, y, z]", white space allowed around the numbers and brackets.
    const auto trim = [](std::string_view t) {
        while (!t.empty() && std::isspace(static_cast<unsigned char>(t.front())))
            t.remove_prefix(1);
        while (!t.empty() && std::isspace(static_cast<unsigned char>(t.back())))
            t.remove_suffix(1);
        return t;
    };
    std::string_view body = trim(text);
    if (body.size() < 2 || body.front() != '[' || body.back() != ']') return std::nullopt;
    body = body.substr(1, body.size() - 2);
    std::array<double, 3> v{};
    for (std::size_t i = 0; i < 3; ++i) {
        const std::size_t comma = body.find(',');
        if ((i < 2) == (comma == std::string_view::npos)) return std::nullopt;
        const auto x = parseMetaNumber(std::string(trim(body.substr(0, comma))));
        if (!x) return std::nullopt;
        v[i] = *x;
        body = i < 2 ? body.substr(comma + 1) : std::string_view();
    }
    return v;
}

std::string utcNowIso()
{
    const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
    std::tm tm{};
    gmtime_r(&now, &tm);
    char buf[32];
    std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
}

double unixNow()
{
    return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

} // namespace ns
