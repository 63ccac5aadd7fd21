#pragma once
// The error the configuration's section readers throw inside the configuration implementation
// (core/config, the fromJson of each section): names the field (a JSON path such as
// "master.chains[2].alpha12_deg"), the offending value and the reason / allowed range. It never
// crosses the edge: the entry points (readConfigText, parseJsonText, applyChangesToText,
// saveConfigWithAudit, EngineerConfig::fromRoot, rig::validateRigConfig, rig::loadRigConfig)
// return ns::Result / ns::Status, converting it with configResult() below.
#include "core/text/result.hpp"

#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

namespace ns {

class ConfigError : public std::runtime_error {
public:
    ConfigError(std::string field, std::string reason)
        : std::runtime_error(field + ": " + reason), field_(std::move(field)), reason_(std::move(reason))
    {
    }
    const std::string& field() const { return field_; }
    const std::string& reason() const { return reason_; }

private:
    std::string field_;
    std::string reason_;
};

/// Runs `read` (which may throw ConfigError) and returns its value, or Error{field, reason}:
/// Result<T> for a value, Status for void. The one place a section reader's error ends.
template <class F> auto configResult(F&& read)
{
    using T = std::invoke_result_t<F&>;
    using R = std::conditional_t<std::is_void_v<T>, Status, Result<T>>;
    try {
        if constexpr (std::is_void_v<T>) {
            read();
            return R{};
        } else {
            return R{read()};
        }
    } catch (const ConfigError& e) {
        return R{Error{e.field(), e.reason()}};
    }
}

/// The Error as the exception the section readers throw (inside the implementation only).
[[noreturn]] inline void throwConfigError(const Error& e)
{
    throw ConfigError(e.what, e.why);
}

} // namespace ns
