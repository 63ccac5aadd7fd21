#include "core/config/config_secrets.hpp"

#include <string_view>
#include <utility>
#include <vector>

namespace ns {

bool isSecretField(const std::string& fieldPath)
{
    for (const std::string_view section : kSecretConfigSections) {
        if (fieldPath.compare(0, section.size(), section) != 0) continue;
        if (fieldPath.size() == section.size() || fieldPath[section.size()] == '.' || fieldPath[section.size()] == '[')
            return true;
    }
    return false;
}

Json withoutSecrets(Json config)
{
    if (config.is_object())
        for (const char* key : kSecretConfigSections)
            config.erase(key);
    return config;
}

int jsonDepth(const Json& value)
{
    int deepest = 0;
    std::vector<std::pair<const Json*, int>> todo{{&value, 0}};
    while (!todo.empty()) {
        const auto [v, depth] = todo.back();
        todo.pop_back();
        if (!v->is_structured()) continue;
        deepest = std::max(deepest, depth + 1);
        for (const Json& child : *v)
            todo.emplace_back(&child, depth + 1);
    }
    return deepest;
}

Result<std::string> redactedConfigText(const std::string& text, const std::string& sourceName)
{
    Result<Json> parsed = parseJsonText(text, sourceName);
    if (!parsed) return parsed.error();
    const Json& config = *parsed;
    if (!config.is_object()) return Error{sourceName, "the configuration is not a JSON object"};
    if (const int d = jsonDepth(config); d > kMaxStoredConfigDepth) {
        return Error{sourceName, "the configuration nests " + std::to_string(d) + " levels deep (at most " +
                                     std::to_string(kMaxStoredConfigDepth) + ")"};
    }
    return withoutSecrets(config).dump(2);
}

} // namespace ns
