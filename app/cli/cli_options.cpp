#include "app/cli/cli_options.hpp"

#include "core/text/number_text.hpp"

namespace ns::cli {

std::optional<double> numberOption(const Options& o, const std::string& name, double lo, double hi)
{
    const auto v = o.value(name);
    if (!v) return std::nullopt;
    std::string why;
    const auto x = parseDecimal(*v, lo, hi, &why);
    if (!x) throw UsageError(name + ": " + quoteToken(*v) + " " + why);
    return x;
}

std::optional<std::uint64_t> unsignedOption(const Options& o, const std::string& name, std::uint64_t lo,
                                            std::uint64_t hi)
{
    const auto v = o.value(name);
    if (!v) return std::nullopt;
    std::string why;
    const auto x = parseUnsigned(*v, lo, hi, &why);
    if (!x) throw UsageError(name + ": " + quoteToken(*v) + " " + why);
    return x;
}

double numberIn(const std::string& option, const std::string& value, const std::string& what, const std::string& token,
                double lo, double hi)
{
    std::string why;
    const auto x = parseDecimal(token, lo, hi, &why);
    if (!x) throw UsageError(option + " " + quoteToken(value) + ": " + what + " " + quoteToken(token) + " " + why);
    return *x;
}

TimedSpec parseTimedSpec(const std::string& option, const std::string& value, double maxSeconds, bool requireTime)
{
    const auto at = value.rfind('@');
    if (at == std::string::npos) {
        if (requireTime) throw UsageError(option + " " + quoteToken(value) + ": expected KIND[:ARG]@SECONDS");
        return {value, 0.0};
    }
    TimedSpec t;
    t.spec = value.substr(0, at);
    if (t.spec.empty()) throw UsageError(option + " " + quoteToken(value) + ": no fault before '@'");
    t.at = numberIn(option, value, "the time (seconds)", value.substr(at + 1), 0.0, maxSeconds);
    return t;
}

} // namespace ns::cli
