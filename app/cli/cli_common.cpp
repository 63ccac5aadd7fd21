#include "app/cli/cli_common.hpp"

#include "app/cli/cli_numbers.hpp"
#include "app/scenario/scenario.hpp"
#include "core/config/config_file.hpp"
#include "core/config/config_paths.hpp"
#include "core/config/short_text.hpp"
#include "core/text/number_text.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <istream>
#include <limits>
#include <ostream>
#include <sstream>
#include <unistd.h>

namespace ns::cli {

std::optional<std::string> Options::value(const std::string& name) const
{
    auto it = values.find(name);
    if (it == values.end() || it->second.empty()) return std::nullopt;
    return it->second.back();
}

std::vector<std::string> Options::all(const std::string& name) const
{
    auto it = values.find(name);
    return it == values.end() ? std::vector<std::string>{} : it->second;
}

Options parseOptions(const std::vector<std::string>& args, const std::set<std::string>& valueOptions,
                     const std::set<std::string>& flagOptions)
{
    Options o;
    for (std::size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        if (a.rfind("--", 0) == 0) {
            std::string name = a, inlineValue;
            bool hasInline = false;
            if (auto eq = a.find('='); eq != std::string::npos) {
                name = a.substr(0, eq);
                inlineValue = a.substr(eq + 1);
                hasInline = true;
            }
            if (valueOptions.count(name)) {
                if (hasInline) {
                    o.values[name].push_back(inlineValue);
                } else {
                    if (i + 1 >= args.size()) throw UsageError("option " + name + " needs a value");
                    o.values[name].push_back(args[++i]);
                }
            } else if (flagOptions.count(name) && !hasInline) {
                o.flags.insert(name);
            } else {
                throw UsageError("unknown option '" + a + "'");
            }
        } else {
            o.positional.push_back(a);
        }
    }
    return o;
}

std::string defaultConfigPath()
{
    return defaultRigConfigPath();
}

Result<Json> loadConfigJson(const Options& options)
{
    const std::string path = options.value("--config").value_or(defaultConfigPath());
    Result<std::string> text = readConfigText(path);
    if (!text) return text.error();
    return parseJsonText(*text, path);
}

std::string numberText(double v)
{
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v); // shortest round-trip form, locale-free
    return std::string(buf, r.ptr);
}

namespace {

/// The fast path of parseNumberToken: true with the value when the token is a plain decimal the
/// strict parser accepts (it then gives the same value); false: parseNumberToken says why.
bool plainNumber(std::string_view token, double& v)
{
    const char* first = token.data() + (token.starts_with('+') ? 1 : 0);
    const char* last = token.data() + token.size();
    const auto [end, ec] = std::from_chars(first, last, v, std::chars_format::general);
    return ec == std::errc() && end == last && first != last && std::isfinite(v) &&
           (v == 0 || std::fabs(v) >= std::numeric_limits<double>::min());
}

std::string fieldName(std::size_t index, const std::vector<std::string>& fieldNames)
{
    return "field " + std::to_string(index + 1) + " (" +
           (index < fieldNames.size() ? fieldNames[index] : std::string("extra")) + ")";
}

} // namespace

double parseNumberToken(std::string_view token, const std::string& field)
{
    const std::string quoted = "'" + shortText(token, 32) + "'";
    if (token.find('\0') != std::string_view::npos) throw UsageError(field + ": " + quoted + " contains a NUL byte");
    const bool sign = !token.empty() && (token[0] == '-' || token[0] == '+');
    const std::string_view body = token.substr(sign ? 1 : 0);
    if (body.size() > 1 && body[0] == '0' && (body[1] == 'x' || body[1] == 'X'))
        throw UsageError(field + ": " + quoted + " is hexadecimal; numbers are decimal (e.g. 16 or 1.5e3)");
    double v = 0;
    // from_chars does not take a leading '+'; it is accepted as the C parser did.
    const char* first = token.data() + (token.starts_with('+') ? 1 : 0);
    const char* last = token.data() + token.size();
    const auto [end, ec] = std::from_chars(first, last, v, std::chars_format::general);
    if (ec == std::errc::result_out_of_range) {
        // The digits are a number, only not one a double holds: say which way it misses.
        const bool tiny = body.find_first_of("eE") != std::string_view::npos &&
                          body.substr(body.find_first_of("eE") + 1).starts_with('-');
        throw UsageError(field + ": " + quoted +
                         (tiny ? " is too small for a double (below 2.2e-308); write 0"
                               : " is too large for a double (beyond 1.8e308)"));
    }
    if (ec != std::errc() || end != last || first == last) throw UsageError(field + ": " + quoted + " is not a number");
    if (!std::isfinite(v)) throw UsageError(field + ": " + quoted + " is not finite");
    // A subnormal (4e-320) parses without a range error here, but carries almost no precision.
    if (v != 0 && std::fabs(v) < std::numeric_limits<double>::min())
        throw UsageError(field + ": " + quoted + " is too small for a double (below 2.2e-308); write 0");
    return v;
}

