#include "core/text/number_text.hpp"

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <system_error>

namespace ns {

namespace {

void say(std::string* reason, std::string text)
{
    if (reason) *reason = std::move(text);
}

std::string rangeText(double lo, double hi)
{
    return "[" + formatDecimal(lo) + ", " + formatDecimal(hi) + "]";
}

/// Why a token is not a plain decimal number (empty: it may be one). Names the usual traps.
std::string shapeProblem(std::string_view t)
{
    if (t.empty()) return "is empty";
    const unsigned char c0 = static_cast<unsigned char>(t.front());
    if (c0 == '+') return "has a '+' sign (write the number without it)";
    if (c0 <= ' ' || static_cast<unsigned char>(t.back()) <= ' ') return "has white space around it";
    const std::string_view body = t.front() == '-' ? t.substr(1) : t;
    if (body.size() > 1 && body[0] == '0' && (body[1] == 'x' || body[1] == 'X')) return "is hexadecimal (decimal only)";
    for (std::size_t i = 1; i + 1 < t.size(); ++i) {
        if (t[i] == ',' && std::isdigit(static_cast<unsigned char>(t[i - 1])) &&
            std::isdigit(static_cast<unsigned char>(t[i + 1])))
            return "has a decimal comma (write '.')";
    }
    return {};
}

} // namespace

std::optional<double> parseDecimal(std::string_view text, double lo, double hi, std::string* reason)
{
    if (std::string p = shapeProblem(text); !p.empty()) return say(reason, std::move(p)), std::nullopt;
    double v = 0;
    const char* end = text.data() + text.size();
    const auto [ptr, ec] = std::from_chars(text.data(), end, v, std::chars_format::general);
    if (ec == std::errc::result_out_of_range) return say(reason, "is out of the range of a double"), std::nullopt;
    if (ec != std::errc() || ptr == text.data()) return say(reason, "is not a number"), std::nullopt;
    if (ptr != end) return say(reason, "is not a number (stray characters after it)"), std::nullopt;
    if (!std::isfinite(v)) return say(reason, "is not finite"), std::nullopt;
    if (!(v >= lo && v <= hi)) return say(reason, "is out of range " + rangeText(lo, hi)), std::nullopt;
    return v;
}

std::optional<std::uint64_t> parseUnsigned(std::string_view text, std::uint64_t lo, std::uint64_t hi,
                                           std::string* reason)
{
    if (!text.empty() && text.front() == '-') return say(reason, "is negative"), std::nullopt;
    if (std::string p = shapeProblem(text); !p.empty()) return say(reason, std::move(p)), std::nullopt;
    std::uint64_t v = 0;
    const char* end = text.data() + text.size();
    const auto [ptr, ec] = std::from_chars(text.data(), end, v, 10);
    if (ec == std::errc::result_out_of_range) return say(reason, "is too large"), std::nullopt;
    if (ec != std::errc() || ptr != end) return say(reason, "is not a whole number"), std::nullopt;
    if (v < lo || v > hi)
        return say(reason, "is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]"), std::nullopt;
    return v;
}

std::optional<std::uint64_t> parseUnsignedDecOrHex(std::string_view text, std::uint64_t lo, std::uint64_t hi,
                                                   std::string* reason)
{
    if (text.size() < 3 || text[0] != '0' || (text[1] != 'x' && text[1] != 'X'))
        return parseUnsigned(text, lo, hi, reason);
    std::uint64_t v = 0;
    const char* end = text.data() + text.size();
    const auto [ptr, ec] = std::from_chars(text.data() + 2, end, v, 16);
    if (ec == std::errc::result_out_of_range) return say(reason, "is too large"), std::nullopt;
    if (ec != std::errc() || ptr != end) return say(reason, "is not a hexadecimal number"), std::nullopt;
    if (v < lo || v > hi)
        return say(reason, "is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]"), std::nullopt;
    return v;
}

std::optional<std::int64_t> parseInteger(std::string_view text, std::int64_t lo, std::int64_t hi, std::string* reason)
{
    if (std::string p = shapeProblem(text); !p.empty()) return say(reason, std::move(p)), std::nullopt;
    std::int64_t v = 0;
    const char* end = text.data() + text.size();
    const auto [ptr, ec] = std::from_chars(text.data(), end, v, 10);
    if (ec == std::errc::result_out_of_range)
        return say(reason, "is out of the range of a 64-bit integer"), std::nullopt;
    if (ec != std::errc() || ptr != end) return say(reason, "is not a whole number"), std::nullopt;
    if (v < lo || v > hi)
        return say(reason, "is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]"), std::nullopt;
    return v;
}

std::string formatDecimal(double v)
{
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof(buf), v);
    return std::string(buf, r.ptr);
}

