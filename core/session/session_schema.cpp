#include "core/session/session_schema.hpp"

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

std::string metaNumber(double v)
{
    char buf[40];
    std::snprintf(buf, sizeof(buf), "%.17g", v);
    return buf;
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
    if (text.empty()) return std::nullopt;
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (end == text.c_str() || *end != '\0' || !std::isfinite(v)) return std::nullopt;
    return v;
}

std::optional<std::array<double, 3>> parseMetaVector(const std::string& text)
{
    std::array<double, 3> v{};
    char tail = 0;
    if (std::sscanf(text.c_str(), " [ %lf , %lf , %lf ] %c", &v[0], &v[1], &v[2], &tail) != 3) return std::nullopt;
    for (double x : v)
        if (!std::isfinite(x)) return std::nullopt;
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