std::size_t scanNumberLine(std::string_view line, const std::vector<std::string>& fieldNames, std::span<double> out)
{
    std::size_t count = 0, i = 0;
    const auto isBlank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; };
    const auto isDigit = [](char c) { return c >= '0' && c <= '9'; };
    const auto isSeparator = [&](char c) { return isBlank(c) || c == ','; };
    while (i < line.size()) {
        if (isSeparator(line[i])) {
            // A comma right between two digits is a decimal comma in half of Europe: "10,5" would
            // silently become 10 and 5. Refused; "10, 5" or "10 5" separate two numbers.
            if (line[i] == ',' && i > 0 && i + 1 < line.size() && isDigit(line[i - 1]) && isDigit(line[i + 1])) {
                std::size_t s = i, e = i + 1;
                while (s > 0 && !isSeparator(line[s - 1]))
                    --s;
                while (e < line.size() && !isSeparator(line[e]))
                    ++e;
                throw UsageError("field " + std::to_string(count) + ": '" + shortText(line.substr(s, e - s), 32) +
                                 "' has a comma between digits: a decimal point is written '.', and numbers are "
                                 "separated by blanks or by a comma followed by a blank");
            }
            ++i;
            continue;
        }
        std::size_t e = i;
        while (e < line.size() && !isSeparator(line[e]))
            ++e;
        const std::string_view token = line.substr(i, e - i);
        if (count == 0 && token[0] == '#') return kNoNumbers;
        double v = 0;
        if (!plainNumber(token, v)) v = parseNumberToken(token, fieldName(count, fieldNames));
        if (count < out.size()) out[count] = v;
        ++count;
        i = e;
    }
    return count == 0 ? kNoNumbers : count;
}

std::optional<std::vector<double>> parseNumberLine(const std::string& line, const std::vector<std::string>& fieldNames)
{
    // Two passes only for a line longer than the fields: the first counts, the second keeps all.
    std::vector<double> values(fieldNames.size());
    std::size_t n = scanNumberLine(line, fieldNames, values);
    if (n == kNoNumbers) return std::nullopt;
    if (n > values.size()) {
        values.resize(n);
        scanNumberLine(line, fieldNames, values);
    }
    values.resize(n);
    return values;
}

void checkFieldCount(std::size_t found, std::size_t minFields, const std::vector<std::string>& fieldNames)
{
    if (found >= minFields && found <= fieldNames.size()) return;
    std::string expect = std::to_string(minFields);
    if (fieldNames.size() != minFields) expect += " or " + std::to_string(fieldNames.size());
    std::string names;
    for (const auto& n : fieldNames)
        names += (names.empty() ? "" : " ") + n;
    throw UsageError("expected " + expect + " numbers (" + names + "), found " + std::to_string(found));
}

int forEachLine(CommandContext& ctx, const std::string& command,
                const std::function<void(std::string_view, std::size_t, std::string&)>& handler)
{
    std::string line, out;
    std::size_t lineNo = 0;
    while (std::getline(ctx.in, line)) {
        ++lineNo;
        try {
            handler(line, lineNo, out);
        } catch (const UsageError& e) { // a malformed input line: named with its number, the batch stops
            ctx.out.flush();
            ctx.err << "needlesteer " << command << ": line " << lineNo << ": " << e.what() << "\n";
            return kExitUsage;
        }
        // Each line's answer goes out as it is made (the stream buffers it as before).
        ctx.out.write(out.data(), static_cast<std::streamsize>(out.size()));
        out.clear();
    }
    ctx.out.flush();
    return kExitOk;
}

int forEachNumberLine(CommandContext& ctx, const std::string& command, const std::vector<std::string>& fieldNames,
                      std::size_t minFields,
                      const std::function<Json(const std::vector<double>&, std::size_t)>& handler)
{
    return forEachLine(ctx, command, [&](std::string_view line, std::size_t lineNo, std::string& out) {
        const auto values = parseNumberLine(std::string(line), fieldNames);
        if (!values) return;
        checkFieldCount(values->size(), minFields, fieldNames);
        out += handler(*values, lineNo).dump();
        out += '\n';
    });
}

void appendJsonNumber(std::string& out, double v)
{
    if (!std::isfinite(v)) {
        out += "null"; // as nlohmann's dump() writes a NaN or an infinity
        return;
    }
    char buf[64];
    char* end = nlohmann::detail::to_chars(buf, buf + sizeof buf, v);
    out.append(buf, end);
}

void appendTidyJsonNumber(std::string& out, double v)
{
    char buf[40];
    out.append(buf, writeTidyJson(buf, v));
}

} // namespace ns::cli
