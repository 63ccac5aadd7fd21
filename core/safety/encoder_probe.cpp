#include "core/safety/encoder_probe.hpp"

#include <algorithm>
#include <cmath>

namespace ns {

namespace {

std::uint32_t cyclesOf(double seconds, double period)
{
    return static_cast<std::uint32_t>(std::max(1.0, std::round(seconds / period)));
}

} // namespace

EncoderProbe::EncoderProbe(const EncoderProbeConfig& config, double period)
    : config_(config), pulseCycles_(cyclesOf(config.pulse, period)), settleCycles_(cyclesOf(config.settle, period))
{
}

void EncoderProbe::start()
{
    active_ = config_.torque > 0;
    chain_ = 0;
    cycle_ = 0;
}

EncoderProbeResult EncoderProbe::update(const std::array<double, 4>& raw, std::array<double, 4>& torque)
{
    torque.fill(0);
    if (!active_) return {};
    if (cycle_ == 0) {
        min_ = raw;
        max_ = raw;
    }
    for (std::size_t m = 0; m < 4; ++m) {
        min_[m] = std::min(min_[m], raw[m]);
        max_[m] = std::max(max_[m], raw[m]);
    }
    const auto k = static_cast<std::size_t>(chain_);
    if (cycle_ < pulseCycles_)
        torque[k] = config_.torque;
    else if (cycle_ < 2 * pulseCycles_)
        torque[k] = -config_.torque;
    ++cycle_;
    if (cycle_ < 2 * pulseCycles_ + settleCycles_) return {};
    // The chain's window is over: judge it, then the next chain (or the end).
    const EncoderProbeResult r = judge();
    cycle_ = 0;
    if (++chain_ == 4) {
        active_ = false;
        ++completed_;
    }
    return r;
}

EncoderProbeResult EncoderProbe::judge()
{
    const auto k = static_cast<std::size_t>(chain_);
    double others = 0;
    for (std::size_t m = 0; m < 4; ++m)
        if (m != k) others = std::max(others, max_[m] - min_[m]);
    if (others < config_.minMotion) {
        // Nothing moved: a clamped hand or a blocked mechanism. The reading tells nothing.
        ++inconclusive_;
        return {};
    }
    if (max_[k] == min_[k]) return {chain_, others};
    return {};
}

} // namespace ns