std::string formatDecimal(double v, int significant)
{
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof(buf), v, std::chars_format::general, significant);
    return std::string(buf, r.ptr);
}

std::string formatFixed(double v, int decimals)
{
    char buf[400];
    const auto r = std::to_chars(buf, buf + sizeof(buf), v, std::chars_format::fixed, decimals);
    if (r.ec != std::errc()) return formatDecimal(v);
    return std::string(buf, r.ptr);
}

std::string quoteToken(std::string_view token, std::size_t maxChars)
{
    static const char* hex = "0123456789abcdef";
    std::string out("'");
    std::size_t shown = 0;
    for (const char ch : token) {
        if (shown == maxChars) {
            out += "...";
            break;
        }
        const auto c = static_cast<unsigned char>(ch);
        if (c < 0x20 || c >= 0x7f || c == '\\' || c == '\'') {
            out += "\\x";
            out += hex[c >> 4];
            out += hex[c & 15];
        } else {
            out += ch;
        }
        ++shown;
    }
    out += "'";
    return out;
}

} // namespace ns

namespace ns {

std::size_t invalidUtf8At(std::string_view text)
{
    const auto* s = reinterpret_cast<const unsigned char*>(text.data());
    const std::size_t n = text.size();
    std::size_t i = 0;
    while (i < n) {
        const unsigned c = s[i];
        std::size_t len = 0;
        std::uint32_t cp = 0;
        if (c < 0x80) {
            ++i;
            continue;
        }
        if (c >= 0xC2 && c <= 0xDF)
            len = 2, cp = c & 0x1F;
        else if (c >= 0xE0 && c <= 0xEF)
            len = 3, cp = c & 0x0F;
        else if (c >= 0xF0 && c <= 0xF4)
            len = 4, cp = c & 0x07;
        else
            return i;
        if (i + len > n) return i;
        for (std::size_t k = 1; k < len; ++k) {
            if ((s[i + k] & 0xC0) != 0x80) return i;
            cp = (cp << 6) | (s[i + k] & 0x3F);
        }
        if ((len == 3 && cp < 0x800) || (len == 4 && (cp < 0x10000 || cp > 0x10FFFF)) || (cp >= 0xD800 && cp <= 0xDFFF))
            return i;
        i += len;
    }
    return std::string_view::npos;
}

} // namespace ns

