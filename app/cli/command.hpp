#pragma once
// Subcommands of the `needlesteer` tool register themselves here (one file per group).
#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

namespace ns::cli {

struct CommandContext {
    std::vector<std::string> args; ///< arguments after the subcommand name
    std::istream& in;
    std::ostream& out;
    std::ostream& err;
};

using CommandFn = std::function<int(CommandContext&)>;

struct Command {
    std::string name;
    std::string summary; ///< one line for `needlesteer --help`
    std::string help;    ///< full text for `needlesteer NAME --help`
    CommandFn run;
};

std::vector<Command>& registry();

struct CommandRegistration {
    explicit CommandRegistration(Command c) { registry().push_back(std::move(c)); }
};

/// Exit codes: 0 ok, 1 a case failed or a check refused, 2 usage / malformed input.
constexpr int kExitOk = 0;
constexpr int kExitRefused = 1;
constexpr int kExitUsage = 2;

} // namespace ns::cli
