#pragma once
// EMCY history: the last kCapacity emergency messages of all nodes, oldest first, plus totals.
// Fixed capacity, no allocation: filled from the real-time read path.
#include "hardware/canopen/canopen_codec.hpp"

#include <array>
#include <cstddef>
#include <cstdint>

namespace ns::canopen {

struct EmcyRecord {
    std::int64_t timeNs = 0; ///< receive time
    int bus = 0;
    std::uint8_t nodeId = 0;
    Emcy emcy{};
    const char* describe() const { return describeEmcy(emcy.errorCode); }
};

class EmcyHistory {
public:
    static constexpr std::size_t kCapacity = 64;
    void push(const EmcyRecord& r);
    std::size_t size() const { return count_; }
    /// i = 0 is the oldest kept record.
    const EmcyRecord& at(std::size_t i) const { return ring_[(head_ + i) % kCapacity]; }
    const EmcyRecord* latest() const { return count_ ? &at(count_ - 1) : nullptr; }
    std::uint64_t total() const { return total_; }
    std::uint64_t overwritten() const { return total_ - count_; }
    void clear() { head_ = count_ = 0; }

private:
    std::array<EmcyRecord, kCapacity> ring_{};
    std::size_t head_ = 0, count_ = 0;
    std::uint64_t total_ = 0;
};

} // namespace ns::canopen
