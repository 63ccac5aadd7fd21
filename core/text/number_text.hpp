#pragma once
// Numbers to and from text, locale-independently (std::from_chars / std::to_chars: the C locale's
// '.' whatever LC_NUMERIC says) and strictly: the whole token, decimal only, finite, in range.
// Every reader of outside numbers (CLI options, fault specs, session metadata) goes through here,
// so "1abc", "0x2", "nan", "1e400" and "3,5" are refused with the reason instead of half-read.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace ns {

/// A decimal number, the whole of `text` (no sign '+', no whitespace, no hex, no inf/nan), finite
/// and within [lo, hi]. On failure returns nullopt and, when `reason` is given, says why ("is not a
/// number", "is not finite", "is out of range [lo, hi]", ...), without repeating the token.
std::optional<double> parseDecimal(std::string_view text, double lo, double hi, std::string* reason = nullptr);
/// A non-negative decimal integer, the whole of `text`, within [lo, hi].
std::optional<std::uint64_t> parseUnsigned(std::string_view text, std::uint64_t lo, std::uint64_t hi,
                                           std::string* reason = nullptr);
/// An identifier-like whole number (CAN ids, object indexes): decimal ("19") or hexadecimal with
/// 0x ("0x13"), never octal ("010" is ten), within [lo, hi].
std::optional<std::uint64_t> parseUnsignedDecOrHex(std::string_view text, std::uint64_t lo, std::uint64_t hi,
                                                   std::string* reason = nullptr);
/// A decimal integer (optional leading '-'), the whole of `text`, within [lo, hi].
std::optional<std::int64_t> parseInteger(std::string_view text, std::int64_t lo, std::int64_t hi,
                                         std::string* reason = nullptr);

/// The shortest text that reads back as the same double ("0.1", "1e-05", "-inf", "nan").
std::string formatDecimal(double v);
/// `v` with at most `significant` significant digits (printf's %g, but always with '.').
std::string formatDecimal(double v, int significant);
/// `v` with exactly `decimals` digits after the '.' (printf's %.Nf, but always with '.').
std::string formatFixed(double v, int decimals);

/// `v` rounded to 12 significant digits, as the summaries and the batch commands print values
/// (readable, and stable across tiny floating-point differences); non-finite and zero unchanged.
double tidy(double v);
/// Writes tidy(v) as a JSON number exactly as nlohmann::json's dump() writes that double ("1.0",
/// "0.0001", "1e-05", "1.5e+300"; "null" for a NaN or an infinity) into buf (at least 32 bytes),
/// straight from tidy's decimal digits: no second conversion. Returns the end of the text.
char* writeTidyJson(char* buf, double v);

/// A short, printable excerpt of an outside token for an error message: at most `maxChars`
/// characters, control and non-ASCII bytes escaped (\xNN), quoted, "..." when cut.
std::string quoteToken(std::string_view token, std::size_t maxChars = 40);

} // namespace ns

namespace ns {

/// Offset of the first byte of `text` that is not valid UTF-8 (overlong forms, surrogates and
/// code points above U+10FFFF are invalid), or std::string_view::npos when all of it is.
std::size_t invalidUtf8At(std::string_view text);

} // namespace ns
