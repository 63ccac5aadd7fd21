#include "core/planning/breach_monitor.hpp"

#include <algorithm>

namespace ns::planning {

const char* toString(BreachLevel l)
{
    switch (l) {
    case BreachLevel::Clear: return "clear";
    case BreachLevel::Warning: return "warning";
    case BreachLevel::Hold: return "hold";
    }
    return "unknown";
}

void BreachMonitor::setStructure(const Capsule& c)
{
    from_ = c.from;
    to_ = c.to;
    radius_ = c.radius;
    hasStructure_ = true;
}

BreachLevel BreachMonitor::update(const Vec3& tip)
{
    if (!hasStructure_) return level_;
    // A non-finite tip is treated as at the wall: the conservative answer.
    distance_ = tip.allFinite() ? distanceToSegment(tip, from_, to_) - radius_ : 0.0;
    minDistance_ = std::min(minDistance_, distance_);
    if (level_ == BreachLevel::Hold) return level_; // latched
    if (distance_ <= config_.hold) {
        level_ = BreachLevel::Hold;
        ++holds_;
    } else if (distance_ <= config_.warning) {
        if (level_ == BreachLevel::Clear) ++warnings_;
        level_ = BreachLevel::Warning;
    } else if (level_ == BreachLevel::Warning && distance_ > config_.warning + config_.hysteresis) {
        level_ = BreachLevel::Clear;
    }
    return level_;
}

void BreachMonitor::reset()
{
    level_ = BreachLevel::Clear;
    minDistance_ = 1e9;
}

} // namespace ns::planning
