// `needlesteer session info|export|synth|from-trace`: summaries, CSV export and synthetic recordings of
// session files. Degrees, millimetres and microseconds at this edge; SI inside the files.
#include "app/cli/cli_common.hpp"
#include "app/cli/cli_options.hpp"
#include "app/cli/cmd_session_trace.hpp"
#include "core/config/config_file.hpp"
#include "core/session/recorder.hpp"
#include "core/session/sample_codec.hpp"
#include "core/session/session_notes.hpp"
#include "core/session/session_reader.hpp"
#include "core/session/session_summary.hpp"
#include "core/session/synthetic_session.hpp"
#include "core/text/number_text.hpp"
#include "core/text/output_path.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <sstream>
#include <thread>

namespace ns::cli {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

struct EdgeUnit {
    const char* suffix;
    double scale;
};

EdgeUnit edgeUnit(ChannelKind kind)
{
    switch (kind) {
    case ChannelKind::Time: return {"_s", 1};
    case ChannelKind::Angle: return {"_deg", kRadToDeg};
    case ChannelKind::Length: return {"_mm", 1e3};
    case ChannelKind::Force: return {"_n", 1};
    case ChannelKind::Torque: return {"_nm", 1};
    case ChannelKind::Duration: return {"_us", 1e6};
    case ChannelKind::Residual: return {"_rad", 1};
    case ChannelKind::Integer: return {"", 1};
    }
    return {"", 1};
}

std::string csvQuote(const std::string& s)
{
    std::string out = "\"";
    for (char c : s) {
        if (c == '"') out += '"';
        out += c;
    }
    return out + "\"";
}

void putNumber(std::ostream& os, double v)
{
    if (std::isnan(v)) {
        os << "nan";
        return;
    }
    os << formatDecimal(v, 10);
}

std::string eventValueName(SessionEventKind kind, std::uint8_t v)
{
    if (kind == SessionEventKind::StateTransition) return toString(static_cast<SafetyState>(v));
    if (kind == SessionEventKind::ProcedureStep) return toString(static_cast<ProcedureStep>(v));
    return std::to_string(v);
}

/// The navigation link's notes (app/console's SessionRecording::recordNavigation): each plan
/// received over OpenIGTLink and the clinician's decision, "navigation link #N KIND ...".
Json navigationLinkJson(const SessionReader& reader)
{
    Json out = Json::array();
    for (const SessionEvent& e : reader.events())
        if (e.kind == SessionEventKind::Note && std::string_view(e.reason).starts_with("navigation link "))
            out.push_back({{"time_s", tidy(e.time)}, {"text", std::string(e.reason + 16)}});
    return out;
}

Result<Json> sessionInfoJson(const SessionReader& reader, bool verify)
{
    const SessionInfo& info = reader.info();
    const Result<SessionSummary> summary = summarizeSession(reader);
    if (!summary) return summary.error();
    const SessionSummary& sum = *summary;
    Json j;
    j["file"] = reader.path();
    j["schema_version"] = info.schemaVersion;
    j["software_version"] = info.softwareVersion;
    j["rig_name"] = info.rigName;
    j["start_time_utc"] = info.startTimeUtc;
    j["end_state"] = info.endState;
    if (info.endState == "recording") {
        j["note"] = "the recorder has not closed this file: it is being recorded, or its recorder was killed "
                    "(the figures are those of the last commit)";
    }
    if (!reader.configProblem().empty()) j["config_problem"] = reader.configProblem();
    j["duration_s"] = tidy(info.duration());
    j["samples"] = info.sampleCount;
    j["blocks"] = info.blockCount;
    j["events"] = info.eventCount;
    j["faults"] = sum.faults;
    j["punctures"] = sum.punctures;
    j["nominal_rate_hz"] = tidy(info.nominalRateHz);
    j["operator_notes"] = info.operatorNotes;
    std::error_code ec;
    j["file_bytes"] = std::filesystem::file_size(reader.path(), ec);
    Json result = nullptr;
    if (info.result.valid) {
        result = Json::object();
        result["target_reached"] = info.result.targetReached;
        result["tip_to_target_mm"] = tidy(1e3 * info.result.tipToTargetDistance);
        result["final_depth_mm"] = tidy(1e3 * info.result.finalDepth);
    }
    j["result"] = result;
    if (info.plan.valid) {
        j["plan"] = {
            {"entry_mm",
             {tidy(1e3 * info.plan.entry[0]), tidy(1e3 * info.plan.entry[1]), tidy(1e3 * info.plan.entry[2])}},
            {"target_mm",
             {tidy(1e3 * info.plan.target[0]), tidy(1e3 * info.plan.target[1]), tidy(1e3 * info.plan.target[2])}},
            {"target_radius_mm", tidy(1e3 * info.plan.targetRadius)}};
    }
    Json steps = Json::array();
    for (const StepInterval& s : sum.steps)
        steps.push_back({{"step", toString(s.step)}, {"start_s", tidy(s.start)}, {"duration_s", tidy(s.duration())}});
    j["steps"] = steps;
    j["loop"] = {{"period_error_p50_us", tidy(1e6 * sum.loop.periodErrorP50)},
                 {"period_error_p99_us", tidy(1e6 * sum.loop.periodErrorP99)},
                 {"period_error_p999_us", tidy(1e6 * sum.loop.periodErrorP999)},
                 {"period_error_max_us", tidy(1e6 * sum.loop.periodErrorMax)},
                 {"compute_p99_us", tidy(1e6 * sum.loop.computeP99)},
                 {"late_cycles", sum.loop.lateCycles},
                 {"gaps", sum.loop.gaps}};
    j["max_force_n"] = tidy(sum.maxForce);
    j["max_depth_mm"] = tidy(1e3 * sum.maxDepth);
    j["navigation_link"] = navigationLinkJson(reader);
    // The plan made on the image and the registration it used (the console's "image ..." notes).
    const ImageGuidanceRecord images = imageGuidanceOf(reader.events());
    j["image_plan"] = images.plan ? *images.plan : Json();
    if (images.plan) j["image_plan"]["time_s"] = tidy(images.planTime);
    j["image_plans"] = images.plans;
    j["registration"] = images.registration ? *images.registration : Json();
    if (images.registration) j["registration"]["time_s"] = tidy(images.registrationTime);
    if (!images.problems.empty()) j["image_guidance_problems"] = images.problems;
    if (verify) {
        const std::string problems = reader.verify();
        j["verified"] = problems.empty();
        if (!problems.empty()) j["problems"] = problems;
    }
    return j;
}

int runInfo(CommandContext& ctx, const std::vector<std::string>& args)
{
    const Options o = parseOptions(args, {}, {"--verify"});
    if (o.positional.size() != 1) throw UsageError("session info needs one FILE");
    const auto refused = [&](const Error& e) {
        ctx.err << "needlesteer session info: " << e.message() << "\n";
        return kExitRefused;
    };
    const Result<SessionReader> reader = SessionReader::open(o.positional[0]);
    if (!reader) return refused(reader.error());
    const Result<Json> j = sessionInfoJson(*reader, o.has("--verify"));
    if (!j) return refused(j.error());
    // Text from the file that is not UTF-8 (written by an older recorder) is shown with U+FFFD.
    ctx.out << j->dump(-1, ' ', false, Json::error_handler_t::replace) << "\n";
    return o.has("--verify") && !(*j)["verified"].get<bool>() ? kExitRefused : kExitOk;
}

/// config.json: the stored configuration (without its secrets). One the reader refused (not
/// JSON, nested too deep) is not written as an empty file: stderr says it was stored and why it
/// was refused. False when nothing was written.
Result<bool> exportConfig(const SessionReader& reader, const std::filesystem::path& path, std::ostream& err)
{
    if (!reader.configProblem().empty()) {
        err << "needlesteer session export: warning: the session stores a configuration, refused: "
            << reader.configProblem() << "; config.json not written\n";
        std::error_code ec;
        std::filesystem::remove(path, ec); // an older export's file would pass for this session's
        return false;
    }
    std::ofstream f(path, std::ios::binary);
    if (!f) return Error{path.string(), "cannot write"};
    f << reader.configJson();
    if (!reader.configJson().empty() && reader.configJson().back() != '\n') f << '\n';
    return true;
}

/// samples.csv: every sample, one row each, in edge units.
Status exportSamples(const SessionReader& reader, const std::filesystem::path& path)
{
    std::ofstream f(path, std::ios::binary);
    if (!f) return Error{path.string(), "cannot write"};
    const auto channels = sampleChannels();
    for (std::size_t i = 0; i < channels.size(); ++i)
        f << (i ? "," : "") << channels[i].name << edgeUnit(channels[i].kind).suffix;
    f << ",mode_name,step_name\n";
    const Status read = reader.forEachBlock([&](std::span<const ControlSample> block) {
        for (const ControlSample& s : block) {
            for (std::size_t i = 0; i < channels.size(); ++i) {
                if (i) f << ',';
                putNumber(f, channels[i].get(s) * edgeUnit(channels[i].kind).scale);
            }
            f << ',' << toString(s.mode) << ',' << toString(s.step) << '\n';
        }
    });
    if (!read) return read;
    if (!f) return Error{"samples.csv", "write error"};
    return {};
}

/// events.csv: every event, puncture figures in their own columns.
Status exportEvents(const SessionReader& reader, const std::filesystem::path& path)
{
    std::ofstream f(path, std::ios::binary);
    if (!f) return Error{path.string(), "cannot write"};
    f << "time_s,kind,from,to,peak_force_n,depth_mm,value0_si,value1_si,reason\n";
    for (const SessionEvent& e : reader.events()) {
        putNumber(f, e.time);
        f << ',' << toString(e.kind) << ',' << eventValueName(e.kind, e.from) << ',' << eventValueName(e.kind, e.to)
          << ',';
        if (e.kind == SessionEventKind::Puncture) {
            putNumber(f, e.value[0]);
            f << ',';
            putNumber(f, 1e3 * e.value[1]);
        } else {
            f << ',';
        }
        f << ',';
        putNumber(f, e.value[0]);
        f << ',';
        putNumber(f, e.value[1]);
        f << ',' << csvQuote(e.reason) << '\n';
    }
    return {};
}

/// meta.csv: the meta table's keys and values.
Status exportMeta(const SessionReader& reader, const std::filesystem::path& path)
{
    std::ofstream f(path, std::ios::binary);
    if (!f) return Error{path.string(), "cannot write"};
    f << "key,value\n";
    for (const auto& [k, v] : reader.info().meta)
        f << k << ',' << csvQuote(v) << '\n';
    return {};
}

/// The four files of `session export` in DIR; whether config.json was written.
Result<bool> exportSession(const SessionReader& reader, const std::filesystem::path& dir, std::ostream& err)
{
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (!fs::is_directory(dir)) return Error{dir.string(), "cannot create the export directory"};
    if (Status s = exportSamples(reader, dir / "samples.csv"); !s) return s.error();
    if (Status s = exportEvents(reader, dir / "events.csv"); !s) return s.error();
    const Result<bool> configWritten = exportConfig(reader, dir / "config.json", err);
    if (!configWritten) return configWritten;
    if (Status s = exportMeta(reader, dir / "meta.csv"); !s) return s.error();
    return configWritten;
}

int runExport(CommandContext& ctx, const std::vector<std::string>& args)
{
    const Options o = parseOptions(args, {"--csv"}, {});
    if (o.positional.size() != 1 || !o.value("--csv")) throw UsageError("usage: session export FILE --csv DIR");
    const auto refused = [&](const Error& e) {
        ctx.err << "needlesteer session export: " << e.message() << "\n";
        return kExitRefused;
    };
    const Result<SessionReader> reader = SessionReader::open(o.positional[0]);
    if (!reader) return refused(reader.error());
    const std::filesystem::path dir = *o.value("--csv");
    const Result<bool> configWritten = exportSession(*reader, dir, ctx.err);
    if (!configWritten) return refused(configWritten.error());
    Json j = {{"exported", reader->path()},
              {"dir", dir.string()},
              {"samples", reader->info().sampleCount},
              {"events", reader->info().eventCount},
              {"files", *configWritten ? Json{"samples.csv", "events.csv", "config.json", "meta.csv"}
                                       : Json{"samples.csv", "events.csv", "meta.csv"}}};
    if (!reader->configProblem().empty()) j["config_problem"] = reader->configProblem();
    ctx.out << j.dump() << "\n";
    return kExitOk;
}

int runSynth(CommandContext& ctx, const std::vector<std::string>& args)
{
    const Options o = parseOptions(args, {"--seconds", "--seed", "--rate", "--notes", "--config"}, {"--overwrite"});
    if (o.positional.size() != 1) throw UsageError("usage: session synth FILE --seconds N");
    SyntheticOptions so;
    so.seconds = numberOption(o, "--seconds", 1, 24 * 3600).value_or(60);
    so.rateHz = numberOption(o, "--rate", 10, 10000).value_or(1000);
    so.seed = unsignedOption(o, "--seed", 0, 1'000'000'000'000'000).value_or(1);
    const std::string configPath = o.value("--config").value_or(defaultConfigPath());
    const std::string configText = valueOrRefuse(readConfigText(configPath));
    const Json config = valueOrRefuse(parseJsonText(configText, configPath));
    // An existing FILE is the recorder's to refuse (without --overwrite); never the input or a FIFO.
    const OutputPathRules rules{"FILE", {{"the input", configPath}}, false, false};
    if (const Status s = checkOutputPath(o.positional[0], rules); !s.ok()) {
        ctx.err << "needlesteer session synth: " << s.error().message() << "\n";
        return kExitRefused;
    }

    SyntheticProcedure proc(so);
    SyntheticSource source(proc, 2000);
    RecorderOptions ro;
    ro.path = o.positional[0];
    ro.rigName = config.value("rig_name", std::string("unnamed rig"));
    ro.configJson = configText;
    ro.operatorNotes = o.value("--notes").value_or("synthetic session (needlesteer session synth)");
    ro.nominalRateHz = so.rateHz;
    ro.plan = proc.plan();
    ro.overwrite = o.has("--overwrite");
    Recorder rec(ro, source, &source);
    if (const Status s = rec.start(); !s) {
        ctx.err << "needlesteer session synth: " << s.error().message() << "\n";
        return kExitRefused;
    }
    // The generator belongs to the recorder thread now: watch the recorder's atomic count.
    while (rec.samplesWritten() < proc.totalSamples() && rec.state() == RecorderState::Recording)
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    rec.setResult(proc.result());
    rec.stop();
    const RecorderStatus st = rec.status();
    if (st.state != RecorderState::Stopped) {
        ctx.err << "needlesteer session synth: " << st.message << "\n";
        return kExitRefused;
    }
    const SessionResult r = proc.result();
    Json j = {{"file", ro.path},
              {"samples", st.samplesWritten},
              {"events", st.eventsWritten},
              {"duration_s", tidy(so.seconds)},
              {"target_reached", r.targetReached},
              {"tip_to_target_mm", tidy(1e3 * r.tipToTargetDistance)}};
    ctx.out << j.dump() << "\n";
    return kExitOk;
}

int runSession(CommandContext& ctx)
{
    if (ctx.args.empty())
        throw UsageError("session needs a subcommand: info, export, synth or from-trace (see --help)");
    const std::string sub = ctx.args[0];
    const std::vector<std::string> rest(ctx.args.begin() + 1, ctx.args.end());
    if (sub == "info") return runInfo(ctx, rest);
    if (sub == "export") return runExport(ctx, rest);
    if (sub == "synth") return runSynth(ctx, rest);
    if (sub == "from-trace") return runSessionFromTrace(ctx, rest);
    throw UsageError("unknown session subcommand '" + sub + "' (info, export, synth, from-trace)");
}

const CommandRegistration kRegistration(Command{
    "session", "session files: info, export to CSV, synthetic recording, rebuild from a CAN trace",
    "usage: needlesteer session info FILE [--verify]\n"
    "       needlesteer session export FILE --csv DIR\n"
    "       needlesteer session synth FILE [--seconds N] [--seed S] [--rate HZ] [--notes TEXT]\n"
    "                                     [--config FILE] [--overwrite]\n"
    "       needlesteer session from-trace TRACE [TRACE2 ...] --config FILE --out FILE [--overwrite]\n"
    "                                     [--notes TEXT] [--ignore-direction]\n\n"
    "info    prints one JSON object: duration, samples, events, software version, rig, notes,\n"
    "        result (target reached, tip-to-target distance), steps, loop timing, navigation_link\n"
    "        (each plan received over OpenIGTLink and the clinician's decision), image_plan and\n"
    "        registration (the plan made on the image and the registration it used). --verify also\n"
    "        runs SQLite's integrity check and decodes every block (exit 1 if damaged).\n"
    "export  writes samples.csv, events.csv, config.json and meta.csv into DIR; column names carry\n"
    "        their units (time_s, master_joint1_deg, needle_depth_mm, force_raw_n, period_error_us).\n"
    "synth   records a made-up procedure (align, insert with punctures, steer, target reached)\n"
    "        through the real recorder, as fast as it drains; for tests and demonstrations.\n"
    "from-trace  rebuilds a session from candump traces of the console's buses (one file per bus,\n"
    "        e.g. T.log and T.slave.log of `scenario --trace T.log`) through the console's decoders:\n"
    "        one sample per SYNC period from the drive activation on (measurements, commanded\n"
    "        targets and torques, master/slave kinematics, tip); events for NMT changes, boot-ups,\n"
    "        heartbeat losses, EMCY (decoded), CiA 402 state changes, SDO aborts, bus-off. Not on\n"
    "        the bus: safety state, procedure step, clamps, filtered force, compute time (stored\n"
    "        as off / set-target-and-entry / 0 / NaN / NaN). Prints a JSON report (frames, malformed\n"
    "        per kind, samples, events). Exit 2 for an unreadable trace line (file and line named).\n"
    "        The console's frames are told by the traces' T/R marks, else by COB-ID;\n"
    "        --ignore-direction always uses the COB-ID (traces taken on the nodes' side).\n"
    "Exit: 0 ok, 1 the file was refused (not a session, newer schema, damaged), 2 usage.\n",
    runSession});

} // namespace
} // namespace ns::cli
