#pragma once
// A minimal lock-free single-producer/single-consumer ring for the session tests and benchmark,
// standing in for the control loop's sample ring (core/rt/spsc_ring.hpp, branch feat-rt) behind
// the SampleSource interface. Its consumer side mirrors SpscRing's (popBatch, overflowCount), so
// the ring adapters of core/session/ring_source.hpp are exercised with it.
#include "core/session/sample_source.hpp"

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <thread>

namespace ns::test {

template <class T, std::size_t Capacity> class SpscTestRing {
    static_assert((Capacity & (Capacity - 1)) == 0, "capacity must be a power of two");

public:
    /// Producer side: false (and counted) when full.
    bool push(const T& v) noexcept
    {
        const std::size_t head = head_.load(std::memory_order_relaxed);
        if (head - tail_.load(std::memory_order_acquire) == Capacity) {
            overflows_.fetch_add(1, std::memory_order_relaxed);
            return false;
        }
        slots_[head & (Capacity - 1)] = v;
        head_.store(head + 1, std::memory_order_release);
        return true;
    }
    /// Producer side: waits (spins, yielding) until there is room; for accelerated runs.
    void pushWaiting(const T& v) noexcept;
    /// Consumer side.
    std::size_t pop(std::span<T> out) noexcept
    {
        const std::size_t tail = tail_.load(std::memory_order_relaxed);
        const std::size_t head = head_.load(std::memory_order_acquire);
        std::size_t n = head - tail;
        if (n > out.size()) n = out.size();
        for (std::size_t i = 0; i < n; ++i)
            out[i] = slots_[(tail + i) & (Capacity - 1)];
        tail_.store(tail + n, std::memory_order_release);
        return n;
    }
    std::size_t popBatch(T* out, std::size_t maxCount) noexcept { return pop(std::span<T>(out, maxCount)); }
    std::uint64_t overflows() const noexcept { return overflows_.load(std::memory_order_relaxed); }
    std::uint64_t overflowCount() const noexcept { return overflows(); }

private:
    std::array<T, Capacity> slots_{};
    alignas(64) std::atomic<std::size_t> head_{0};
    alignas(64) std::atomic<std::size_t> tail_{0};
    std::atomic<std::uint64_t> overflows_{0};
};

template <class T, std::size_t Capacity> void SpscTestRing<T, Capacity>::pushWaiting(const T& v) noexcept
{
    for (;;) {
        const std::size_t head = head_.load(std::memory_order_relaxed);
        if (head - tail_.load(std::memory_order_acquire) < Capacity) {
            slots_[head & (Capacity - 1)] = v;
            head_.store(head + 1, std::memory_order_release);
            return;
        }
        std::atomic_signal_fence(std::memory_order_seq_cst);
        std::this_thread::yield();
    }
}

/// Sample and event rings seen by the recorder through its source interfaces.
template <std::size_t SampleCapacity = 4096, std::size_t EventCapacity = 256>
struct TestRings : SampleSource, EventSource {
    SpscTestRing<ControlSample, SampleCapacity> samples;
    SpscTestRing<SessionEvent, EventCapacity> events;
    std::size_t pop(std::span<ControlSample> out) override { return samples.pop(out); }
    std::size_t pop(std::span<SessionEvent> out) override { return events.pop(out); }
    std::uint64_t overflowCount() const override { return samples.overflows() + events.overflows(); }
};

} // namespace ns::test
