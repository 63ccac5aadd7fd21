#pragma once
// The numbers of the batch commands, one layer for all of them: parsed with from_chars and
// printed with to_chars (no locale, no hex, no NUL, shortest exact text). cli_common's
// parseNumberLine reads its tokens with parseNumberToken.
#include "app/cli/cli_common.hpp"

#include <string>
#include <string_view>

namespace ns::cli {

/// The shortest text that reads back as v ("360.0000000001", not "360").
std::string numberText(double v);
/// One decimal number. Throws UsageError "<field>: '<short escaped excerpt>' <reason>" (a NUL
/// byte, hexadecimal, too large / too small for a double, not a number, not finite).
double parseNumberToken(std::string_view token, const std::string& field);

} // namespace ns::cli
