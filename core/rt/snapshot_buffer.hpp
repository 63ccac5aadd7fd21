#pragma once
// The latest value of a trivially copyable T, published by one writer (the control thread) and
// read by any number of readers (GUI, diagnostics) without locks: a seqlock. The writer never
// waits; a reader retries when it overlapped a write. The payload is stored as relaxed atomic
// words, so concurrent access is race-free in the C++ memory model (and under ThreadSanitizer).
// Eigen matrices are not trivially copyable: a snapshot carries poses as std::array<double, N>.
#include <array>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace ns {

template <typename T> class SnapshotBuffer {
    static_assert(std::is_trivially_copyable_v<T>, "SnapshotBuffer<T> needs a trivially copyable T");
    static_assert(std::is_default_constructible_v<T>, "SnapshotBuffer<T> needs a default-constructible T");

public:
    SnapshotBuffer() { write(T{}); }
    SnapshotBuffer(const SnapshotBuffer&) = delete;
    SnapshotBuffer& operator=(const SnapshotBuffer&) = delete;

    /// Writer only (one thread). Wait-free, no allocation.
    void write(const T& value)
    {
        std::array<std::uint64_t, kWords> words{};
        std::memcpy(words.data(), &value, sizeof(T));
        // Odd = write in progress. The acquire RMW keeps the data stores after it; release data
        // stores let a reader that sees new data also see the odd sequence (no fences: TSan-clean).
        const std::uint64_t s = sequence_.fetch_add(1, std::memory_order_acq_rel);
        for (std::size_t i = 0; i < kWords; ++i)
            data_[i].store(words[i], std::memory_order_release);
        sequence_.store(s + 2, std::memory_order_release);
    }

    /// One attempt: true and out filled when no write overlapped the read.
    bool tryRead(T& out) const
    {
        const std::uint64_t s1 = sequence_.load(std::memory_order_acquire);
        if (s1 & 1u) return false;
        std::array<std::uint64_t, kWords> words;
        for (std::size_t i = 0; i < kWords; ++i)
            words[i] = data_[i].load(std::memory_order_acquire); // keeps the re-check below after them
        if (sequence_.load(std::memory_order_relaxed) != s1) return false;
        std::memcpy(static_cast<void*>(&out), words.data(), sizeof(T));
        return true;
    }

    /// Retries until a consistent copy is read (a write takes well under a microsecond, so this
    /// ends quickly unless the writer publishes back to back). Returns the number of retries.
    unsigned read(T& out) const
    {
        unsigned retries = 0;
        while (!tryRead(out))
            ++retries;
        return retries;
    }
    T read() const
    {
        T out;
        read(out);
        return out;
    }

    /// Number of completed writes (including the initial default value); lets a reader skip
    /// redrawing when nothing new was published.
    std::uint64_t version() const { return sequence_.load(std::memory_order_acquire) / 2; }

private:
    static constexpr std::size_t kWords = (sizeof(T) + sizeof(std::uint64_t) - 1) / sizeof(std::uint64_t);
    alignas(64) std::atomic<std::uint64_t> sequence_{0};
    alignas(64) std::array<std::atomic<std::uint64_t>, kWords> data_{};
};

} // namespace ns
