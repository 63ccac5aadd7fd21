// needlesteer: the headless command-line tool (kinematics queries, rig checks, scenarios, ...).
#include "app/cli/command.hpp"

#include <algorithm>
#include <iostream>

namespace ns::cli {
std::vector<Command>& registry()
{
    static std::vector<Command> commands;
    return commands;
}
} // namespace ns::cli

namespace {

void printUsage(std::ostream& os)
{
    auto cmds = ns::cli::registry();
    std::sort(cmds.begin(), cmds.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
    os << "usage: needlesteer COMMAND [OPTIONS]\n\n"
          "Headless tool of the NeedleSteer console. Degrees and millimetres on this interface;\n"
          "one case per input line, one JSON object per output line.\n\nCommands:\n";
    for (const auto& c : cmds) {
        os << "  " << c.name << std::string(c.name.size() < 16 ? 16 - c.name.size() : 1, ' ') << c.summary << "\n";
    }
    os << "\nOptions: --help, --version. `needlesteer COMMAND --help` explains a command.\n";
}

} // namespace

int main(int argc, char** argv)
{
    std::vector<std::string> args(argv + 1, argv + argc);
    if (args.empty()) {
        printUsage(std::cerr);
        return ns::cli::kExitUsage;
    }
    if (args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
        printUsage(std::cout);
        return ns::cli::kExitOk;
    }
    if (args[0] == "--version") {
        std::cout << "needlesteer " << NEEDLESTEER_VERSION << "\n";
        return ns::cli::kExitOk;
    }
    const auto& cmds = ns::cli::registry();
    auto it = std::find_if(cmds.begin(), cmds.end(), [&](const auto& c) { return c.name == args[0]; });
    if (it == cmds.end()) {
        std::cerr << "needlesteer: unknown command '" << args[0] << "' (see needlesteer --help)\n";
        return ns::cli::kExitUsage;
    }
    std::vector<std::string> rest(args.begin() + 1, args.end());
    if (std::find(rest.begin(), rest.end(), "--help") != rest.end()) {
        std::cout << it->help;
        return ns::cli::kExitOk;
    }
    ns::cli::CommandContext ctx{rest, std::cin, std::cout, std::cerr};
    try {
        return it->run(ctx);
    } catch (const std::exception& e) {
        // The commands' way out (UsageError; InputRefused: an ns::Error, cli_common.hpp) and the
        // rest (the scenario library's refusals, no memory): named with the command, not a crash.
        std::cerr << "needlesteer " << it->name << ": " << e.what() << "\n";
        return ns::cli::kExitUsage;
    }
}
