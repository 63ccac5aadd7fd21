#pragma once
// The recorder thread: drains the control loop's samples and events into one session database
// (SQLite, WAL) in blocks, committing at least every `commitInterval`, so that a process killed
// mid-run leaves a file that opens with at most the last ~100 ms of samples missing.
//
// A write error (full disk, I/O error) stops the recording with a visible fault (state() goes to
// Fault, status().message says why); the recorder then keeps draining and discarding (counted),
// so the producer never notices and control goes on.
#include "core/session/sample_source.hpp"
#include "core/session/session_types.hpp"
#include "core/text/result.hpp"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace ns {

struct RecorderOptions {
    std::string path;          ///< the session file to create
    std::string rigName;       ///< e.g. the configuration's rig_name
    std::string configJson;    ///< the whole configuration text used for this session (a JSON object;
                               ///< stored without its secrets, see core/config/config_secrets.hpp)
    std::string operatorNotes; ///< may be updated later with setOperatorNotes()
    std::string softwareVersion = NEEDLESTEER_VERSION;
    double nominalRateHz = 1000;                  ///< loop rate, for readers (Hz)
    std::size_t blockSamples = 100;               ///< samples per stored block (1..65535)
    std::chrono::milliseconds commitInterval{50}; ///< longest a popped sample waits uncommitted
    std::chrono::milliseconds pollInterval{20};   ///< sleep when the source is empty (wake-ups cost)
    SessionPlan plan;                             ///< entry and target, if known at start
    bool overwrite = false;                       ///< replace an existing file (else refuse)
    std::int64_t maxPageCount = 0;                ///< > 0: PRAGMA max_page_count (tests: a "full disk")
    int zlibLevel = 6;
};

enum class RecorderState : std::uint8_t { Idle, Recording, Stopped, Fault };
const char* toString(RecorderState s);

struct RecorderStatus {
    RecorderState state = RecorderState::Idle;
    std::string message;                ///< why it is in this state (fault: what failed, when)
    std::uint64_t samplesWritten = 0;   ///< committed to the file
    std::uint64_t samplesDiscarded = 0; ///< drained after a fault, not stored
    std::uint64_t eventsWritten = 0;
    std::uint64_t blocksWritten = 0; ///< completed blocks
    std::uint64_t commits = 0;
    std::uint64_t sourceOverflows = 0; ///< as reported by the sources (producer side)
    double lastSampleTime = 0;         ///< s, newest committed sample
    double cpuTime = 0;                ///< s, CPU used by the recorder thread so far
};

class Recorder {
public:
    /// `events` may be null (then only addEvent() feeds events). The sources must outlive stop().
    Recorder(RecorderOptions options, SampleSource& samples, EventSource* events = nullptr);
    ~Recorder();
    Recorder(const Recorder&) = delete;
    Recorder& operator=(const Recorder&) = delete;

    /// Creates the file and starts the thread, or says why not (Error::what the path, unless the
    /// recorder was started already).
    Status start();
    /// Drains what the sources hold now, writes the end of the session and closes the file.
    void stop();

    /// Lock-free: for the control loop and GUI timers.
    RecorderState state() const noexcept { return state_.load(std::memory_order_acquire); }
    /// Samples committed so far; what the sources gave before them happened-before this read.
    std::uint64_t samplesWritten() const noexcept { return samplesWritten_.load(std::memory_order_acquire); }
    RecorderStatus status() const;

    /// From any non-real-time thread (GUI, procedure logic): stored within one commit interval.
    void addEvent(const SessionEvent& event);
    void setOperatorNotes(std::string notes);
    void setPlan(const SessionPlan& plan);
    void setResult(const SessionResult& result);

    const std::string& path() const { return options_.path; }

private:
    struct Impl;
    void run();
    /// One pass of the thread: takes what the sources and the queues hold now, writes and commits
    /// it; true if anything came. Once faulted it only drains (discardPass()).
    bool pass(bool final);
    bool discardPass();
    /// The counters after a successful commit.
    void countCommit(std::uint64_t completedBlocks, std::uint64_t newEvents);
    /// Stops writing (the open transaction rolled back) and says so in the status.
    void enterFault();
    /// The session's end metadata; the state Stopped (or Fault when that fails).
    void closeSession();

    RecorderOptions options_;
    SampleSource& samples_;
    EventSource* events_;
    std::unique_ptr<Impl> impl_;
    std::thread thread_;

    std::atomic<RecorderState> state_{RecorderState::Idle};
    std::atomic<bool> stopRequested_{false};
    std::atomic<std::uint64_t> samplesWritten_{0};
    std::atomic<std::uint64_t> samplesDiscarded_{0};
    std::atomic<std::uint64_t> eventsWritten_{0};
    std::atomic<std::uint64_t> blocksWritten_{0};
    std::atomic<std::uint64_t> commits_{0};
    std::atomic<double> lastSampleTime_{0};
    std::atomic<double> cpuTime_{0};

    mutable std::mutex mutex_; // guards message_, the queued events and the meta updates
    std::condition_variable wake_;
    std::string message_;
    std::vector<SessionEvent> queuedEvents_;
    std::vector<std::pair<std::string, std::string>> queuedMeta_;
};

} // namespace ns
