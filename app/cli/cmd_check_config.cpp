// needlesteer check-config: validates the rig configuration and checks every CAN bus's load.
#include "app/cli/cli_common.hpp"
#include "hardware/can/bus_load.hpp"
#include "hardware/can/can_config.hpp"
#include "hardware/rig/rig_config.hpp"

#include <cmath>
#include <cstdio>
#include <ostream>

namespace ns::cli {

namespace {

std::string fmt(const char* format, double v)
{
    char buf[64];
    std::snprintf(buf, sizeof buf, format, v);
    return buf;
}

std::string rateText(double bps)
{
    if (bps >= 1e6) return fmt("%g Mbit/s", bps / 1e6);
    return fmt("%g kbit/s", bps / 1e3);
}

std::string busDescription(const can::BusLoad& l)
{
    return l.fd ? "CAN FD, " + rateText(l.nominalBitrateBps) + " / " + rateText(l.dataBitrateBps) + " data"
                : "classic CAN, " + rateText(l.nominalBitrateBps);
}

std::string refusal(const can::BusLoad& l)
{
    std::string s = "bus '" + l.bus + "' load " + fmt("%.1f", l.load * 100) + " % exceeds " +
                    fmt("%.0f", l.limit * 100) + " % (by " + fmt("%.1f", (l.load - l.limit) * 100) +
                    " points) at period " + fmt("%.0f", l.periodS * 1e6) + " us";
    if (std::isfinite(l.minPeriodS))
        s += "; it fits from a period of " + fmt("%.0f", std::ceil(l.minPeriodS * 1e6)) + " us";
    return s;
}

long long parsePeriodUs(const std::string& text)
{
    std::size_t pos = 0;
    long long v = 0;
    try {
        v = std::stoll(text, &pos, 10);
    } catch (...) { // std::stoll's invalid_argument / out_of_range: refused below as any bad period
        pos = 0;
    }
    if (pos == 0 || pos != text.size() || v < 100 || v > 100000) {
        throw UsageError("--period-us: '" + text + "' is not an integer number of microseconds in [100, 100000]");
    }
    return v;
}

Json busesJson(const std::vector<can::BusLoad>& loads)
{
    Json buses = Json::array();
    for (const auto& l : loads) {
        Json items = Json::array();
        for (const auto& it : l.items) {
            items.push_back({{"what", it.what},
                             {"frames_per_cycle", tidy(it.framesPerCycle)},
                             {"payload_bytes", it.payloadBytes},
                             {"fd", it.fd},
                             {"frame_time_us", tidy(it.frameTimeS * 1e6)},
                             {"time_per_cycle_us", tidy(it.timePerCycleS * 1e6)}});
        }
        buses.push_back({{"name", l.bus},
                         {"fd", l.fd},
                         {"nominal_bitrate_bps", l.nominalBitrateBps},
                         {"data_bitrate_bps", l.dataBitrateBps},
                         {"nodes", l.nodes},
                         {"busy_us_per_cycle", tidy(l.busyTimePerCycleS * 1e6)},
                         {"load_percent", tidy(l.load * 100)},
                         {"min_period_us", std::isfinite(l.minPeriodS) ? Json(tidy(l.minPeriodS * 1e6)) : Json()},
                         {"ok", l.withinLimit()},
                         {"items", items}});
    }
    return buses;
}

/// The human-readable report (without --json).
void printLoads(std::ostream& out, const std::vector<can::BusLoad>& loads, const std::string& path,
                const std::string& rigName, std::optional<double> period, double configuredPeriod, bool ok)
{
    out << "configuration " << path;
    if (!rigName.empty()) out << " (" << rigName << ")";
    out << "\ncontrol period " << fmt("%.0f", (period ? *period : configuredPeriod) * 1e6) << " us";
    if (period) out << " (configured " << fmt("%.0f", configuredPeriod * 1e6) << " us)";
    out << ", bus load limit " << fmt("%.0f", can::kMaxBusLoad * 100) << " %\n";
    for (const auto& l : loads) {
        out << "bus '" << l.bus << "' (" << busDescription(l) << "), " << l.nodes << " nodes: load "
            << fmt("%.1f", l.load * 100) << " % (" << fmt("%.1f", l.busyTimePerCycleS * 1e6) << " us per cycle) "
            << (l.withinLimit() ? "ok" : "REFUSED") << "\n";
        for (const auto& it : l.items) {
            char line[160];
            std::snprintf(line, sizeof line, "  %-18s %7.3f x %u B %-8s %6.1f us each  %7.1f us per cycle\n",
                          it.what.c_str(), it.framesPerCycle, it.payloadBytes, it.fd ? "FD+BRS" : "classic",
                          it.frameTimeS * 1e6, it.timePerCycleS * 1e6);
            out << line;
        }
        if (std::isfinite(l.minPeriodS))
            out << "  fits the limit from a period of " << fmt("%.0f", std::ceil(l.minPeriodS * 1e6)) << " us\n";
    }
    out << (ok ? "configuration accepted\n" : "configuration refused\n");
}

int run(CommandContext& ctx)
{
    const Options o = parseOptions(ctx.args, {"--config", "--period-us"}, {"--json"});
    if (!o.positional.empty()) throw UsageError("unexpected argument '" + o.positional.front() + "'");
    const bool json = o.has("--json");
    std::optional<double> period;
    if (auto p = o.value("--period-us")) period = static_cast<double>(parsePeriodUs(*p)) * 1e-6;
    const std::string path = o.value("--config").value_or(defaultConfigPath());

    rig::RigConfigCheck check;
    std::string rigName;
    Error problem;
    if (Result<Json> root = loadConfigJson(o); !root) { // reading and parsing the file
        problem = root.error();
    } else {
        auto checked = rig::validateRigConfig(*root); // the same checks the stack runs
        if (checked)
            check = std::move(checked).value();
        else
            problem = checked.error();
        if (root->contains("rig_name") && (*root)["rig_name"].is_string())
            rigName = (*root)["rig_name"].get<std::string>();
    }
    if (!problem.what.empty() || !problem.why.empty()) {
        if (json) {
            ctx.out << Json{{"config", path},
                            {"ok", false},
                            {"error", {{"field", problem.what}, {"reason", problem.why}}}}
                           .dump()
                    << "\n";
        }
        const std::string message = problem.message();
        ctx.err << "needlesteer check-config: invalid configuration: " << message;
        if (message.find(path) == std::string::npos) ctx.err << " (in " << path << ")";
        ctx.err << "\n";
        return kExitRefused;
    }

    const auto loads = can::computeBusLoads(check.can, period);
    bool ok = true;
    for (const auto& l : loads)
        ok = ok && l.withinLimit();
    if (json) {
        ctx.out << Json{{"config", path},
                        {"rig_name", rigName},
                        {"period_us", tidy((period ? *period : check.can.periodS) * 1e6)},
                        {"configured_period_us", tidy(check.can.periodS * 1e6)},
                        {"limit_percent", tidy(can::kMaxBusLoad * 100)},
                        {"ok", ok},
                        {"buses", busesJson(loads)}}
                       .dump()
                << "\n";
    } else {
        printLoads(ctx.out, loads, path, rigName, period, check.can.periodS, ok);
    }
    ctx.out.flush();
    for (const auto& l : loads) {
        if (!l.withinLimit()) ctx.err << "needlesteer check-config: " << refusal(l) << "\n";
    }
    return ok ? kExitOk : kExitRefused;
}

const CommandRegistration registration{
    Command{"check-config", "validate the rig configuration and check each CAN bus's load",
            "usage: needlesteer check-config [--config FILE] [--period-us N] [--json]\n\n"
            "Validates the rig configuration (default: the shipped default-rig.json) and computes the\n"
            "load of every CAN bus per control cycle: SYNC, one RPDO per drive, one TPDO per node, and the\n"
            "heartbeats averaged per cycle, with worst-case bit stuffing, at the configured bit rates.\n"
            "A bus above 80 % load refuses the configuration.\n\n"
            "  --config FILE    configuration file to check\n"
            "  --period-us N    check at another control period (microseconds, 100..100000)\n"
            "  --json           one JSON object on standard output instead of the table\n\n"
            "Exit status: 0 accepted; 1 refused (a bus over the limit, or an invalid configuration,\n"
            "named on standard error); 2 usage error.\n",
            run}};

} // namespace
} // namespace ns::cli
