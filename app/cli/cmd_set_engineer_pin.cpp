// needlesteer set-engineer-pin: stores a new engineer PIN (hashed) in a rig configuration file.
#include "app/cli/cli_common.hpp"
#include "core/config/config_file.hpp"
#include "core/config/engineer_config.hpp"
#include "hardware/rig/rig_config.hpp"

#include <cstdlib>
#include <istream>
#include <ostream>

namespace ns::cli {
namespace {

std::string whoAmI(const Options& o)
{
    if (auto v = o.value("--operator")) return *v;
    const char* user = std::getenv("USER");
    return user && *user ? user : "unknown";
}

/// The new entry for `pin` written into the file at `path`, audited; the file written is one the
/// loaders accept, and its stored PIN verifies.
Status storePin(const std::string& path, const std::string& pin, std::uint32_t iterations, const std::string& who)
{
    const Result<std::string> text = readConfigText(path);
    if (!text) return text.error();
    const Result<Json> before = parseJsonText(*text, path);
    if (!before) return before.error();
    if (!before->is_object()) return Error{"(root)", "expected a JSON object"};
    const Result<EngineerConfig> entry = EngineerConfig::forPin(pin, randomSalt(), iterations);
    if (!entry) return entry.error();
    const Json oldEntry = before->contains("engineer") ? (*before)["engineer"] : Json();
    const std::vector<ConfigChange> changes{{"engineer", oldEntry, entry->toJson()}};
    const Result<std::string> updated = applyChangesToText(*text, changes, path);
    if (!updated) return updated.error();
    const Result<Json> after = parseJsonText(*updated, path);
    if (!after) return after.error();
    const auto check = rig::validateRigConfig(*after); // the file written is one the loaders accept
    if (!check) return check.error();
    if (!check->engineer || !check->engineer->verifyPin(pin))
        return Error{"engineer", "the stored PIN does not verify"};
    // The audit log names the change, never the PIN: old and new hash entries. It is written
    // before the new file is put in force: a change that cannot be audited is not made.
    return saveConfigWithAudit(path, *updated,
                               auditLines(who, isoUtc(std::chrono::system_clock::now()), path, changes));
}

int run(CommandContext& ctx)
{
    const Options o = parseOptions(ctx.args, {"--config", "--operator", "--iterations"}, {});
    if (!o.positional.empty()) throw UsageError("unexpected argument '" + o.positional.front() + "'");
    const auto path = o.value("--config");
    if (!path) throw UsageError("--config FILE is required (the configuration file to write the PIN into)");
    std::uint32_t iterations = EngineerConfig::kDefaultIterations;
    if (auto it = o.value("--iterations")) {
        char* end = nullptr;
        const long long v = std::strtoll(it->c_str(), &end, 10);
        if (it->empty() || *end != '\0' || v < EngineerConfig::kMinIterations || v > EngineerConfig::kMaxIterations)
            throw UsageError("--iterations: '" + *it + "' is not an integer in [1000, 10000000]");
        iterations = static_cast<std::uint32_t>(v);
    }

    std::string pin;
    if (!std::getline(ctx.in, pin)) {
        ctx.err << "needlesteer set-engineer-pin: no PIN on standard input\n";
        return kExitUsage;
    }
    while (!pin.empty() && (pin.back() == '\r' || pin.back() == ' '))
        pin.pop_back();
    if (const std::string problem = pinProblem(pin); !problem.empty()) {
        ctx.err << "needlesteer set-engineer-pin: refused: " << problem << "\n";
        return kExitRefused;
    }

    if (const Status stored = storePin(*path, pin, iterations, whoAmI(o)); !stored) {
        ctx.err << "needlesteer set-engineer-pin: " << stored.error().message() << "\n";
        return kExitRefused;
    }
    ctx.out << "engineer PIN set in " << *path << " (PBKDF2-HMAC-SHA256, " << iterations
            << " iterations; previous file kept as " << *path << ".bak)\n";
    return kExitOk;
}

const CommandRegistration registration{
    Command{"set-engineer-pin", "store a new engineer PIN (hashed) in a rig configuration",
            "usage: needlesteer set-engineer-pin --config FILE [--operator NAME] [--iterations N] < pin.txt\n\n"
            "Reads the new PIN from the first line of standard input (4..12 digits), stores its\n"
            "PBKDF2-HMAC-SHA256 hash with a fresh random salt as the configuration's \"engineer\"\n"
            "section, and writes the file atomically (the previous file kept as FILE.bak; permissions kept;\n"
            "a symlink FILE stays a symlink, its target is rewritten). The change is appended to\n"
            "FILE.audit.jsonl before the new file is put in force (who: --operator or $USER; the PIN\n"
            "itself is never stored); when the audit cannot be written nothing changes.\n\n"
            "  --config FILE     configuration file to update (required)\n"
            "  --operator NAME   who is changing the PIN, for the audit log (default $USER)\n"
            "  --iterations N    PBKDF2 iterations (default 50000, 1000..10000000)\n\n"
            "Exit status: 0 stored; 1 refused (PIN too short or not digits, invalid configuration);\n"
            "2 usage error.\n",
            run}};

} // namespace
} // namespace ns::cli
