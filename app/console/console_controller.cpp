#include "app/console/console_controller.hpp"

#include "app/console/session_recording.hpp"

namespace ns::app {

ConsoleController::ConsoleController(ControlLoop& loop, QObject* parent) : QObject(parent), loop_(loop)
{
    connect(&timer_, &QTimer::timeout, this, &ConsoleController::poll);
}

void ConsoleController::start(int intervalMs)
{
    rateClock_.start();
    rateCycles_ = loop_.snapshot().loop.cycles;
    intervalMs_ = intervalMs;
    burstClock_.invalidate();
    timer_.start(intervalMs);
}

void ConsoleController::stop()
{
    timer_.stop();
    burstClock_.invalidate();
}

void ConsoleController::inputArrived()
{
    if (!timer_.isActive() || intervalMs_ <= kInputPollIntervalMs) return;
    burstClock_.start();
    if (timer_.interval() != kInputPollIntervalMs) timer_.start(kInputPollIntervalMs);
}

void ConsoleController::takeEvent(const SessionEvent& e)
{
    ++eventsDrained_;
    if (recording_) recording_->observeEvent(e);
    // The Reason line follows whatever changed the rig's state or mode last (clutch and stop included).
    const std::string reason = e.reason;
    if (e.kind == SessionEventKind::StateTransition || (e.kind == SessionEventKind::Fault && e.from != e.to) ||
        (e.kind == SessionEventKind::OperatorAction &&
         (reason.rfind("clutch", 0) == 0 || reason.rfind("emergency stop", 0) == 0)))
        lastReason_ = reason;
    if (e.kind == SessionEventKind::OperatorAction) lastOperatorMessage_ = e.reason;
    if (e.kind == SessionEventKind::ProcedureStep || e.kind == SessionEventKind::OperatorAction) toNotice_.push_back(e);
    emit eventTaken(e);
}

void ConsoleController::readEvent(const SessionEvent& e)
{
    if (e.kind == SessionEventKind::ProcedureStep && e.from != e.to) {
        const auto from = static_cast<ProcedureStep>(e.from);
        const std::string text = e.reason;
        const auto colon = text.rfind(": ");
        const ProcedureTrigger t =
            colon == std::string::npos ? ProcedureTrigger::Count : procedureTriggerNamed(text.substr(colon + 2));
        if (stepCompletedBy(from, t, op_.sample.needleDepth, op_.procedureLimits))
            completed_ |= 1u << static_cast<unsigned>(from);
        if (static_cast<ProcedureStep>(e.to) == ProcedureStep::SetTargetAndEntry) {
            completed_ = 0; // a new plan
            ++epoch_;
        }
    }
    std::string notice = noticeFor(e, op_);
    if (!notice.empty())
        setNotice(std::move(notice),
                  e.kind == SessionEventKind::OperatorAction && std::string(e.reason).rfind("emergency stop", 0) == 0);
}

void ConsoleController::poll()
{
    if (burstClock_.isValid() && burstClock_.elapsed() >= kInputBurstMs) {
        burstClock_.invalidate();
        if (timer_.isActive()) timer_.start(intervalMs_); // the burst is over: the display rate
    }
    // Samples first (the plot), then events (marks on it), then the snapshot: it is then at least
    // as new as every event drained, so a notice reads the state its event left behind (the
    // target just set, the step just entered).
    for (;;) {
        const std::size_t n = popSamples();
        if (n == 0) break;
        samplesDrained_ += n;
        emit samplesTaken(sampleBuffer_.data(), n);
    }
    toNotice_.clear();
    drainEvents();
    snapshot_ = loop_.snapshot();
    if (recording_) recording_->observe(snapshot_);
    op_ = operatorStateOf(snapshot_, limits_);
    for (const SessionEvent& e : toNotice_)
        readEvent(e);
    ageNotice();

    // The measured loop rate over about a second.
    if (rateClock_.isValid() && rateClock_.elapsed() >= 1000) {
        const double dt = static_cast<double>(rateClock_.nsecsElapsed()) * 1e-9;
        rateHz_ = static_cast<double>(snapshot_.loop.cycles - rateCycles_) / dt;
        rateCycles_ = snapshot_.loop.cycles;
        rateClock_.restart();
    }
    fillViewState(op_, view_);
    view_.procedure.notice = notice_;
    view_.status.notice = notice_;
    view_.status.quitWarning = quitWarning(op_);
    view_.procedure.completedSteps = completed_;
    view_.slave.trajectoryEpoch = epoch_;
    view_.status.stateReason = lastReason_;
    view_.status.loop.rateHz = rateHz_;
    if (recording_) recording_->fillStatus(view_.status);
    if (statusSource_) statusSource_(view_.status);
    emit polled();
}

std::size_t ConsoleController::popSamples()
{
    if (recording_) return recording_->displaySamples().pop(sampleBuffer_);
    return loop_.samples().popBatch(sampleBuffer_.data(), sampleBuffer_.size());
}

void ConsoleController::drainEvents()
{
    if (recording_) {
        std::array<SessionEvent, 16> events;
        for (std::size_t n = 0; (n = recording_->displayEvents().pop(events)) > 0;)
            for (std::size_t i = 0; i < n; ++i)
                takeEvent(events[i]);
        return;
    }
    SessionEvent e;
    while (loop_.events().pop(e))
        takeEvent(e);
}

void ConsoleController::send(const OperatorCommand& command)
{
    if (!loop_.sendCommand(command)) ++refused_;
    inputArrived(); // its effect is shown at the input poll rate
}

void ConsoleController::send(OperatorAction action, std::uint8_t arg, std::array<double, 3> value)
{
    send(operatorCommand(action, arg, value));
}

void ConsoleController::engage(bool on)
{
    send(on ? OperatorAction::Engage : OperatorAction::Disengage);
}

void ConsoleController::clutch(bool held)
{
    send(held ? OperatorAction::ClutchPress : OperatorAction::ClutchRelease);
}

void ConsoleController::lockOrientation(bool lock)
{
    send(lock ? OperatorAction::SelectInsert : OperatorAction::SelectSteer);
}

void ConsoleController::nextStep()
{
    // The trigger for the step the operator sees (the latest snapshot).
    const ProcedureTrigger t = nextStepTrigger(loop_.snapshot().step);
    if (t != ProcedureTrigger::Count) send(OperatorAction::Procedure, static_cast<std::uint8_t>(t));
}

void ConsoleController::retract()
{
    // Already in the procedure's Retract step (the target reached): only the robot's mode changes.
    if (loop_.snapshot().step != ProcedureStep::Retract)
        send(OperatorAction::Procedure, static_cast<std::uint8_t>(ProcedureTrigger::StartRetract));
    send(OperatorAction::SelectRetract);
}

void ConsoleController::setTarget(double x, double y, double z)
{
    send(OperatorAction::SetTarget, 0, {x, y, z});
    send(OperatorAction::Procedure, static_cast<std::uint8_t>(ProcedureTrigger::PlanConfirmed));
}

void ConsoleController::emergencyStop()
{
    send(OperatorAction::EmergencyStop);
}

void ConsoleController::releaseEmergencyStop()
{
    send(OperatorAction::EmergencyStopRelease);
}

void ConsoleController::rearm()
{
    send(OperatorAction::Rearm);
}

void ConsoleController::setNotice(std::string text, bool followsState)
{
    notice_ = std::move(text);
    noticeFollowsState_ = followsState;
    noticeAge_ = 0;
}

void ConsoleController::ageNotice()
{
    // A notice belongs to the state and step the loop is in a few polls after it came (its event
    // may be older than the snapshot); it goes when they change.
    if (notice_.empty()) return;
    if (noticeAge_ < 3) {
        if (++noticeAge_ == 3) {
            noticeState_ = snapshot_.state;
            noticeStep_ = snapshot_.step;
        }
        return;
    }
    if (snapshot_.step != noticeStep_ || (noticeFollowsState_ && snapshot_.state != noticeState_)) notice_.clear();
}

} // namespace ns::app
