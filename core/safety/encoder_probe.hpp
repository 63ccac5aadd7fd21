#pragma once
// A stuck master encoder found at rest: the drive's commanded torque against the measured motion.
//
// The frozen-reading check (frozen_encoder.hpp) needs the hand to turn the stuck joint by about a
// degree; at rest a frozen reading and a still joint look the same. At each engage into align
// (the needle out) the control cycle therefore drives each master chain in turn with a short
// torque doublet (+torque for `pulse`, -torque for `pulse`, then `settle` without torque; the
// other chains free) and watches the four readings over that window:
//
//   - a driven joint of a backdrivable parallel mechanism always turns in the direction of its
//     torque (the quadratic form e_k^T J M^-1 J^T e_k > 0 away from singularities), so a healthy
//     reading changes by at least one count;
//   - if the driven chain's reading did not change at all while another chain's moved by at least
//     `minMotion` (the platform did move), the driven chain's encoder is stuck: an EncoderStuck
//     fault on that chain's node;
//   - if no chain moved by `minMotion` (the hand clamps the handle, or the mechanism is blocked),
//     nothing can be told: the chain counts as inconclusive, never as a fault.
//
// With the defaults (0.05 N m, 10 ms + 10 ms + 10 ms) the platform turns by about 0.1 deg and
// back: dozens of counts of a 131072-count encoder, well below what a hand notices. The whole
// probe takes 4 x 30 ms. Real-time: fixed-size state, no allocation.
#include <array>
#include <cstdint>

namespace ns {

struct EncoderProbeConfig {
    double torque = 0.05;                                   ///< N m per chain (0: the probe is off)
    double pulse = 0.010;                                   ///< s, each half of the doublet
    double settle = 0.010;                                  ///< s, no torque, still watching
    double minMotion = 0.01 * 3.14159265358979323846 / 180; ///< rad, another chain's motion that proves the pulse acted
};

struct EncoderProbeResult {
    int chain = -1;          ///< 0..3: the chain whose reading stood still under its own pulse; -1: none
    double othersMotion = 0; ///< rad, the largest motion of another chain in that window
};

class EncoderProbe {
public:
    EncoderProbe(const EncoderProbeConfig& config, double period);

    /// Starts (or restarts) the probe at chain 0. No effect when the configured torque is 0.
    void start();
    /// Stops it (disengage, a fault): no further torque.
    void stop() { active_ = false; }
    bool active() const { return active_; }

    /// One cycle with this cycle's raw readings (rad, encoder frame); `torque` receives the
    /// probe's joint torque for each chain (N m, kinematic convention; zero when inactive).
    /// Returns a stuck chain at the end of its window, else chain -1.
    EncoderProbeResult update(const std::array<double, 4>& raw, std::array<double, 4>& torque);

    /// Chains the last probe could not judge (nothing moved under their pulse), and the probes run.
    std::uint32_t inconclusive() const { return inconclusive_; }
    std::uint32_t completed() const { return completed_; }

private:
    EncoderProbeConfig config_;
    std::uint32_t pulseCycles_ = 1;
    std::uint32_t settleCycles_ = 1;
    bool active_ = false;
    int chain_ = 0;
    std::uint32_t cycle_ = 0; ///< within the chain's window
    std::array<double, 4> min_{};
    std::array<double, 4> max_{};
    std::uint32_t inconclusive_ = 0;
    std::uint32_t completed_ = 0;

    EncoderProbeResult judge();
};

} // namespace ns
