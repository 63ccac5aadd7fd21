#include "app/cli/cli_common.hpp"

#include "core/config/config_file.hpp"
#include "core/config/config_paths.hpp"
#include "core/text/number_text.hpp"

#include <cmath>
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

std::optional<std::vector<double>> parseNumberLine(const std::string& line, const std::vector<std::string>& fieldNames)
{
    std::string s = line;
    for (char& c : s)
        if (c == ',' || c == '\t' || c == '\r') c = ' ';
    std::istringstream is(s);
    std::vector<double> values;
    std::string token;
    while (is >> token) {
        if (values.empty() && token[0] == '#') return std::nullopt;
        const std::size_t index = values.size();
        const std::string field = index < fieldNames.size() ? fieldNames[index] : "extra";
        char* end = nullptr;
        errno = 0;
        const double v = std::strtod(token.c_str(), &end);
        if (end == token.c_str() || *end != '\0' || errno == ERANGE) {
            throw UsageError("field " + std::to_string(index + 1) + " (" + field + "): '" + token +
                             "' is not a number");
        }
        if (!std::isfinite(v)) {
            throw UsageError("field " + std::to_string(index + 1) + " (" + field + "): '" + token + "' is not finite");
        }
        values.push_back(v);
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
