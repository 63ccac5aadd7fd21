#include "app/window/replay_controller.hpp"

#include "app/console/console_controller.hpp"
#include "core/config/config_error.hpp"
#include "core/config/control_config.hpp"
#include "core/config/json_reader.hpp"
#include "core/kinematics/slave_kinematics.hpp"
#include "ui/force_plot.hpp"
#include "ui/main_window.hpp"
#include "ui/replay_events.hpp"

#include <QElapsedTimer>
#include <QFileInfo>
#include <algorithm>
#include <cstdio>

namespace ns::app {

ControlSnapshot snapshotFromSample(const ControlSample& s, const SessionPlan& plan, int corrections, double forceLimit)
{
    ControlSnapshot snap{};
    snap.sample = s;
    snap.state = s.mode;
    snap.teleopMode = static_cast<TeleopMode>(s.teleopMode);
    snap.clamps = s.clampFlags;
    snap.step = s.step;
    snap.corrections = corrections;
    snap.forceLimit = forceLimit;
    snap.targetSet = plan.valid;
    if (plan.valid) {
        const Vec3 target(plan.target[0] - plan.entry[0], plan.target[1] - plan.entry[1],
                          plan.target[2] - plan.entry[2]);
        for (int k = 0; k < 3; ++k)
            snap.target[static_cast<std::size_t>(k)] = target[k];
        SlavePose pose;
        pose.mu = Vec3(s.slaveMu[0], s.slaveMu[1], s.slaveMu[2]);
        pose.d = s.slavePlateDistance;
        snap.measurements = measureProcedure(pose, s.needleDepth, target);
    }
    snap.measurements.depth = s.needleDepth;
    // Node health is not recorded: the controller marks the status nodesKnown = false.
    for (NodeHealth& n : snap.nodes)
        n.heartbeatOk = true; // (and the snapshot does not claim a lost heartbeat)
    return snap;
}

namespace {

/// The samples to draw; none from a damaged stretch of the file (the cursor's blockStatus() says why).
std::vector<ControlSample> samplesOrNone(const SessionReader& reader, double t0, double t1)
{
    Result<std::vector<ControlSample>> samples = reader.samples(t0, t1);
    return samples ? std::move(*samples) : std::vector<ControlSample>();
}

} // namespace

ReplayController::ReplayController(SessionReader reader, QObject* parent)
    : QObject(parent), reader_(std::make_unique<SessionReader>(std::move(reader))),
      cursor_(std::make_unique<ReplayCursor>(*reader_))
{
    const std::string& path = reader_->path();
    auto wall = std::make_shared<QElapsedTimer>();
    wall->start();
    clock_ = [wall] { return static_cast<double>(wall->nsecsElapsed()) * 1e-9; };
    lastWall_ = clock_();
    if (!reader_->configJson().empty()) {
        // A configuration this version does not read: keep the default limit line.
        if (const Result<Json> stored = parseJsonText(reader_->configJson(), path); stored) {
            const auto control = configResult([&] { return ControlConfig::fromJson(*stored); });
            if (control) forceLimit_ = control->safety.forceLimit;
        }
    }
    const SessionInfo& info = reader_->info();
    view_.status.backend = "replay: " + (info.rigName.empty() ? std::string("unnamed rig") : info.rigName) +
                           ", recorded " + info.startTimeUtc + " with NeedleSteer " + info.softwareVersion;
    plans_ = sessionPlans(info, reader_->events());
    connect(&timer_, &QTimer::timeout, this, &ReplayController::tick);
    present();
}

SessionPlan ReplayController::planAt(double t) const
{
    SessionPlan plan;
    for (const TimedPlan& p : plans_)
        if (p.time <= t + 1e-9) plan = p.plan;
    return plan;
}

void ReplayController::seekToEvent(int index)
{
    const auto& events = reader_->events();
    if (index < 0 || static_cast<std::size_t>(index) >= events.size()) return;
    const SessionEvent& e = events[static_cast<std::size_t>(index)];
    seek(e.time);
    lastEventIndex_ = index;
    lastEventLine_ = ui::replayEventLine(e, startTime());
    emit eventReached(index, lastEventLine_);
}

ReplayController::~ReplayController() = default;

void ReplayController::setClock(Clock clock)
{
    clock_ = std::move(clock);
    lastWall_ = clock_();
}

void ReplayController::attach(ui::MainWindow* window)
{
    window_ = window;
    if (window_) window_->setReplayMode(QFileInfo(QString::fromStdString(path())).fileName());
    needRefill_ = true;
    present();
}

void ReplayController::start(int intervalMs)
{
    lastWall_ = clock_();
    timer_.start(intervalMs);
}

void ReplayController::stop()
{
    timer_.stop();
}

void ReplayController::tick()
{
    const double now = clock_();
    const double dt = std::max(0.0, now - lastWall_);
    lastWall_ = now;
    if (cursor_->playing()) {
        cursor_->tick(dt);
        if (!cursor_->playing()) {
            present();
            emit playingChanged(false);
            emit finished();
            return;
        }
    }
    present();
}

void ReplayController::play()
{
    if (cursor_->empty() || cursor_->playing()) return;
    if (cursor_->atEnd()) seek(startTime());
    lastWall_ = clock_();
    cursor_->play();
    emit playingChanged(true);
}

void ReplayController::pause()
{
    if (!cursor_->playing()) return;
    cursor_->pause();
    emit playingChanged(false);
}

void ReplayController::togglePlay()
{
    if (cursor_->playing())
        pause();
    else
        play();
}

void ReplayController::seek(double t)
{
    cursor_->seek(t);
    const double now = cursor_->time();
    if (now < shownUpTo_ || now - shownUpTo_ > kRefillSeconds) needRefill_ = true;
    present();
}

void ReplayController::setSpeed(double speed)
{
    const double before = cursor_->speed();
    cursor_->setSpeed(std::clamp(speed, kMinSpeed, kMaxSpeed));
    if (cursor_->speed() != before) emit speedChanged(cursor_->speed());
}

// Events at the same time are stepped through one by one: from the event last stepped to
// while the replay is still at its time, else from the replay time.
void ReplayController::stepToNextEvent()
{
    const auto& events = reader_->events();
    const double t = time();
    if (lastEventIndex_ >= 0 && static_cast<std::size_t>(lastEventIndex_) < events.size() &&
        events[static_cast<std::size_t>(lastEventIndex_)].time == t) {
        if (static_cast<std::size_t>(lastEventIndex_) + 1 < events.size()) seekToEvent(lastEventIndex_ + 1);
        return;
    }
    const auto it = std::upper_bound(events.begin(), events.end(), t + 1e-9,
                                     [](double v, const SessionEvent& e) { return v < e.time; });
    if (it != events.end()) seekToEvent(static_cast<int>(it - events.begin()));
}

void ReplayController::stepToPreviousEvent()
{
    const auto& events = reader_->events();
    const double t = time();
    if (lastEventIndex_ >= 0 && static_cast<std::size_t>(lastEventIndex_) < events.size() &&
        events[static_cast<std::size_t>(lastEventIndex_)].time == t) {
        if (lastEventIndex_ > 0) seekToEvent(lastEventIndex_ - 1);
        return;
    }
    const auto it = std::lower_bound(events.begin(), events.end(), t - 1e-9,
                                     [](const SessionEvent& e, double v) { return e.time < v; });
    if (it != events.begin()) seekToEvent(static_cast<int>(std::prev(it) - events.begin()));
}

void ReplayController::updateViewState()
{
    const auto events = cursor_->eventsUpToNow();
    // What the events so far say: completed steps, insertion passes, the last transition's reason,
    // the faults latched since the last re-arm, the plan epochs (a new plan clears the trajectory).
    std::uint32_t completed = 0;
    std::uint32_t epoch = 0;
    int corrections = 0;
    std::string reason;
    std::vector<ui::FaultView> faults;
    for (const SessionEvent& e : events) {
        switch (e.kind) {
        case SessionEventKind::ProcedureStep:
            if (e.from == e.to) break;
            completed |= 1u << e.from;
            if (static_cast<ProcedureStep>(e.to) == ProcedureStep::SetTargetAndEntry) {
                completed = 0;
                corrections = 0;
                ++epoch;
            }
            if (static_cast<ProcedureStep>(e.from) == ProcedureStep::Check &&
                static_cast<ProcedureStep>(e.to) == ProcedureStep::Steer)
                ++corrections;
            break;
        case SessionEventKind::StateTransition: {
            reason = e.reason;
            const auto from = static_cast<SafetyState>(e.from);
            if ((from == SafetyState::Fault || from == SafetyState::EmergencyStop) &&
                static_cast<SafetyState>(e.to) != SafetyState::Fault &&
                static_cast<SafetyState>(e.to) != SafetyState::EmergencyStop)
                faults.clear(); // re-armed
            break;
        }
        case SessionEventKind::Fault: {
            ui::FaultView f;
            f.name = "fault";
            f.reason = e.reason;
            f.time = e.time;
            f.active = true;
            f.latched = true;
            faults.push_back(std::move(f));
            reason = e.reason;
            break;
        }
        case SessionEventKind::FaultCleared:
            faults.clear();
            reason = e.reason;
            break;
        default: break;
        }
    }
    const SessionInfo& info = reader_->info();
    const ControlSnapshot snap = snapshotFromSample(cursor_->current(), planAt(time()), corrections, forceLimit_);
    fillViewState(snap, view_);
    view_.procedure.completedSteps = completed;
    view_.procedure.enabledActions = 0; // a replay sends nothing
    view_.slave.trajectoryEpoch = epoch;
    ui::StatusViewState& st = view_.status;
    st.stateReason = reason;
    st.faults = std::move(faults);
    st.rearmAllowed = false;
    st.rearmHint.clear();
    st.nodesKnown = false;
    st.loop.rateHz = info.nominalRateHz;
    const auto overflows = info.meta.find("source_overflows");
    if (overflows != info.meta.end()) st.loop.samplesDropped = std::strtoull(overflows->second.c_str(), nullptr, 10);
    char text[96];
    std::snprintf(text, sizeof text, " at %.2f s of %.2f s", time() - startTime(), endTime() - startTime());
    st.session = "Replay of " + path() + text;
}

void ReplayController::refillWindow(double t)
{
    const double t0 = std::max(startTime(), t - kRefillSeconds);
    buffer_ = samplesOrNone(*reader_, t0, t);
    double epochStart = -1e300;
    for (const SessionEvent& e : cursor_->eventsUpToNow())
        if (e.kind == SessionEventKind::ProcedureStep && e.from != e.to &&
            static_cast<ProcedureStep>(e.to) == ProcedureStep::SetTargetAndEntry)
            epochStart = e.time;
    const auto split = std::lower_bound(buffer_.begin(), buffer_.end(), epochStart,
                                        [](const ControlSample& s, double v) { return s.time < v; });
    const auto before = static_cast<std::size_t>(split - buffer_.begin());
    if (window_) {
        window_->clearTraces();
        window_->setViewState(view_); // the plan epoch first: the refilled trajectory belongs to it
        window_->forcePlot()->appendSamples(buffer_.data(), before); // older plans: the plot only
        window_->appendSamples(buffer_.data() + before, buffer_.size() - before);
        for (const SessionEvent& e : cursor_->eventsSince(t0))
            window_->addEvent(e);
    }
    samplesShown_ = buffer_.size();
    ++refills_;
    shownUpTo_ = t;
    needRefill_ = false;
}

void ReplayController::feedWindow(double t)
{
    if (t <= shownUpTo_) return;
    buffer_ = samplesOrNone(*reader_, shownUpTo_, t);
    const auto first = std::upper_bound(buffer_.begin(), buffer_.end(), shownUpTo_,
                                        [](double v, const ControlSample& s) { return v < s.time; });
    const auto skip = static_cast<std::size_t>(first - buffer_.begin());
    const std::size_t n = buffer_.size() - skip;
    if (window_) {
        window_->appendSamples(buffer_.data() + skip, n);
        for (const SessionEvent& e : cursor_->eventsSince(shownUpTo_))
            window_->addEvent(e);
    }
    samplesShown_ += n;
    shownUpTo_ = t;
}

void ReplayController::present()
{
    if (cursor_->empty()) return;
    const double t = time();
    updateViewState();
    if (needRefill_)
        refillWindow(t);
    else
        feedWindow(t);
    if (window_) window_->setViewState(view_);
    emit timeChanged(t);
}

} // namespace ns::app
