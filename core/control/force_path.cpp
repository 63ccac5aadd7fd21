#include "core/control/force_path.hpp"

#include <algorithm>
#include <cmath>

namespace ns {
namespace {

double moveToward(double from, double to, double maxStep, bool& limited)
{
    const double d = to - from;
    if (d > maxStep) {
        limited = true;
        return from + maxStep;
    }
    if (d < -maxStep) {
        limited = true;
        return from - maxStep;
    }
    return to;
}

} // namespace

double requiredHandleDamping(double skinStiffness, double motionScale, double forceScale, double period,
                             double cutoffHz, double slaveLag)
{
    const double k = forceScale * skinStiffness / motionScale;
    return k * (1.5 * period + Butterworth2::groupDelay(cutoffHz) + slaveLag);
}

ForcePath::ForcePath(const ForcePathConfig& config, double period) : config_(config), period_(period)
{
    lowPass_.design(config_.cutoffHz, 1.0 / period_);
    reflectLowPass_.design(reflectionCutoff(), 1.0 / period_);
    // First-order low-pass on the velocity: alpha = 1 - exp(-2 pi fc T).
    velocityAlpha_ = config_.velocityCutoffHz > 0
                         ? 1.0 - std::exp(-2.0 * 3.14159265358979323846 * config_.velocityCutoffHz * period_)
                         : 1.0;
}

double ForcePath::reflectionCutoff() const
{
    return config_.reflectionCutoffHz > 0 ? config_.reflectionCutoffHz : config_.cutoffHz;
}

void ForcePath::requestTare()
{
    tareRemaining_ = std::max(1, config_.tareSamples);
    tareSum_ = 0;
}

void ForcePath::reset()
{
    lowPass_.clear();
    reflectLowPass_.clear();
    havePosition_ = false;
    velocity_ = 0;
    reflected_ = 0;
    output_ = 0;
}

ForcePathOutput ForcePath::update(const ForcePathInput& in)
{
    ForcePathOutput out;
    double force = in.needleForce;
    double position = in.handlePosition;
    if (!std::isfinite(force)) {
        force = lastForce_;
        out.flags |= kForceNonFinite;
    }
    if (!std::isfinite(position)) {
        position = havePosition_ ? lastPosition_ : 0.0;
        out.flags |= kForceNonFinite;
    }

    // Handle velocity: differentiated position, first-order filtered.
    if (havePosition_) {
        const double raw = (position - lastPosition_) / period_;
        velocity_ += velocityAlpha_ * (raw - velocity_);
    }
    lastPosition_ = position;
    havePosition_ = true;

    const bool sensorOk = in.sensorValid && std::isfinite(in.needleForce);
    if (!in.sensorValid) out.flags |= kForceSensorInvalid;
    if (sensorOk) lastForce_ = force;

    // Tare: average the raw samples; the reflected force is held at zero meanwhile.
    if (tareRemaining_ > 0 && sensorOk) {
        tareSum_ += force;
        if (--tareRemaining_ == 0) {
            bias_ = tareSum_ / std::max(1, config_.tareSamples);
            lowPass_.reset(force - bias_);
            reflectLowPass_.reset(force - bias_);
        }
    }
    const bool taringNow = tareRemaining_ > 0;
    if (taringNow) out.flags |= kForceTaring;

    out.bias = bias_;
    out.needleForceTared = force - bias_;
    out.needleForceFiltered = sensorOk ? lowPass_.step(out.needleForceTared) : lowPass_.output();
    const double forReflection = sensorOk ? reflectLowPass_.step(out.needleForceTared) : reflectLowPass_.output();

    // Reflected force: scaled and saturated, then rate limited (toward 0 while taring or invalid).
    const double sat = config_.handleSaturation;
    double target = 0;
    if (sensorOk && !taringNow) {
        target = config_.scale * forReflection;
        if (target > sat || target < -sat) {
            target = std::clamp(target, -sat, sat);
            out.flags |= kForceSaturated;
        }
    }
    bool limited = false;
    reflected_ = moveToward(reflected_, target, config_.rateLimit * period_, limited);
    if (limited) out.flags |= kForceRateLimited;
    out.reflectedForce = reflected_;

    out.handleVelocity = velocity_;
    out.dampingForce = config_.damping * velocity_;
    double command = reflected_ + out.dampingForce;
    if (command > sat || command < -sat) {
        command = std::clamp(command, -sat, sat);
        out.flags |= kForceSaturated;
    }
    if (in.rampToZero) {
        // Safety reaction: the whole command goes to zero at the rate limit, whatever it was.
        bool dummy = false;
        command = moveToward(output_, 0.0, config_.rateLimit * period_, dummy);
        out.flags |= kForceRampingToZero;
        reflected_ = std::clamp(reflected_, -std::abs(command), std::abs(command));
    }
    output_ = command;
    out.handleForce = command;
    return out;
}

} // namespace ns
