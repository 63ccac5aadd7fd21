#include "core/procedure/force_controlled_insertion.hpp"

#include <algorithm>
#include <cmath>

namespace ns {

ForceControlledInsertion::ForceControlledInsertion(const ForceControlledInsertionConfig& config, double period)
    : config_(config), period_(period)
{
}

void ForceControlledInsertion::start(double depth)
{
    depth_ = std::clamp(std::isfinite(depth) ? depth : 0.0, 0.0, config_.maxDepth);
    speed_ = 0;
    active_ = true;
}

InsertionOutput ForceControlledInsertion::update(double force)
{
    InsertionOutput out;
    if (!active_) {
        speed_ = 0;
        out.depthTarget = depth_;
        return out;
    }
    // Desired speed from the force margin: full speed below the band, zero at the hold point,
    // back-off above it (reaching the full back-off speed one band above the hold point).
    double desired = config_.speed;
    if (!std::isfinite(force)) {
        desired = 0; // no trustworthy force: stop where we are
        out.flags |= kInsertionForceLimited;
    } else {
        const double margin = config_.forceLimit - config_.holdMargin - force;
        if (margin < config_.band) {
            out.flags |= kInsertionForceLimited;
            if (margin >= 0) {
                desired = config_.speed * margin / config_.band;
            } else {
                desired = -config_.backoffSpeed * std::min(1.0, -margin / config_.band);
                out.flags |= kInsertionBackingOff;
            }
        }
    }
    // Slowing down for the force is immediate; speeding up is acceleration limited.
    const double dv = config_.acceleration * period_;
    if (desired > speed_) {
        speed_ = std::min(desired, speed_ + dv);
    } else {
        speed_ = desired;
    }
    depth_ += speed_ * period_;
    if (depth_ >= config_.maxDepth) {
        depth_ = config_.maxDepth;
        speed_ = std::min(speed_, 0.0);
        out.flags |= kInsertionAtMaxDepth;
    }
    if (depth_ < 0) {
        depth_ = 0;
        speed_ = std::max(speed_, 0.0);
    }
    out.depthTarget = depth_;
    out.speed = speed_;
    return out;
}

} // namespace ns
