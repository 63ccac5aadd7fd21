#include "app/console/session_recording.hpp"

#include "core/config/config_error.hpp"
#include "core/config/control_config.hpp"
#include "core/session/session_notes.hpp"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>

namespace ns::app {

namespace fs = std::filesystem;

std::string SessionRecording::defaultDirectory()
{
    const char* xdg = std::getenv("XDG_DATA_HOME");
    fs::path base;
    if (xdg != nullptr && xdg[0] == '/') {
        base = xdg;
    } else {
        const char* home = std::getenv("HOME");
        base = fs::path(home != nullptr && home[0] != '\0' ? home : ".") / ".local" / "share";
    }
    return (base / "needlesteer" / "sessions").string();
}

std::string SessionRecording::fileNameFor(std::time_t utc)
{
    std::tm tm{};
    gmtime_r(&utc, &tm);
    char name[64];
    std::strftime(name, sizeof name, "session-%Y%m%d-%H%M%SZ.nss", &tm);
    return name;
}

std::string SessionRecording::unusedPath(const std::string& wanted)
{
    std::error_code ec;
    if (!fs::exists(wanted, ec)) return wanted;
    const fs::path p(wanted);
    for (int i = 2;; ++i) {
        fs::path candidate = p.parent_path() / (p.stem().string() + "-" + std::to_string(i) + p.extension().string());
        if (!fs::exists(candidate, ec)) return candidate.string();
    }
}

SessionRecording::SessionRecording(ControlLoop& loop, const Json& config, SessionRecordingOptions options)
    : config_(config), options_(std::move(options)), notes_(options_.operatorNotes),
      loopSamples_(loop.samples()), loopEvents_(loop.events())
{
    // The stack validated the configuration already; else the procedure's default stays.
    if (const Result<ControlConfig> control = configResult([&] { return ControlConfig::fromJson(config_); }); control)
        targetTolerance_ = control->procedure.steps.targetTolerance;
}

SessionRecording::~SessionRecording()
{
    finish();
}

bool SessionRecording::start()
{
    std::string wanted = options_.path;
    if (wanted.empty()) {
        const std::string dir = options_.directory.empty() ? defaultDirectory() : options_.directory;
        wanted = (fs::path(dir) / fileNameFor(std::time(nullptr))).string();
    }
    std::error_code ec;
    const fs::path parent = fs::path(wanted).parent_path();
    if (!parent.empty()) fs::create_directories(parent, ec);
    path_ = unusedPath(wanted);

    RecorderOptions ro;
    ro.path = path_;
    ro.rigName = config_.value("rig_name", std::string("unnamed rig"));
    ro.configJson = config_.dump(2);
    ro.operatorNotes = notes_;
    ro.maxPageCount = options_.maxPageCount;
    if (const Result<ControlConfig> control = configResult([&] { return ControlConfig::fromJson(config_); }); control)
        ro.nominalRateHz = control->loop.rateHz;
    displaySampleRing_ = std::make_unique<DisplaySampleRing>();
    displayEventRing_ = std::make_unique<DisplayEventRing>();
    displaySamples_ = std::make_unique<RingSampleSource<DisplaySampleRing>>(*displaySampleRing_);
    displayEvents_ = std::make_unique<RingEventSource<DisplayEventRing>>(*displayEventRing_);
    teeSamples_ = std::make_unique<TeeSampleSource<DisplaySampleRing>>(loopSamples_, *displaySampleRing_);
    teeEvents_ = std::make_unique<TeeEventSource<DisplayEventRing>>(loopEvents_, *displayEventRing_);
    auto recorder = std::make_unique<Recorder>(ro, *teeSamples_, teeEvents_.get());
    if (const Status s = recorder->start(); !s) {
        error_ = s.error().message();
        return false;
    }
    recorder_ = std::move(recorder);
    error_.clear();
    return true;
}

void SessionRecording::finish()
{
    if (finished_ || !recorder_) return;
    finished_ = true;
    recorder_->setResult(result());
    recorder_->setOperatorNotes(notes_);
    recorder_->stop();
}

void SessionRecording::observe(const ControlSnapshot& s)
{
    if (s.targetSet && (!planSet_ || s.target != plannedTarget_)) {
        planSet_ = true;
        plannedTarget_ = s.target;
        targetReached_ = false;
        inserted_ = false;
        deepest_ = 0;
        if (recorder_) {
            SessionPlan plan;
            plan.valid = true;
            plan.entry = {0, 0, 0}; // the RCM: the entry point on the skin (the snapshot's frame)
            plan.target = s.target;
            plan.targetRadius = targetTolerance_;
            recorder_->setPlan(plan);
        }
    }
    finalDepth_ = s.sample.needleDepth;
    // Where the insertion ended: the tip at the deepest point reached under this plan (the needle
    // stops there; retracting only makes it shallower). Before any insertion: the distance now.
    const double depth = s.sample.needleDepth;
    if (!inserted_ || depth >= deepest_) tipToTarget_ = s.measurements.tipToTarget;
    if (depth > 0 && (!inserted_ || depth >= deepest_)) {
        inserted_ = true;
        deepest_ = depth;
    }
}

void SessionRecording::observeEvent(const SessionEvent& e)
{
    if (e.kind != SessionEventKind::ProcedureStep || e.from == e.to) return;
    const auto to = static_cast<ProcedureStep>(e.to);
    if (to == ProcedureStep::Retract && std::strstr(e.reason, toString(ProcedureTrigger::TargetReached)) != nullptr)
        targetReached_ = true;
    if (to == ProcedureStep::SetTargetAndEntry) {
        targetReached_ = false;
        inserted_ = false;
        deepest_ = 0;
    }
}

void SessionRecording::setOperatorNotes(const std::string& notes)
{
    notes_ = notes;
    if (recorder_) recorder_->setOperatorNotes(notes);
}

void SessionRecording::recordNavigation(double time, const std::string& text)
{
    if (!recorder_) return;
    // An event's reason holds 119 bytes: a longer text goes on in notes "navigation link ... REST",
    // cut at a space.
    constexpr std::size_t kRoom = sizeof(SessionEvent::reason) - 1;
    std::string rest = text;
    for (bool first = true; !rest.empty(); first = false) {
        std::string piece = first ? std::string() : std::string("navigation link ... ");
        const std::size_t room = kRoom - piece.size();
        std::size_t cut = rest.size();
        if (cut > room) {
            cut = rest.rfind(' ', room);
            if (cut == std::string::npos || cut == 0) cut = room;
        }
        piece += rest.substr(0, cut);
        rest.erase(0, cut < rest.size() && rest[cut] == ' ' ? cut + 1 : cut);
        SessionEvent e;
        e.time = time;
        e.kind = SessionEventKind::Note;
        e.setReason(piece.c_str());
        recorder_->addEvent(e);
    }
}

void SessionRecording::recordImageGuidance(double time, const char* prefix, const std::string& json)
{
    if (!recorder_) return;
    for (const std::string& piece : notePieces(prefix, json)) {
        SessionEvent e;
        e.time = time;
        e.kind = SessionEventKind::Note;
        e.setReason(piece.c_str());
        recorder_->addEvent(e);
    }
}

SampleSource& SessionRecording::displaySamples()
{
    if (recorder_) return *displaySamples_;
    return loopSamples_;
}

EventSource& SessionRecording::displayEvents()
{
    if (recorder_) return *displayEvents_;
    return loopEvents_;
}

std::uint64_t SessionRecording::displayDropped() const
{
    return recorder_ ? teeSamples_->copyDropped() : 0;
}

RecorderStatus SessionRecording::status() const
{
    return recorder_ ? recorder_->status() : RecorderStatus{};
}

SessionResult SessionRecording::result() const
{
    SessionResult r;
    r.valid = planSet_;
    r.targetReached = targetReached_;
    r.tipToTargetDistance = tipToTarget_;
    r.finalDepth = finalDepth_;
    return r;
}

void SessionRecording::fillStatus(ui::StatusViewState& st) const
{
    if (!recorder_) {
        if (error_.empty()) return;
        st.session = "Not recording: " + error_;
        ui::FaultView f;
        f.name = "session recording";
        f.reason = error_;
        f.remedy = "choose a writable session folder (--session FILE) and restart the console; control is not affected";
        f.active = true;
        f.latched = false;
        st.faults.push_back(std::move(f));
        return;
    }
    const RecorderStatus rs = recorder_->status();
    char text[160];
    std::snprintf(text, sizeof text, " (%llu samples, %llu events)", static_cast<unsigned long long>(rs.samplesWritten),
                  static_cast<unsigned long long>(rs.eventsWritten));
    st.session = (rs.state == RecorderState::Fault ? "Recording FAILED: " : "Recording to ") + path_ + text;
    const std::uint64_t dropped = displayDropped();
    if (dropped > 0) st.session += "; display skipped " + std::to_string(dropped) + " samples";
    if (rs.state == RecorderState::Fault) {
        ui::FaultView f;
        f.name = "session recording";
        f.reason = rs.message;
        f.remedy = "free disk space, then restart the console to record a new session; control is not affected";
        f.time = rs.lastSampleTime;
        f.active = true;
        f.latched = false;
        st.faults.push_back(std::move(f));
    }
}

} // namespace ns::app
