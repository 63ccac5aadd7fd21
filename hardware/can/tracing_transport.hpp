#pragma once
// A decorator that traces every frame a transport sends and receives to a candump log,
// without blocking the real-time path: frames go into a preallocated single-producer /
// single-consumer ring, and a writer thread formats and writes them. A full ring drops the
// trace entry (never the frame) and counts it in traceStats().overflow.
// Armable: it can sit in the chain unarmed (send/receive then only test an atomic flag) and be
// armed with a file and disarmed at run time from another thread (the GUI): the file is opened
// and closed there, never on the real-time thread.
#include "core/text/result.hpp"
#include "hardware/can/candump_log.hpp"
#include "hardware/can/transport.hpp"
#include "hardware/can/virtual_bus.hpp"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace ns::can {

struct TracingOptions {
    std::size_t ringCapacity = 16384; ///< trace entries buffered (rounded up to a power of two)
    std::string interface;            ///< name written in the log; empty: inner.name()
    bool markDirection = true;        ///< append " T" / " R" (ignored by can-utils' readers)
    bool traceTx = true;
    bool traceRx = true;
    std::chrono::milliseconds flushInterval{20}; ///< the writer wakes up this often
    /// The time base of the inner transport's receive stamps, used to stamp sent frames too
    /// (not owned; must outlive the transport). Null: CLOCK_MONOTONIC, as SocketCAN and the
    /// loopback stamp. A simulated clock (the ManualClock of SimStack) keeps a trace's sent and
    /// received frames on one time line; its wall offset is then sampled once, at construction.
    const BusClock* clock = nullptr;
    /// A full ring makes the producer wait for the writer instead of dropping the entry. Only
    /// for simulated time (SimStack as fast as possible), where a complete trace matters more
    /// than the producer's latency; never on a real-time thread.
    bool blockWhenFull = false;
};

struct TraceStats {
    bool armed = false;
    std::uint64_t traced = 0;      ///< entries queued by send/receive (all files)
    std::uint64_t written = 0;     ///< lines written to the current (or last) file
    std::uint64_t overflow = 0;    ///< entries lost because the ring was full
    std::uint64_t writeErrors = 0; ///< lines the file refused (disk full, ...)
};

/// send() / receive() run on the one real-time thread (they are the ring's only producer);
/// flush(), close() and the constructor are not real-time, and close() must not run while that
/// thread is still sending or receiving through this object.
class TracingTransport final : public ForwardingTransport {
public:
    /// Armed: opens (truncates) logPath and starts the writer thread; the Error of arm() (naming
    /// the file and why) when the file cannot be created.
    static Result<std::unique_ptr<TracingTransport>> create(CanTransport& inner, const std::string& logPath,
                                                            TracingOptions options = {});
    /// Unarmed: in the chain, tracing nothing until arm().
    explicit TracingTransport(CanTransport& inner, TracingOptions options = {});
    ~TracingTransport() override;
    TracingTransport(const TracingTransport&) = delete;
    TracingTransport& operator=(const TracingTransport&) = delete;

    /// Traces the frame (stamped now: options.clock, else CLOCK_MONOTONIC) when the inner send
    /// accepted it.
    SendResult send(const CanFrame& frame) override;
    /// Traces every frame the inner transport delivers, with its receive timestamp.
    bool receive(CanFrame& frame) override;

    /// Not real-time (any one control thread, e.g. the GUI): opens (truncates) logPath and starts
    /// tracing; a trace already armed is finished first. An Error naming the file and why it
    /// cannot be created when it cannot.
    Status arm(const std::string& logPath);
    /// Stops tracing, writes what was queued and closes the file. Idempotent.
    void disarm();
    bool armed() const { return armed_.load(std::memory_order_acquire); }

    /// Blocks until every entry queued so far is in the file (fflush'ed).
    void flush();
    /// Stops the writer after draining the ring and closes the file. Idempotent.
    void close();
    TraceStats traceStats() const;
    /// The current (or last) file; empty before the first arm(). Same thread as arm().
    const std::string& path() const { return path_; }

private:
    struct Entry {
        CanFrame frame;
        TraceDirection direction = TraceDirection::Unknown;
    };
    void push(const CanFrame& frame, TraceDirection direction);
    void writerLoop();
    void drain(); ///< with fileMutex_ held
    void startWriter();

    std::string path_;
    std::string interface_;
    TracingOptions options_;
    std::FILE* file_ = nullptr;
    std::int64_t fixedWallOffsetNs_ = 0; ///< with options.clock: wall minus monotonic at construction
    std::vector<Entry> ring_;
    std::size_t mask_ = 0;
    alignas(64) std::atomic<std::uint64_t> head_{0}; ///< written by the producer
    alignas(64) std::atomic<std::uint64_t> tail_{0}; ///< written by the writer thread
    alignas(64) std::atomic<std::uint64_t> overflow_{0};
    std::atomic<std::uint64_t> written_{0};
    std::atomic<std::uint64_t> writeErrors_{0};
    std::atomic<std::uint64_t> flushedTo_{0}; ///< ring position whose entries are all in the file
    std::vector<char> lineBuffer_;
    std::atomic<bool> armed_{false};
    std::mutex fileMutex_; ///< file_ and the draining (writer, arm, disarm); never taken by send/receive
    std::mutex mutex_;     ///< writer wake-up and flush hand-shake; send/receive take it only with blockWhenFull
    std::condition_variable wake_;
    std::condition_variable flushed_;
    bool stop_ = false;
    bool flushRequested_ = false;
    std::thread writer_;
};

} // namespace ns::can
