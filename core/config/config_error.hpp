#pragma once
// The error a configuration loader throws: names the field (a JSON path such as
// "master.chains[2].alpha12_deg"), the offending value and the reason / allowed range.
#include <stdexcept>
#include <string>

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

} // namespace ns
