#include "app/cli/cli_common.hpp"

#include "app/cli/cli_numbers.hpp"
#include "core/config/config_file.hpp"
#include "core/config/config_paths.hpp"
#include "core/text/number_text.hpp"
#include "core/config/short_text.hpp"

#include <charconv>
#include <cmath>
#include <limits>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <istream>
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

Json loadConfigJson(const Options& options)
{
    const std::string path = options.value("--config").value_or(defaultConfigPath());
    return parseJsonText(readConfigText(path), path);
}

std::string numberText(double v)
{
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v); // shortest round-trip form, locale-free
    return std::string(buf, r.ptr);
}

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

std::optional<std::vector<double>> parseNumberLine(const std::string& line, const std::vector<std::string>& fieldNames)
{
    std::vector<double> values;
    std::size_t i = 0;
    const auto isBlank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; };
    const auto isDigit = [](char c) { return c >= '0' && c <= '9'; };
    while (i < line.size()) {
        if (isBlank(line[i]) || line[i] == ',') {
            // A comma right between two digits is a decimal comma in half of Europe: "10,5" would
            // silently become 10 and 5. Refused; "10, 5" or "10 5" separate two numbers.
            if (line[i] == ',' && i > 0 && i + 1 < line.size() && isDigit(line[i - 1]) && isDigit(line[i + 1])) {
                std::size_t s = i, e = i + 1;
                while (s > 0 && !isBlank(line[s - 1]) && line[s - 1] != ',')
                    --s;
                while (e < line.size() && !isBlank(line[e]) && line[e] != ',')
                    ++e;
                throw UsageError("field " + std::to_string(values.size()) + ": '" +
                                 shortText(std::string_view(line).substr(s, e - s), 32) +
                                 "' has a comma between digits: a decimal point is written '.', and numbers are "
                                 "separated by blanks or by a comma followed by a blank");
            }
            ++i;
            continue;
        }
        std::size_t e = i;
        while (e < line.size() && !isBlank(line[e]) && line[e] != ',')
            ++e;
        const std::string_view token = std::string_view(line).substr(i, e - i);
        if (values.empty() && token[0] == '#') return std::nullopt;
        const std::size_t index = values.size();
        const std::string field = "field " + std::to_string(index + 1) + " (" +
                                  (index < fieldNames.size() ? fieldNames[index] : std::string("extra")) + ")";
        values.push_back(parseNumberToken(token, field));
        i = e;
    }
    if (values.empty()) return std::nullopt;
    return values;
}

int forEachNumberLine(CommandContext& ctx, const std::string& command, const std::vector<std::string>& fieldNames,
                      std::size_t minFields,
                      const std::function<Json(const std::vector<double>&, std::size_t)>& handler)
{
    std::string line;
    std::size_t lineNo = 0;
    while (std::getline(ctx.in, line)) {
        ++lineNo;
        std::optional<std::vector<double>> values;
        try {
            values = parseNumberLine(line, fieldNames);
            if (!values) continue;
            if (values->size() < minFields || values->size() > fieldNames.size()) {
                std::string expect = std::to_string(minFields);
                if (fieldNames.size() != minFields) expect += " or " + std::to_string(fieldNames.size());
                std::string names;
                for (const auto& n : fieldNames)
                    names += (names.empty() ? "" : " ") + n;
                throw UsageError("expected " + expect + " numbers (" + names + "), found " +
                                 std::to_string(values->size()));
            }
            ctx.out << handler(*values, lineNo).dump() << "\n";
        } catch (const UsageError& e) {
            ctx.out.flush();
            ctx.err << "needlesteer " << command << ": line " << lineNo << ": " << e.what() << "\n";
            return kExitUsage;
        }
    }
    ctx.out.flush();
    return kExitOk;
}

double tidy(double v)
{
    if (!std::isfinite(v) || v == 0.0) return v;
    // Round to 12 significant digits through the decimal form, so the JSON shows short numbers
    // (locale-independently both ways).
    return parseDecimal(formatDecimal(v, 12), -HUGE_VAL, HUGE_VAL).value_or(v);
}

} // namespace ns::cli
