// `needlesteer session from-trace`: a session file rebuilt offline from candump traces of the
// console's buses, through the console's own decoders (hardware/rig/trace_session.hpp).
#include "app/cli/cmd_session_trace.hpp"

#include "app/cli/cli_common.hpp"
#include "core/config/config_file.hpp"
#include "hardware/can/candump_log.hpp"
#include "hardware/rig/rig_config.hpp"
#include "hardware/rig/trace_session.hpp"

#include <chrono>

namespace ns::cli {

namespace {

/// Time stamps out of order are counted in the session's summary note; say so here too.
void warnAboutTimes(CommandContext& ctx, const rig::TraceRebuildReport& r)
{
    const char* p = "needlesteer session from-trace: warning: ";
    if (r.nonMonotonic)
        ctx.err << p << r.nonMonotonic
                << " records go back in time within their trace file (the merge reorders them)\n";
    if (r.timeReversals)
        ctx.err << p << r.timeReversals << " records are earlier than the record before them on their bus\n";
    if (r.equalTimes) ctx.err << p << r.equalTimes << " SYNC frames have exactly the time of the SYNC before them\n";
    if (r.reversedCycles)
        ctx.err << p << r.reversedCycles
                << " SYNC periods start before the sample stored last; they are not in the session\n";
}

std::string notStartedReason(const rig::TraceRebuildReport& r)
{
    if (r.records == 0) return "the trace holds no frames";
    std::uint64_t syncs = 0;
    for (const auto& b : r.buses)
        syncs += b.syncs;
    return "no control cycle with every drive in operation enabled (" + std::to_string(r.records) + " records, " +
           std::to_string(syncs) + " SYNC frames, " + std::to_string(r.foreignInterface) +
           " on interfaces that are no configured bus)";
}

} // namespace

int runSessionFromTrace(CommandContext& ctx, const std::vector<std::string>& args)
{
    const Options o = parseOptions(args, {"--config", "--out", "--notes"}, {"--overwrite", "--ignore-direction"});
    if (o.positional.empty()) throw UsageError("usage: session from-trace TRACE [TRACE2 ...] --config FILE --out FILE");
    const auto out = o.value("--out");
    if (!out) throw UsageError("session from-trace: --out SESSION.db is required");
    const std::string configPath = o.value("--config").value_or(defaultConfigPath());
    // Read, parsed and validated whole (the rebuild's checks, first): refused with the field and reason.
    const rig::RigConfig rigConfig = valueOrRefuse(rig::loadRigConfig(configPath));
    const Json& config = rigConfig.root;
    rig::TraceSessionOptions so;
    so.outPath = *out;
    so.overwrite = o.has("--overwrite");
    so.useDirectionMarks = !o.has("--ignore-direction");
    so.configText = rigConfig.text;
    so.rigName = config.value("rig_name", std::string("unnamed rig"));
    so.operatorNotes = o.value("--notes").value_or("");
    so.protectedInputs = {configPath};
    const auto t0 = std::chrono::steady_clock::now();
    const Result<rig::TraceRebuildReport> rebuilt = rig::rebuildSessionFromTraces(o.positional, config, so);
    if (!rebuilt) {
        ctx.err << "needlesteer session from-trace: " << rebuilt.error().message() << "\n";
        return rebuilt.error().what == rig::kUnreadableTrace ? kExitUsage : kExitRefused;
    }
    const rig::TraceRebuildReport& r = *rebuilt;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    Json malformed = Json::object();
    for (std::size_t k = 0; k < canopen::kMalformedKindCount; ++k)
        malformed[canopen::toString(static_cast<canopen::MalformedKind>(k))] = r.malformed[k];
    Json buses = Json::array();
    for (const auto& b : r.buses)
        buses.push_back({{"bus", b.name}, {"interface", b.interface}, {"frames", b.frames}, {"syncs", b.syncs}});
    Json j = {{"file", *out},
              {"traces", o.positional},
              {"records", r.records},
              {"frames_in", r.framesIn},
              {"frames_out", r.framesOut},
              {"error_frames", r.errorFrames},
              {"foreign_interface", r.foreignInterface},
              {"buses", buses},
              {"malformed_total", r.malformedTotal},
              {"malformed", malformed},
              {"undecodable_console_frames", r.badOutputs},
              {"sync_mismatches", r.syncMismatch},
              {"missing_commands", r.missingCommands},
              {"non_monotonic_times", r.nonMonotonic},
              {"time_reversals", r.timeReversals},
              {"equal_times", r.equalTimes},
              {"reversed_cycles", r.reversedCycles},
              {"fast_sync_intervals", r.fastSyncs},
              {"activation_cycles", r.activationCycles},
              {"started", r.started},
              {"samples", r.samples},
              {"events", r.events},
              {"emcy_frames", r.emcyFrames},
              {"sdo_aborts", r.sdoAborts},
              {"heartbeat_losses", r.heartbeatLosses},
              {"boot_ups", r.bootUps},
              {"nmt_changes", r.nmtChanges},
              {"duration_s", tidy(r.duration)},
              {"max_sync_period_error_us", tidy(r.maxPeriodError * 1e6)},
              {"not_rebuilt", rig::channelsNotRebuilt()},
              {"elapsed_s", tidy(elapsed)}};
    ctx.out << j.dump(2) << "\n";
    ctx.out.flush();
    warnAboutTimes(ctx, r);
    if (!r.started) {
        ctx.err << "needlesteer session from-trace: no session written: " << notStartedReason(r) << "\n";
        return kExitRefused;
    }
    return kExitOk;
}

} // namespace ns::cli
