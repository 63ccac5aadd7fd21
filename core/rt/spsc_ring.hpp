#pragma once
// A bounded lock-free single-producer / single-consumer ring of trivially copyable T (samples
// from the control thread to the recorder, operator commands from the GUI to the control
// thread). N is a power of two. A push into a full ring is refused and counted: the overflow
// count is readable from either side, so a loss is always visible, never silent.
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace ns {

template <typename T, std::size_t N> class SpscRing {
    static_assert(N >= 2 && (N & (N - 1)) == 0, "SpscRing capacity N must be a power of two");
    static_assert(std::is_trivially_copyable_v<T>, "SpscRing<T, N> needs a trivially copyable T");

public:
    SpscRing() = default;
    SpscRing(const SpscRing&) = delete;
    SpscRing& operator=(const SpscRing&) = delete;

    static constexpr std::size_t capacity() { return N; }

    /// Producer only. False (and the overflow counter incremented) when the ring is full.
    bool push(const T& value)
    {
        const std::uint64_t head = head_.load(std::memory_order_relaxed);
        if (head - tailCache_ >= N) {
            tailCache_ = tail_.load(std::memory_order_acquire);
            if (head - tailCache_ >= N) {
                overflows_.fetch_add(1, std::memory_order_relaxed);
                return false;
            }
        }
        slots_[head & kMask] = value;
        head_.store(head + 1, std::memory_order_release);
        return true;
    }

    /// Consumer only. False when empty.
    bool pop(T& out)
    {
        const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
        if (tail == headCache_) {
            headCache_ = head_.load(std::memory_order_acquire);
            if (tail == headCache_) return false;
        }
        out = slots_[tail & kMask];
        tail_.store(tail + 1, std::memory_order_release);
        return true;
    }

    /// Consumer only: pops up to maxCount items into out; returns how many.
    std::size_t popBatch(T* out, std::size_t maxCount)
    {
        const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
        headCache_ = head_.load(std::memory_order_acquire);
        std::uint64_t available = headCache_ - tail;
        const std::size_t n = available < maxCount ? static_cast<std::size_t>(available) : maxCount;
        for (std::size_t i = 0; i < n; ++i)
            out[i] = slots_[(tail + i) & kMask];
        tail_.store(tail + n, std::memory_order_release);
        return n;
    }

    /// Items currently queued (exact from either side's own point of view, approximate otherwise).
    std::size_t size() const
    {
        const std::uint64_t tail = tail_.load(std::memory_order_acquire);
        const std::uint64_t head = head_.load(std::memory_order_acquire);
        return static_cast<std::size_t>(head - tail);
    }
    bool empty() const { return size() == 0; }

    /// Pushes refused because the ring was full, since construction.
    std::uint64_t overflowCount() const { return overflows_.load(std::memory_order_relaxed); }
    /// Pushes accepted since construction.
    std::uint64_t pushedCount() const { return head_.load(std::memory_order_acquire); }

private:
    static constexpr std::uint64_t kMask = N - 1;
    alignas(64) std::atomic<std::uint64_t> head_{0}; // written by the producer
    std::uint64_t tailCache_ = 0;                    // producer's view of tail_
    std::atomic<std::uint64_t> overflows_{0};
    alignas(64) std::atomic<std::uint64_t> tail_{0}; // written by the consumer
    std::uint64_t headCache_ = 0;                    // consumer's view of head_
    alignas(64) std::array<T, N> slots_{};
};

} // namespace ns