namespace ns {
namespace {

/// v = (negative ? -1 : 1) x 0.d1 d2 ... dn x 10^point, n <= 12, no trailing zero digit.
struct TidyDecimal {
    bool negative = false;
    int count = 0;
    int point = 0;
    char digits[24] = {};
};

/// 10^k for k in [0, 22]: exact doubles.
constexpr double kExactPow10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                  1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

/// a x 10^k by exact powers of ten (at most two roundings), for k in [-22, 44].
double scaledByPow10(double a, int k)
{
    if (k < 0) return a / kExactPow10[-k];
    if (k <= 22) return a * kExactPow10[k];
    return a * kExactPow10[22] * kExactPow10[k - 22];
}

/// x < 10^6 as six digits, with leading zeros.
void writeSixDigits(char* out, std::uint32_t x)
{
    for (int i = 5; i >= 0; --i) {
        out[i] = static_cast<char>('0' + x % 10);
        x /= 10;
    }
}

/// The fast path of tidyDecimal: |v| in [1e-32, 1e33) scaled by 10^(11 - e) (10^e <= |v| <
/// 10^(e+1)) to y in [1e11, 1e12) and rounded to the nearest integer: the 12 digits. y carries at
/// most two roundings (relative 2.3e-16, under 3e-4 absolute), so where y is further than 1e-3
/// from a tie (x.5) its rounding is the rounding of the exact value; near a tie, or outside the
/// range, false (the caller takes the exact conversion).
bool scaledTidyDecimal(double v, TidyDecimal& d)
{
    const double a = std::fabs(v);
    if (!(a >= 1e-32 && a < 1e33)) return false;
    const int b = static_cast<int>(std::bit_cast<std::uint64_t>(a) >> 52) - 1023; // 2^b <= a: a is normal
    int e = (b * 1233) >> 12; // about log10(2^b) <= log10(a): the exponent or one off
    double y = scaledByPow10(a, 11 - e);
    if (y >= 1e12) y = scaledByPow10(a, 11 - ++e);
    if (y < 1e11) y = scaledByPow10(a, 11 - --e);
    auto m = static_cast<std::uint64_t>(y);             // floor: 0 < y < 1e13
    const double fraction = y - static_cast<double>(m); // exact: y < 2^52
    if (std::fabs(fraction - 0.5) < 1e-3) return false;
    m += fraction > 0.5 ? 1 : 0;
    if (m == 1'000'000'000'000) { // 999999999999.5 and above: 1 followed by zeros, one place more
        m /= 10;
        ++e;
    }
    if (m < 100'000'000'000 || m >= 1'000'000'000'000) return false;
    writeSixDigits(d.digits, static_cast<std::uint32_t>(m / 1'000'000)); // m is in [1e11, 1e12)
    writeSixDigits(d.digits + 6, static_cast<std::uint32_t>(m % 1'000'000));
    int n = 12;
    while (n > 1 && d.digits[n - 1] == '0')
        --n;
    d.negative = std::signbit(v);
    d.count = n;
    d.point = e + 1;
    return true;
}

/// The 12 significant digits of v (finite, non-zero), v rounded to 12 digits: scaledTidyDecimal
/// where it is sure, else from v's shortest digits S (n of them): n <= 12: S itself; n >= 14: S
/// rounded half up on digit 13 is v rounded (a 13-digit tie between S and v would be a shorter
/// form of v); n == 13: the fixed-precision conversion.
TidyDecimal tidyDecimal(double v)
{
    TidyDecimal d;
    if (scaledTidyDecimal(v, d)) return d;
    char buf[48];
    auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::scientific);
    const char* end = r.ptr;
    const char* e = std::find(static_cast<const char*>(buf), end, 'e');
    int n = 0;
    for (const char* c = buf; c < e; ++c) {
        if (*c == '-')
            d.negative = true;
        else if (*c != '.')
            d.digits[n++] = *c;
    }
    if (n == 13) { // the rounding of the 13th digit depends on v's exact value beyond S
        r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::scientific, 11);
        end = r.ptr;
        e = std::find(static_cast<const char*>(buf), end, 'e');
        n = 0;
        for (const char* c = buf; c < e; ++c)
            if (*c != '-' && *c != '.') d.digits[n++] = *c;
    }
    int exponent = 0;
    std::from_chars(e + (e[1] == '+' ? 2 : 1), end, exponent);
    d.point = exponent + 1;
    if (n > 12) {
        const bool up = d.digits[12] >= '5';
        n = 12;
        for (int i = 11; up && i >= 0; --i) {
            if (d.digits[i] != '9') {
                ++d.digits[i];
                break;
            }
            d.digits[i] = '0';
            if (i == 0) { // 999..9 rounded up: 1 followed by zeros, one decimal place more
                d.digits[0] = '1';
                ++d.point;
            }
        }
    }
    while (n > 1 && d.digits[n - 1] == '0')
        --n;
    d.count = n;
    return d;
}

/// nlohmann's format_buffer (dtoa_impl, min_exp -4, max_exp 15) for the digits of d.
char* formatLikeNlohmann(char* out, const TidyDecimal& d)
{
    if (d.negative) *out++ = '-';
    const int n = d.count, k = d.point;
    if (n <= k && k <= 15) { // digits, zeros, ".0"
        out = std::copy(d.digits, d.digits + n, out);
        out = std::fill_n(out, k - n, '0');
        *out++ = '.';
        *out++ = '0';
        return out;
    }
    if (0 < k && k <= 15) { // dig.its
        out = std::copy(d.digits, d.digits + k, out);
        *out++ = '.';
        return std::copy(d.digits + k, d.digits + n, out);
    }
    if (-4 < k && k <= 0) { // 0.000digits
        *out++ = '0';
        *out++ = '.';
        out = std::fill_n(out, -k, '0');
        return std::copy(d.digits, d.digits + n, out);
    }
    *out++ = d.digits[0]; // d[.igits]e+XX
    if (n > 1) {
        *out++ = '.';
        out = std::copy(d.digits + 1, d.digits + n, out);
    }
    *out++ = 'e';
    int x = k - 1;
    *out++ = x < 0 ? '-' : '+';
    x = x < 0 ? -x : x;
    if (x < 10) *out++ = '0';
    return std::to_chars(out, out + 4, x).ptr;
}

} // namespace

double tidy(double v)
{
    if (!std::isfinite(v) || v == 0.0) return v;
    const TidyDecimal d = tidyDecimal(v);
    char text[48];
    char* t = text;
    if (d.negative) *t++ = '-';
    t = std::copy(d.digits, d.digits + d.count, t);
    *t++ = 'e';
    t = std::to_chars(t, text + sizeof text, d.point - d.count).ptr;
    double out = v;
    const auto back = std::from_chars(text, t, out, std::chars_format::scientific);
    return back.ec == std::errc() ? out : v;
}

char* writeTidyJson(char* buf, double v)
{
    if (!std::isfinite(v)) return std::copy_n("null", 4, buf); // as nlohmann's dump() writes them
    if (v == 0.0) return std::signbit(v) ? std::copy_n("-0.0", 4, buf) : std::copy_n("0.0", 3, buf);
    return formatLikeNlohmann(buf, tidyDecimal(v));
}

} // namespace ns
