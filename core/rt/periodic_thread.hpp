#pragma once
// The runner of the control cycle: its own std::thread, absolute-time periods with
// clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME) (1 kHz default, up to 4 kHz), an optional
// spin margin, SCHED_FIFO and mlockall where the OS allows (one warning where not), and
// LoopStats recorded every cycle. In Simulated mode the cycles run back to back and the time
// handed to the cycle advances by exactly one period per cycle (scenarios run with --speed).
//
// The cycle function is called on the loop thread only; it must follow the real-time rules
// (no allocation, no locks, no blocking I/O). Nothing the runner does between cycles allocates.
#include "core/rt/loop_stats.hpp"
#include "core/rt/rt_thread_setup.hpp"
#include "core/rt/snapshot_buffer.hpp"
#include "core/text/result.hpp"

#include <atomic>
#include <cstdint>
#include <functional>
#include <thread>

namespace ns {

enum class LoopTimeMode : std::uint8_t {
    RealTime, ///< sleep to absolute deadlines on CLOCK_MONOTONIC
    Simulated ///< no sleeping; time = index * period
};

struct PeriodicThreadOptions {
    static constexpr double kMaxRateHz = 4000;
    double rateHz = 1000;  ///< (0, kMaxRateHz]
    double spinMargin = 0; ///< s; sleep until this long before each deadline, then poll (0 = off)
    RtRequest realTime{};  ///< SCHED_FIFO, priority, mlockall, CPU
    LoopTimeMode timeMode = LoopTimeMode::RealTime;
    std::uint64_t maxCycles = 0; ///< stop after this many cycles (0 = until stop or a cycle asks)
    std::size_t stackPrefaultBytes = 128 * 1024;
    std::uint32_t statsPublishEvery = 100; ///< cycles between published LoopStatsSummary (0 = at the end only)

    double period() const { return 1.0 / rateHz; }
};

/// The options a PeriodicThread runs: a rate in (0, kMaxRateHz] Hz (Error{"rate", "5000 Hz is out
/// of range (0, 4000] Hz"}) and a spin margin in [0, period) (Error{"spin margin", "1500 us is out
/// of range [0, 1000) us (the loop's period)"}). Edge code (an Error allocates): check before the
/// loop is made (rig::RigStack does).
Status validate(const PeriodicThreadOptions& options);

struct CycleInfo {
    std::uint64_t index = 0;
    double time = 0;             ///< s: RealTime: the scheduled (deadline) monotonic time; Simulated: index * period
    double period = 0;           ///< s
    std::int64_t deadlineNs = 0; ///< RealTime only (Simulated: the wall time the cycle started)
    std::int64_t wakeNs = 0;
};

struct CycleResult {
    int fkIterations = -1; ///< reported to LoopStats when >= 0
    bool stop = false;     ///< end the loop after this cycle
};

using CycleFunction = std::function<void(const CycleInfo&, CycleResult&)>;

class PeriodicThread {
public:
    /// Precondition (asserted; not checked again in release builds): `cycle` is set and
    /// validate(options) is ok. Whoever takes the options from outside checks them first.
    PeriodicThread(CycleFunction cycle, PeriodicThreadOptions options = {});
    ~PeriodicThread();
    PeriodicThread(const PeriodicThread&) = delete;
    PeriodicThread& operator=(const PeriodicThread&) = delete;

    /// Starts the thread and returns once it has applied its real-time settings: the status says
    /// what was granted and carries one warning line where something was refused (the caller
    /// prints it; the loop runs anyway). A second start while running returns the first status.
    RtSetupStatus start();
    /// Asks the loop to end after the current cycle (any thread).
    void requestStop() { stopRequested_.store(true, std::memory_order_relaxed); }
    /// Waits for the thread to end (after requestStop, maxCycles or a cycle's stop).
    void join();
    bool running() const { return running_.load(std::memory_order_acquire); }

    /// Restarts the statistics' window (any thread, lock-free): the loop clears it before its next
    /// cycle, and the summaries published after carry the returned epoch in `window.epoch`.
    std::uint64_t restartStatsWindow() { return windowRequest_.fetch_add(1, std::memory_order_relaxed) + 1; }
    /// The latest published summary (any thread, lock-free).
    LoopStatsSummary statsSnapshot() const { return published_.read(); }
    /// Full statistics; read them only after join().
    const LoopStats& stats() const { return stats_; }
    const PeriodicThreadOptions& options() const { return options_; }
    RtSetupStatus setupStatus() const { return setup_; }

private:
    void run();
    void publish();

    CycleFunction cycle_;
    PeriodicThreadOptions options_;
    std::int64_t periodNs_ = 0;
    std::int64_t spinNs_ = 0;
    std::thread thread_;
    std::atomic<bool> stopRequested_{false};
    std::atomic<bool> running_{false};
    std::atomic<int> ready_{0};
    std::atomic<std::uint64_t> windowRequest_{0}; ///< the window epoch asked for
    RtSetupStatus setup_{};
    LoopStats stats_;
    SnapshotBuffer<LoopStatsSummary> published_;
};

/// The same runner under the name the architecture uses for the control loop's thread.
using RealTimeLoop = PeriodicThread;

} // namespace ns
