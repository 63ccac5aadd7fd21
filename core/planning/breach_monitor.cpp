#include "core/planning/breach_monitor.hpp"

#include <algorithm>
#include <limits>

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
    setStructure(c.from, c.to, c.radius);
}

void BreachMonitor::setStructure(const Vec3& from, const Vec3& to, double radius)
{
    from_ = from;
    to_ = to;
    radius_ = radius;
    hasStructure_ = true;
    level_ = BreachLevel::Clear;
    distance_ = std::numeric_limits<double>::quiet_NaN(); // until the first update
    minDistance_ = 1e9;
}

void BreachMonitor::clearStructure()
{
    hasStructure_ = false;
    level_ = BreachLevel::Clear;
}

BreachLevel BreachMonitor::update(const Vec3& tip)
{
    if (!hasStructure_) return level_;
    // A non-finite tip is treated as at the wall: the conservative answer.
    return classify(tip.allFinite() ? distanceToSegment(tip, from_, to_) - radius_ : 0.0);
}

BreachLevel BreachMonitor::updateShaft(const Vec3& base, const Vec3& tip)
{
    if (!hasStructure_) return level_;
    const bool finite = base.allFinite() && tip.allFinite();
    return classify(finite ? segmentDistance(base, tip, from_, to_) - radius_ : 0.0);
}

BreachLevel BreachMonitor::classify(double distance)
{
    distance_ = distance;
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
