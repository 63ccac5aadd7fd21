#include "core/procedure/puncture_detector.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace ns {
namespace {

void copyName(std::array<char, 24>& dst, const char* src)
{
    dst.fill('\0');
    if (src) std::strncpy(dst.data(), src, dst.size() - 1);
}

} // namespace

bool PhantomLayout::addLayer(const char* name, double thickness)
{
    if (layerCount >= kMaxLayers) return false;
    copyName(layers[layerCount].name, name);
    layers[layerCount].thickness = thickness;
    ++layerCount;
    return true;
}

void PhantomLayout::setTarget(const char* name, double nearDepth, double farDepth)
{
    hasTarget = true;
    copyName(targetName, name);
    targetNear = nearDepth;
    targetFar = farDepth;
}

PhantomLayout PhantomLayout::defaults()
{
    PhantomLayout p;
    p.addLayer("skin", 0.0015);
    p.addLayer("gelatin", 0.060);
    p.setTarget("almond", 0.040 - 0.0045, 0.040 + 0.0045);
    return p;
}

LayerRef layerAt(const PhantomLayout& layout, double depth)
{
    LayerRef r;
    if (!std::isfinite(depth) || depth < layout.surfaceDepth) return r;
    if (layout.hasTarget && depth >= layout.targetNear && depth <= layout.targetFar) {
        r.kind = LayerKind::Target;
        r.name = layout.targetName;
        return r;
    }
    double top = layout.surfaceDepth;
    for (std::size_t i = 0; i < layout.layerCount; ++i) {
        const double bottom = top + layout.layers[i].thickness;
        if (depth < bottom) {
            r.kind = LayerKind::Layer;
            r.index = static_cast<int>(i);
            r.name = layout.layers[i].name;
            return r;
        }
        top = bottom;
    }
    r.kind = LayerKind::Beyond;
    copyName(r.name, "beyond the phantom");
    return r;
}

PunctureDetector::PunctureDetector(const PunctureDetectorConfig& config, double period, const PhantomLayout& layout)
    : config_(config), layout_(layout)
{
    const double n = std::round(config_.window / period);
    windowSamples_ = static_cast<std::size_t>(std::clamp(n, 2.0, static_cast<double>(kMaxWindow)));
    historySamples_ = std::min(kMaxWindow, 2 * windowSamples_);
    refractorySamples_ = static_cast<std::size_t>(std::max(0.0, std::round(config_.refractory / period)));
}

void PunctureDetector::reset()
{
    head_ = filled_ = quiet_ = 0;
    count_ = 0;
    last_ = PunctureEvent{};
}

bool PunctureDetector::update(double force, double depth, double time)
{
    if (!std::isfinite(force) || !std::isfinite(depth)) return false;
    force_[head_] = force;
    depth_[head_] = depth;
    head_ = (head_ + 1) % historySamples_;
    if (filled_ < historySamples_) ++filled_;
    if (quiet_ > 0) {
        --quiet_;
        if (quiet_ == 0) filled_ = 1; // look again from here: forget the drop already reported
        return false;
    }
    const auto back = [&](std::size_t k) { return (head_ + historySamples_ - 1 - k) % historySamples_; };
    // Peak within the window (a fixed, small scan: 20 samples at 1 kHz by default).
    double peak = -1e300, peakDepth = depth;
    const std::size_t inWindow = std::min(filled_, windowSamples_);
    for (std::size_t k = 0; k < inWindow; ++k) {
        const std::size_t i = back(k);
        if (force_[i] > peak) {
            peak = force_[i];
            peakDepth = depth_[i];
        }
    }
    // How far the needle backed off over the last two windows (the filtered force lags its cause,
    // so the look-back is longer than the drop's window): the largest fall of the depth from an
    // earlier sample to a later one.
    double deepest = -1e300, retreat = 0;
    for (std::size_t k = filled_; k-- > 0;) {
        const double d = depth_[back(k)];
        deepest = std::max(deepest, d);
        retreat = std::max(retreat, deepest - d);
    }
    if (peak < config_.minPeak) return false;
    const double drop = peak - force;
    if (drop < std::max(config_.minDrop, config_.dropFraction * peak)) return false;
    if (retreat > config_.maxRetreat) return false; // unloading by a retreat, not a rupture

    last_.time = time;
    last_.peakForce = peak;
    last_.forceAfter = force;
    last_.depth = depth;
    last_.peakDepth = peakDepth;
    last_.layer = layerAt(layout_, depth);
    ++count_;
    quiet_ = refractorySamples_;
    if (quiet_ == 0) filled_ = 1;
    return true;
}

} // namespace ns
