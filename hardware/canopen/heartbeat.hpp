#pragma once
// Heartbeat (CiA 301 7.2.8.3.2.2): the console consumes every node's heartbeat with a per-node
// timeout (factor x the node's producer period) and produces its own at its period.
// Times in ns of the bus clock. No allocation.
#include "hardware/canopen/canopen_codec.hpp"

#include <cstdint>

namespace ns::canopen {

/// Watches one producer: last state, last time seen, boot-ups, timeouts (counted once per loss).
class HeartbeatConsumer {
public:
    void setTimeout(std::int64_t timeoutNs) { timeoutNs_ = timeoutNs; }
    std::int64_t timeoutNs() const { return timeoutNs_; }

    /// A heartbeat or boot-up message (state BootUp) arrived at nowNs.
    void onHeartbeat(NmtWireState state, std::int64_t nowNs);
    /// Re-evaluates the timeout; returns true once when the heartbeat is newly lost.
    bool poll(std::int64_t nowNs);

    bool seen() const { return seen_; }
    /// Heartbeat seen and not older than the timeout.
    bool alive(std::int64_t nowNs) const { return seen_ && nowNs - lastNs_ <= timeoutNs_; }
    /// Seconds since the last heartbeat (0 before the first one).
    double ageSeconds(std::int64_t nowNs) const { return seen_ ? static_cast<double>(nowNs - lastNs_) * 1e-9 : 0.0; }
    NmtWireState lastState() const { return state_; }
    std::int64_t lastNs() const { return lastNs_; }
    std::uint32_t bootUps() const { return bootUps_; }
    std::uint32_t losses() const { return losses_; }
    /// Forgets what was seen (e.g. before a reset communication); counters are kept.
    void forget()
    {
        seen_ = false;
        lost_ = false;
    }

private:
    std::int64_t timeoutNs_ = 60'000'000;
    std::int64_t lastNs_ = 0;
    NmtWireState state_ = NmtWireState::BootUp;
    bool seen_ = false;
    bool lost_ = false;
    std::uint32_t bootUps_ = 0;
    std::uint32_t losses_ = 0;
};

/// Produces one node's heartbeat at a fixed period.
class HeartbeatProducer {
public:
    void configure(std::uint8_t nodeId, std::int64_t periodNs)
    {
        nodeId_ = nodeId;
        periodNs_ = periodNs;
    }
    /// True when a heartbeat is due at nowNs (and schedules the next one); period 0 = never.
    bool due(std::int64_t nowNs);
    CanFrame frame(NmtWireState state) const { return encodeHeartbeat(nodeId_, state); }
    std::uint8_t nodeId() const { return nodeId_; }
    std::int64_t periodNs() const { return periodNs_; }
    void restart() { started_ = false; }

private:
    std::uint8_t nodeId_ = 0x7F;
    std::int64_t periodNs_ = 0;
    std::int64_t nextNs_ = 0;
    bool started_ = false;
};

} // namespace ns::canopen
