#pragma once
// Puncture detection from the axial needle force: a sharp drop after a rise (Okamura, Simone &
// O'Leary 2004: a layer deflects and pushes back until it ruptures; the force then falls to the
// cutting + friction level). A puncture is reported when, within a short window, the force has
// fallen from a peak of at least minPeak by at least max(minDrop, dropFraction * peak). Slow
// changes (friction growing with depth, relaxation, retraction) never fall that far inside the
// window, and sensor noise (5 mN RMS) is two orders of magnitude below minDrop. After an event
// the detector waits `refractory` before it looks again, so one rupture is one event. A drop
// while the needle has backed off since the peak (by more than maxRetreat) is not a rupture: the
// tissue is unloading because the needle retreats (measured: a haptic loop bouncing the needle
// off the almond at 3 mm/s of handle gave drops of 0.6-0.9 N in 20 ms with the needle 0.3 mm back).
//
// The event names the layer the tip is now in, from the depth at detection and the phantom's
// layout given as plain numbers (no hardware include): after a rupture the tip has jumped
// forward by the released deflection, so the measured depth lies in the next layer.
#include <array>
#include <cstdint>

namespace ns {

struct PhantomLayer {
    std::array<char, 24> name{};
    double thickness = 0; ///< m, along the needle
};

/// Layers from the surface inward plus an optional target interval along the needle's line.
struct PhantomLayout {
    static constexpr std::size_t kMaxLayers = 6;
    double surfaceDepth = 0; ///< m, needle depth at which the tip meets the surface (RCM on the skin: 0)
    std::array<PhantomLayer, kMaxLayers> layers{};
    std::size_t layerCount = 0;
    bool hasTarget = false;
    std::array<char, 24> targetName{};
    double targetNear = 0; ///< m, depth where the needle's line enters the target
    double targetFar = 0;  ///< m, where it leaves it

    /// Adds a layer (name truncated to 23 characters); false when full.
    bool addLayer(const char* name, double thickness);
    void setTarget(const char* name, double nearDepth, double farDepth);
    /// The skin (1.5 mm) over gelatin (60 mm) with the almond 35.5-44.5 mm deep (TISSUE_MODEL.md).
    static PhantomLayout defaults();
};

enum class LayerKind : std::uint8_t { Outside, Layer, Target, Beyond };
struct LayerRef {
    LayerKind kind = LayerKind::Outside;
    int index = -1;                                               ///< with Layer: index into layers
    std::array<char, 24> name{'o', 'u', 't', 's', 'i', 'd', 'e'}; ///< a copy (events stay self-contained)
};
/// Which layer a tip at `depth` is in; the target interval wins over the layer around it.
LayerRef layerAt(const PhantomLayout& layout, double depth);

struct PunctureDetectorConfig {
    double minPeak = 0.5;      ///< N, a drop only counts after the force rose to at least this
    double minDrop = 0.3;      ///< N
    double dropFraction = 0.4; ///< of the peak
    double window = 0.020;     ///< s, the drop must happen within this
    double refractory = 0.100; ///< s after an event before detecting again
    /// m: a drop while the needle backed off by more than this (over the last two windows) is the
    /// tissue
    /// unloading (a retraction, the needle bouncing off a stiff target in an oscillating haptic
    /// loop), not a rupture: at a rupture the needle is still advancing (or held) when the force falls.
    double maxRetreat = 0.02e-3; ///< (the phantom's 0.1 mm pre-sliding: 20 um unload < 0.3 N)
};

struct PunctureEvent {
    double time = 0;
    double peakForce = 0;  ///< N, the peak before the drop
    double forceAfter = 0; ///< N, force at detection
    double depth = 0;      ///< m, at detection
    double peakDepth = 0;  ///< m, where the peak was
    LayerRef layer{};      ///< the layer the tip is now in
};

class PunctureDetector {
public:
    static constexpr std::size_t kMaxWindow = 512;

    /// period in s; the window is clamped to kMaxWindow samples.
    PunctureDetector(const PunctureDetectorConfig& config, double period, const PhantomLayout& layout);

    /// One sample (filtered force, N; needle depth, m; time, s). True when a puncture was
    /// detected at this sample; the event is then in lastEvent(). Real-time safe.
    bool update(double force, double depth, double time);
    const PunctureEvent& lastEvent() const { return last_; }
    int count() const { return count_; }
    void reset();

private:
    PunctureDetectorConfig config_;
    PhantomLayout layout_;
    std::size_t windowSamples_ = 1;
    std::size_t historySamples_ = 2; ///< depth look-back: two windows (the filtered force lags)
    std::size_t refractorySamples_ = 0;
    std::array<double, kMaxWindow> force_{};
    std::array<double, kMaxWindow> depth_{};
    std::size_t head_ = 0;
    std::size_t filled_ = 0;
    std::size_t quiet_ = 0; ///< samples left in the refractory period
    PunctureEvent last_{};
    int count_ = 0;
};

} // namespace ns
