#include "hardware/can/tracing_transport.hpp"

#include "hardware/can/can_clock.hpp"

#include <cerrno>
#include <cstring>

namespace ns::can {

TracingTransport::TracingTransport(CanTransport& inner, TracingOptions options)
    : ForwardingTransport(inner), options_(std::move(options))
{
    interface_ = options_.interface.empty() ? inner_.name() : options_.interface;
    std::size_t cap = 2;
    while (cap < options_.ringCapacity)
        cap <<= 1;
    ring_.resize(cap);
    mask_ = cap - 1;
    lineBuffer_.resize(64 * 1024);
    fixedWallOffsetNs_ = wallMinusMonotonicNs();
}

Result<std::unique_ptr<TracingTransport>> TracingTransport::create(CanTransport& inner, const std::string& logPath,
                                                                   TracingOptions options)
{
    auto t = std::make_unique<TracingTransport>(inner, std::move(options));
    if (const Status armed = t->arm(logPath); !armed.ok()) return armed.error();
    return t;
}

void TracingTransport::startWriter()
{
    if (writer_.joinable()) return;
    {
        std::lock_guard lock(mutex_);
        stop_ = false;
    }
    writer_ = std::thread([this] { writerLoop(); });
}

Status TracingTransport::arm(const std::string& logPath)
{
    disarm();
    std::FILE* f = std::fopen(logPath.c_str(), "wb");
    if (!f) return Error{"CAN trace " + logPath, std::string("cannot create it: ") + std::strerror(errno)};
    {
        std::lock_guard lock(fileMutex_);
        drain(); // no file: discards what a late producer queued after the last disarm
        file_ = f;
        path_ = logPath;
        written_.store(0, std::memory_order_relaxed);
    }
    startWriter();
    armed_.store(true, std::memory_order_release);
    return {};
}

void TracingTransport::disarm()
{
    if (!armed_.exchange(false, std::memory_order_acq_rel) && !file_) return;
    std::lock_guard lock(fileMutex_);
    drain();
    if (file_) {
        std::fclose(file_);
        file_ = nullptr;
    }
}

TracingTransport::~TracingTransport()
{
    close();
}

void TracingTransport::push(const CanFrame& frame, TraceDirection direction)
{
    if (!armed_.load(std::memory_order_acquire)) return;
    const std::uint64_t h = head_.load(std::memory_order_relaxed);
    if (h - tail_.load(std::memory_order_acquire) > mask_) {
        if (!options_.blockWhenFull) {
            overflow_.fetch_add(1, std::memory_order_relaxed);
            return;
        }
        while (h - tail_.load(std::memory_order_acquire) > mask_) {
            {
                std::lock_guard lock(mutex_);
                flushRequested_ = true;
            }
            wake_.notify_all();
            std::this_thread::yield();
        }
    }
    Entry& e = ring_[h & mask_];
    e.frame = frame;
    e.direction = direction;
    head_.store(h + 1, std::memory_order_release);
}

SendResult TracingTransport::send(const CanFrame& frame)
{
    const SendResult r = inner_.send(frame);
    if (r == SendResult::Ok && options_.traceTx && armed_.load(std::memory_order_relaxed)) {
        CanFrame stamped = frame;
        stamped.timestampNs = options_.clock ? options_.clock->nowNs() : monotonicNs();
        push(stamped, TraceDirection::Tx);
    }
    return r;
}

bool TracingTransport::receive(CanFrame& frame)
{
    if (!inner_.receive(frame)) return false;
    if (options_.traceRx && armed_.load(std::memory_order_relaxed)) {
        if (frame.timestampNs == 0) frame.timestampNs = options_.clock ? options_.clock->nowNs() : monotonicNs();
        push(frame, TraceDirection::Rx);
    }
    return true;
}

void TracingTransport::drain()
{
    const std::int64_t wallOffset = options_.clock ? fixedWallOffsetNs_ : wallMinusMonotonicNs();
    std::uint64_t t = tail_.load(std::memory_order_relaxed);
    const std::uint64_t h = head_.load(std::memory_order_acquire);
    if (!file_) { // unarmed: entries a producer queued as the trace was disarmed are dropped
        tail_.store(h, std::memory_order_release);
        flushedTo_.store(h, std::memory_order_release);
        return;
    }
    std::size_t used = 0;
    auto writeOut = [&] {
        if (used && std::fwrite(lineBuffer_.data(), 1, used, file_) != used) writeErrors_.fetch_add(1);
        used = 0;
    };
    for (; t != h; ++t) {
        const Entry& e = ring_[t & mask_];
        if (lineBuffer_.size() - used < kMaxCandumpLine + interface_.size()) writeOut();
        const TraceDirection dir = options_.markDirection ? e.direction : TraceDirection::Unknown;
        const std::size_t n = formatCandumpLine(e.frame, interface_, e.frame.timestampNs + wallOffset, dir,
                                                lineBuffer_.data() + used, lineBuffer_.size() - used);
        if (n == 0) {
            writeErrors_.fetch_add(1, std::memory_order_relaxed);
        } else {
            used += n;
            written_.fetch_add(1, std::memory_order_relaxed);
        }
        tail_.store(t + 1, std::memory_order_release);
    }
    writeOut();
    if (std::fflush(file_) != 0) writeErrors_.fetch_add(1, std::memory_order_relaxed);
    flushedTo_.store(h, std::memory_order_release);
}

void TracingTransport::writerLoop()
{
    std::unique_lock lock(mutex_);
    for (;;) {
        lock.unlock();
        {
            std::lock_guard fileLock(fileMutex_);
            drain();
        }
        lock.lock();
        flushed_.notify_all();
        if (stop_) {
            // close() may have set stop_ while drain() was writing: what was pushed meanwhile
            // must still reach the file.
            lock.unlock();
            {
                std::lock_guard fileLock(fileMutex_);
                drain();
            }
            lock.lock();
            flushed_.notify_all();
            break;
        }
        wake_.wait_for(lock, options_.flushInterval, [this] { return stop_ || flushRequested_; });
        flushRequested_ = false;
    }
}

void TracingTransport::flush()
{
    if (!writer_.joinable()) return;
    const std::uint64_t target = head_.load(std::memory_order_acquire);
    std::unique_lock lock(mutex_);
    flushRequested_ = true;
    wake_.notify_all();
    flushed_.wait(lock, [&] { return flushedTo_.load(std::memory_order_acquire) >= target || stop_; });
}

void TracingTransport::close()
{
    armed_.store(false, std::memory_order_release);
    if (writer_.joinable()) {
        {
            std::lock_guard lock(mutex_);
            stop_ = true;
        }
        wake_.notify_all();
        writer_.join(); // the loop drains once more after it sees stop_
    }
    std::lock_guard lock(fileMutex_);
    if (file_) {
        drain();
        std::fclose(file_);
        file_ = nullptr;
    }
}

TraceStats TracingTransport::traceStats() const
{
    TraceStats s;
    s.armed = armed_.load(std::memory_order_acquire);
    s.overflow = overflow_.load(std::memory_order_relaxed);
    s.written = written_.load(std::memory_order_relaxed);
    s.writeErrors = writeErrors_.load(std::memory_order_relaxed);
    s.traced = head_.load(std::memory_order_acquire);
    return s;
}

} // namespace ns::can
