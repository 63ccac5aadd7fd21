#pragma once
// Numeric and timed options of the batch subcommands, parsed strictly through core/text: the
// whole token, decimal, finite, within the option's range. Errors name the option, the token (a
// short escaped excerpt) and the reason: "--seed: '-1' is negative".
#include "app/cli/cli_common.hpp"

#include <cstdint>
#include <optional>
#include <string>

namespace ns::cli {

/// The option's value as a number in [lo, hi]; nullopt when absent; UsageError when malformed.
std::optional<double> numberOption(const Options& o, const std::string& name, double lo, double hi);
/// The option's value as a whole number in [lo, hi]; nullopt when absent; UsageError when malformed.
std::optional<std::uint64_t> unsignedOption(const Options& o, const std::string& name, std::uint64_t lo,
                                            std::uint64_t hi);
/// A number inside an option's value (a fault's argument, its time): UsageError "OPTION VALUE:
/// WHAT 'TOKEN' REASON" when malformed.
double numberIn(const std::string& option, const std::string& value, const std::string& what, const std::string& token,
                double lo, double hi);

/// SPEC@SECONDS as given to --inject / --fault: the spec and its time, the time in [0, maxSeconds].
struct TimedSpec {
    std::string spec;
    double at = 0;
};
/// `requireTime`: "@SECONDS" must be there (else a spec without '@' is at 0).
TimedSpec parseTimedSpec(const std::string& option, const std::string& value, double maxSeconds, bool requireTime);

} // namespace ns::cli
