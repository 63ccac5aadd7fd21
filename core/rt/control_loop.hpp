#pragma once
// The real-time loop (ARCHITECTURE.md): its own thread (PeriodicThread: absolute-time periods,
// SCHED_FIFO/mlockall where allowed, spin margin), every cycle rig.read -> operator commands ->
// ControlCycle::step -> rig.write -> the latest ControlSnapshot (seqlock) for the GUI, the
// cycle's ControlSample and events into SPSC rings for the recorder. Nothing here allocates or
// locks once started; the rings count what they cannot take (never silent).
#include "core/control/control_cycle.hpp"
#include "core/rig/rig_interface.hpp"
#include "core/rt/periodic_thread.hpp"
#include "core/rt/snapshot_buffer.hpp"
#include "core/rt/spsc_ring.hpp"

#include <atomic>
#include <functional>
#include <memory>

namespace ns {

class ControlLoop {
public:
    static constexpr std::size_t kSampleRing = 1u << 14; ///< 16 s at 1 kHz
    static constexpr std::size_t kEventRing = 1u << 10;
    static constexpr std::size_t kCommandRing = 256;
    using SampleRing = SpscRing<ControlSample, kSampleRing>;
    using EventRing = SpscRing<SessionEvent, kEventRing>;
    /// Called on the loop thread around each cycle (the simulated rig's world steps here in
    /// scenarios and tests). Not part of the real-time budget's contract: hooks may do anything.
    using Hook = std::function<void(const CycleInfo&)>;

    ControlLoop(RigInterface& rig, ControlCycle& cycle, PeriodicThreadOptions options);
    ~ControlLoop();

    void setBeforeCycle(Hook hook) { before_ = std::move(hook); }
    void setAfterCycle(Hook hook) { after_ = std::move(hook); }

    /// Starts the thread (returns its real-time status: a warning where SCHED_FIFO/mlock were refused).
    RtSetupStatus start();
    void requestStop();
    void join();
    bool running() const;

    /// From the GUI (one producer thread): false when the queue is full (counted).
    bool sendCommand(const OperatorCommand& command);
    /// Lock-free, any thread.
    ControlSnapshot snapshot() const { return snapshot_.read(); }
    SampleRing& samples() { return *samples_; }
    EventRing& events() { return *events_; }
    std::uint64_t commandsDropped() const { return commands_.overflowCount(); }
    const LoopStats& stats() const; ///< after join()
    LoopStatsSummary statsSummary() const;
    /// Restarts the loop statistics' window (any thread): see PeriodicThread::restartStatsWindow.
    std::uint64_t restartStatsWindow();
    /// Rig reads and writes that returned Error; each is also a RigIo fault of the supervisor
    /// (a read's in that cycle, a write's in the next) with the rig's message in its event.
    std::uint64_t rigErrors() const { return rigErrors_.load(std::memory_order_relaxed); }

    /// The loop thread missed `periods` control periods (a stall the caller caused or simulated):
    /// the next cycle sees an overrun streak of at least that many, and comes that many periods
    /// late for the watchdog. Loop thread only.
    void reportStall(std::uint32_t periods) { stallPeriods_ = periods; }

    /// One cycle without the thread (for tests and tools that drive the loop themselves).
    void runCycle(const CycleInfo& info);

private:
    RigInterface& rig_;
    ControlCycle& cycle_;
    std::unique_ptr<PeriodicThread> thread_;
    Hook before_, after_;
    SpscRing<OperatorCommand, kCommandRing> commands_;
    std::unique_ptr<SampleRing> samples_;
    std::unique_ptr<EventRing> events_;
    SnapshotBuffer<ControlSnapshot> snapshot_;
    RigState state_{};
    RigCommand command_{};
    ControlSnapshot snap_{};
    std::atomic<std::uint64_t> rigErrors_{0};
    bool writeFailed_ = false;          ///< the previous cycle's write returned Error
    std::array<char, 96> rigMessage_{}; ///< the rig's lastErrorText() when read/write failed
    double startTime_ = -1;
    std::uint32_t stallPeriods_ = 0;
    bool simulated_ = false; ///< Simulated time: wall-clock gaps between cycles mean nothing
    std::int64_t lastWakeNs_ = 0;
};

} // namespace ns
