#include "core/rt/control_loop.hpp"

#include <algorithm>
#include <ctime>

namespace ns {

ControlLoop::ControlLoop(RigInterface& rig, ControlCycle& cycle, PeriodicThreadOptions options)
    : rig_(rig), cycle_(cycle), samples_(std::make_unique<SampleRing>()), events_(std::make_unique<EventRing>()),
      simulated_(options.timeMode == LoopTimeMode::Simulated)
{
    thread_ = std::make_unique<PeriodicThread>(
        [this](const CycleInfo& info, CycleResult& result) {
            runCycle(info);
            result.fkIterations = cycle_.masterFk().iterations;
        },
        options);
}

ControlLoop::~ControlLoop()
{
    requestStop();
    join();
}

RtSetupStatus ControlLoop::start()
{
    return thread_->start();
}
void ControlLoop::requestStop()
{
    thread_->requestStop();
}
void ControlLoop::join()
{
    thread_->join();
}
bool ControlLoop::running() const
{
    return thread_->running();
}
bool ControlLoop::sendCommand(const OperatorCommand& command)
{
    return commands_.push(command);
}
const LoopStats& ControlLoop::stats() const
{
    return thread_->stats();
}
LoopStatsSummary ControlLoop::statsSummary() const
{
    return thread_->statsSnapshot();
}

std::uint64_t ControlLoop::restartStatsWindow()
{
    return thread_->restartStatsWindow();
}

void ControlLoop::runCycle(const CycleInfo& info)
{
    if (before_) before_(info);
    if (startTime_ < 0) startTime_ = info.time;
    const double t = info.time - startTime_;
    std::uint8_t rigIo = writeFailed_ ? kRigWriteFailed : 0;
    if (rig_.read(state_) != RigResult::Ok) rigIo |= kRigReadFailed;
    if (rigIo & kRigReadFailed) rigErrors_.fetch_add(1, std::memory_order_relaxed);
    if (rigIo != 0) rig_.lastErrorText(rigMessage_.data(), rigMessage_.size());
    cycle_.setRigIo(rigIo, rigMessage_.data());
    OperatorCommand c;
    while (commands_.pop(c))
        cycle_.handle(c, t);
    snap_.loop = thread_->statsSnapshot();
    // In simulated time a cycle that took longer than a period of wall-clock time (a slow or
    // loaded machine, a sanitizer build) overran nothing: the world waited for it. Only the
    // injected stall's periods count there; the stats still show the compute time it took.
    cycle_.setOverrunStreak(simulated_ ? stallPeriods_ : std::max(snap_.loop.overrunStreak, stallPeriods_));
    // The watchdog's measure: how much later than one period after the previous cycle this one
    // woke (a whole stall shows here even when the thread then skips the lost periods).
    double late = stallPeriods_ * info.period;
    if (!simulated_ && info.wakeNs > 0 && lastWakeNs_ > 0)
        late = std::max(late, static_cast<double>(info.wakeNs - lastWakeNs_) * 1e-9 - info.period);
    lastWakeNs_ = info.wakeNs;
    cycle_.setCycleLateness(late);
    stallPeriods_ = 0;
    cycle_.step(t, state_, command_);
    writeFailed_ = rig_.write(command_) != RigResult::Ok;
    if (writeFailed_) rigErrors_.fetch_add(1, std::memory_order_relaxed);
    rig_.fillDiagnostics(snap_.rig);

    ControlSample s = cycle_.sample();
    s.periodError = static_cast<double>(info.wakeNs - info.deadlineNs) * 1e-9;
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    const std::int64_t nowNs = static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000LL + now.tv_nsec;
    if (info.wakeNs > 0) s.computeTime = static_cast<double>(nowNs - info.wakeNs) * 1e-9;
    samples_->push(s);
    for (std::size_t i = 0; i < cycle_.eventCount(); ++i)
        events_->push(cycle_.event(i));
    cycle_.clearEvents();
    cycle_.fillSnapshot(snap_);
    snap_.nodes = state_.nodes; // per-node health as the rig read it this cycle
    snap_.samplesDropped = samples_->overflowCount();
    snap_.eventsDropped = events_->overflowCount() + cycle_.eventsDropped();
    snapshot_.write(snap_);
    if (after_) after_(info);
}

} // namespace ns
