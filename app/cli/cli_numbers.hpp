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

/// Appends v as nlohmann's dump() writes a double (its own shortest form: "1.0", "0.0001",
/// "1e-05", "null" for a NaN or an infinity), so a line written piece by piece reads exactly as
/// the Json object's dump().
void appendJsonNumber(std::string& out, double v);
/// appendJsonNumber(out, tidy(v)), written straight from tidy's digits (ns::writeTidyJson).
void appendTidyJsonNumber(std::string& out, double v);

} // namespace ns::cli
