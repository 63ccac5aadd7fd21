#include "hardware/canopen/heartbeat.hpp"

namespace ns::canopen {

void HeartbeatConsumer::onHeartbeat(NmtWireState state, std::int64_t nowNs)
{
    if (state == NmtWireState::BootUp) ++bootUps_;
    state_ = state;
    lastNs_ = nowNs;
    seen_ = true;
    lost_ = false;
}

bool HeartbeatConsumer::poll(std::int64_t nowNs)
{
    if (!seen_ || lost_) return false;
    if (nowNs - lastNs_ > timeoutNs_) {
        lost_ = true;
        ++losses_;
        return true;
    }
    return false;
}

bool HeartbeatProducer::due(std::int64_t nowNs)
{
    if (periodNs_ <= 0) return false;
    if (!started_) {
        started_ = true;
        nextNs_ = nowNs + periodNs_;
        return true;
    }
    if (nowNs < nextNs_) return false;
    // Keep the phase; after a long stall send once and resynchronise instead of bursting.
    nextNs_ += periodNs_;
    if (nextNs_ <= nowNs) nextNs_ = nowNs + periodNs_;
    return true;
}

} // namespace ns::canopen
