#pragma once
// Shared plumbing of the batch subcommands: options, the rig configuration, numeric input lines.
#include "app/cli/command.hpp"
#include "core/config/config_error.hpp"
#include "core/config/json_reader.hpp"
#include "core/text/number_text.hpp"
#include "core/text/result.hpp"

#include <functional>
#include <map>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace ns::cli {

/// Parsed `--name value` / `--flag` options. Unknown options throw UsageError naming them.
struct Options {
    std::map<std::string, std::vector<std::string>> values; ///< repeatable options keep every value
    std::set<std::string> flags;
    std::vector<std::string> positional;

    bool has(const std::string& name) const { return values.count(name) || flags.count(name); }
    std::optional<std::string> value(const std::string& name) const;
    std::vector<std::string> all(const std::string& name) const;
};

class UsageError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// valueOptions take one argument ("--config FILE"); flagOptions take none ("--json").
Options parseOptions(const std::vector<std::string>& args, const std::set<std::string>& valueOptions,
                     const std::set<std::string>& flagOptions);

/// The shipped default configuration (installed share dir, else the source tree's resources/).
std::string defaultConfigPath();
/// Reads and parses the configuration file (`--config` or the default); an Error naming the
/// file and the reason when it cannot be read or is not JSON.
Result<Json> loadConfigJson(const Options& options);

/// A configuration (or an input file) the command cannot use: main prints "needlesteer CMD:
/// WHAT: WHY" and exits with kExitUsage, as for any other refused input.
class InputRefused : public std::runtime_error {
public:
    explicit InputRefused(const Error& e) : std::runtime_error(e.message()) {}
};

/// The value, or InputRefused with the Error (the commands' own way out to main).
template <class T> T valueOrRefuse(Result<T> r)
{
    if (!r) throw InputRefused(r.error());
    return std::move(r).value();
}

/// A configuration section read by its reader (SlaveGeometry::fromJson, ...): the value, or
/// InputRefused with the field and the reason (configResult, core/config/config_error.hpp).
template <class F> auto sectionOrRefuse(F&& read)
{
    return valueOrRefuse(configResult(std::forward<F>(read)));
}

/// A numeric input line: blank/comma-separated, "10,5" (a comma between digits) refused. Empty lines and lines starting
/// with '#' yield std::nullopt. A malformed token throws UsageError naming the field (1-based).
std::optional<std::vector<double>> parseNumberLine(const std::string& line, const std::vector<std::string>& fieldNames);

/// scanNumberLine's answer for an empty or comment line.
constexpr std::size_t kNoNumbers = static_cast<std::size_t>(-1);
/// parseNumberLine without allocating: the numbers of the line into `out` (those beyond its size
/// are parsed and counted, not kept); the count, or kNoNumbers. The same errors as parseNumberLine.
std::size_t scanNumberLine(std::string_view line, const std::vector<std::string>& fieldNames, std::span<double> out);
/// UsageError "expected MIN or MAX numbers (NAMES), found N" unless minFields <= found <= fieldNames.size().
void checkFieldCount(std::size_t found, std::size_t minFields, const std::vector<std::string>& fieldNames);

/// Runs handler on every line of `in` (its number from 1); the handler appends its answer to
/// `out`, which goes to ctx.out after each line. A UsageError ends the run: "needlesteer CMD:
/// line N: ..." on err, kExitUsage.
int forEachLine(CommandContext& ctx, const std::string& command,
                const std::function<void(std::string_view line, std::size_t lineNo, std::string& out)>& handler);

/// Runs handler on every numeric line of `in`. Input errors are reported as
/// "needlesteer CMD: line N: ..." on err and end the run with kExitUsage; the handler returns
/// one JSON object per line. minFields/maxFields bound the count of numbers on a line.
int forEachNumberLine(CommandContext& ctx, const std::string& command, const std::vector<std::string>& fieldNames,
                      std::size_t minFields,
                      const std::function<Json(const std::vector<double>&, std::size_t lineNo)>& handler);

/// Values are rounded for output by ns::tidy (12 significant digits; core/text/number_text.hpp).
using ns::tidy;

} // namespace ns::cli
