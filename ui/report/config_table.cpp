#include "ui/report/config_table.hpp"

#include "core/config/config_secrets.hpp"
#include "core/config/json_reader.hpp"

#include <array>
#include <string_view>
#include <utility>

namespace ns::ui::report {
namespace {

using OrderedJson = nlohmann::ordered_json;

struct UnitWord {
    std::string_view word;
    std::string_view shown;
};

constexpr std::array<UnitWord, 15> kUnitWords{{{"mm", "mm"},
                                               {"m", "m"},
                                               {"mm2", "mm²"},
                                               {"deg", "deg"},
                                               {"rad", "rad"},
                                               {"n", "N"},
                                               {"nm", "N m"},
                                               {"s", "s"},
                                               {"s2", "s²"},
                                               {"ms", "ms"},
                                               {"us", "us"},
                                               {"hz", "Hz"},
                                               {"bps", "bit/s"},
                                               {"percent", "%"},
                                               {"pct", "%"}}};

const UnitWord* unitWord(std::string_view w)
{
    for (const UnitWord& u : kUnitWords)
        if (u.word == w) return &u;
    return nullptr;
}

std::vector<std::string_view> words(std::string_view key)
{
    std::vector<std::string_view> out;
    std::size_t start = 0;
    for (std::size_t i = 0; i <= key.size(); ++i) {
        if (i == key.size() || key[i] == '_') {
            out.push_back(key.substr(start, i - start));
            start = i + 1;
        }
    }
    return out;
}

std::string scalarText(const OrderedJson& v)
{
    if (v.is_string()) return v.get<std::string>();
    return v.dump(); // numbers as the JSON writer prints them: locale-independent
}

bool allScalars(const OrderedJson& a)
{
    for (const auto& x : a)
        if (x.is_structured()) return false;
    return true;
}

void addRows(std::vector<ConfigRow>& rows, const std::string& section, const std::string& path, const std::string& key,
             const OrderedJson& v)
{
    if (v.is_object()) {
        for (const auto& item : v.items()) {
            const std::string child = path.empty() ? item.key() : path + "." + item.key();
            addRows(rows, section, child, item.key(), item.value());
        }
        return;
    }
    if (v.is_array() && !allScalars(v)) {
        for (std::size_t i = 0; i < v.size(); ++i)
            addRows(rows, section, path + "[" + std::to_string(i) + "]", key, v[i]);
        return;
    }
    std::string value;
    if (v.is_array()) {
        for (const auto& x : v)
            value += (value.empty() ? "" : ", ") + scalarText(x);
        value = "[" + value + "]";
    } else {
        value = scalarText(v);
    }
    auto [bare, unit] = splitUnit(key);
    std::string shownKey = path;
    if (!unit.empty() && path.size() >= key.size() && path.compare(path.size() - key.size(), key.size(), key) == 0)
        shownKey = path.substr(0, path.size() - key.size()) + bare;
    rows.push_back({section, shownKey, value, unit});
}

} // namespace

std::pair<std::string, std::string> splitUnit(const std::string& key)
{
    const std::vector<std::string_view> w = words(key);
    // The longest tail of unit words (with "per" between them) after at least one other word.
    std::size_t start = w.size();
    while (start > 1 && (unitWord(w[start - 1]) || (w[start - 1] == "per" && start < w.size())))
        --start;
    while (start < w.size() && w[start] == "per")
        ++start; // "counts_per_mm": a count per millimetre names no unit of its own
    if (start == w.size() || start == 0 || w[start - 1] == "per") return {key, ""};
    std::string unit;
    bool afterPer = false;
    for (std::size_t i = start; i < w.size(); ++i) {
        if (w[i] == "per") {
            unit += "/";
            afterPer = true;
            continue;
        }
        if (!unit.empty() && !afterPer) unit += " ";
        unit += unitWord(w[i])->shown;
        afterPer = false;
    }
    std::string bare;
    for (std::size_t i = 0; i < start; ++i)
        bare += (i ? "_" : "") + std::string(w[i]);
    return {bare, unit};
}

std::vector<ConfigRow> configRows(const std::string& configJson)
{
    std::vector<ConfigRow> rows;
    // Not JSON: no rows (the non-throwing parse, a discarded value on a syntax error).
    const OrderedJson doc = OrderedJson::parse(configJson, nullptr, /*allow_exceptions=*/false);
    if (doc.is_discarded() || !doc.is_object()) return rows;
    for (const auto& item : doc.items()) {
        if (isSecretField(item.key())) continue;
        const OrderedJson& v = item.value();
        if (v.is_object()) {
            for (const auto& inner : v.items())
                addRows(rows, item.key(), inner.key(), inner.key(), inner.value());
        } else if (v.is_array() && !allScalars(v)) {
            addRows(rows, item.key(), "", item.key(), v);
        } else {
            addRows(rows, "general", item.key(), item.key(), v);
        }
    }
    return rows;
}

} // namespace ns::ui::report
