#pragma once
// The force path from the needle's force sensor to the operator's hand, one call per cycle:
//   tare (bias = mean of N samples, on request) -> 2nd-order Butterworth low-pass (bilinear,
//   pre-warped) -> scaling (handle N per needle N, default 1:1) -> saturation (default 5 N)
//   -> rate limit (N/s) -> + handle damping b * v -> saturation again.
// Signs: needle force positive resisting insertion; handle velocity positive in the insertion
// direction; handle force positive pushing the hand back (against insertion). SI units.
//
// Why the damping, and how much (the stability argument, tested in tst_force_path):
// the operator feels the skin through a loop, not a rigid spring. With motion scaling m (handle
// m per needle m), force scaling s and a skin stiffness k at the needle, the hand meets a spring
// K = s k / m, seen with a delay tau = T/2 (zero-order hold, Colgate & Schenkel's K T / 2 term)
// + T (one cycle from the sensor read to the command write) + sqrt(2) / (2 pi fc) (the filter's
// group delay) + tau_s (the needle drive's position lag). A delayed spring K x(t - tau) is
// K x - K tau xdot to first order: it adds a NEGATIVE damping K tau, which makes a lightly held
// handle bounce on the skin (chatter: the contact repeatedly lost and regained). The loop is
// stable when the damping at the handle exceeds it:
//     b + B_hand > K (1.5 T + sqrt(2) / (2 pi fc) + tau_s)        (Colgate: b > K T / 2 + B)
// and, without relying on the operator's own damping B_hand, b > K tau. requiredHandleDamping()
// computes that bound; the configuration default (12 N s/m) exceeds it for the stiffest contact
// of the default phantom, the almond (k up to 1.42 N/mm at the needle, m = 2, s = 1, T = 1 ms,
// fc = 30 Hz, tau_s = 5 ms: K = 710 N/m, tau = 14 ms, bound 9.9 N s/m; the skin alone, 0.39 N/mm,
// needs 2.7) while costing the operator only 0.12 N at 10 mm/s. With the earlier 4 N s/m the
// handle chattered on the almond at 7 Hz (0-3 N).
// The damping acts on the handle velocity measured at the master (no filter delay), so it is
// not itself subject to the delay; it is bounded by the sampled-damper limit b < 2 m_h / T.
#include "core/control/butterworth.hpp"

#include <cstdint>

namespace ns {

struct ForcePathConfig {
    int tareSamples = 200; ///< samples averaged by a tare
    double cutoffHz = 30;  ///< low-pass cut-off of the measured force (display, puncture detection)
    /// Low-pass cut-off of the reflected force (the haptic channel, inside the loop through the
    /// operator's hand: its group delay counts in the stability bound; 0 = cutoffHz).
    double reflectionCutoffHz = 200;
    double scale = 1.0;            ///< handle force per needle force
    double handleSaturation = 5;   ///< N, |handle force| limit
    double rateLimit = 200;        ///< N/s, on the reflected force (also the ramp-to-zero rate)
    double damping = 12;           ///< N s/m on the handle
    double velocityCutoffHz = 100; ///< first-order filter on the differentiated handle position
};

/// The damping bound above: K (1.5 T + filter group delay + slaveLag), K = forceScale *
/// skinStiffness / motionScale (N/m at the handle). Inputs in SI (N/m, s, Hz).
double requiredHandleDamping(double skinStiffness, double motionScale, double forceScale, double period,
                             double cutoffHz, double slaveLag);

enum ForcePathFlag : std::uint8_t {
    kForceTaring = 1u << 0,        ///< a tare is collecting samples (reflected force held at 0)
    kForceSaturated = 1u << 1,     ///< the saturation clipped the command
    kForceRateLimited = 1u << 2,   ///< the rate limit held back the reflected force
    kForceRampingToZero = 1u << 3, ///< a safety reaction is ramping the handle force to zero
    kForceSensorInvalid = 1u << 4, ///< sensor input flagged invalid (reflection ramps to zero)
    kForceNonFinite = 1u << 5,     ///< a non-finite input was replaced (last good value kept)
};

struct ForcePathInput {
    double needleForce = 0;    ///< N, raw sensor value (SI)
    double handlePosition = 0; ///< m along the handle stroke
    bool sensorValid = true;   ///< false: overload, fault or stale (reflection ramps to zero)
    bool rampToZero = false;   ///< safety reaction: ramp the whole handle force to zero
};

struct ForcePathOutput {
    double handleForce = 0;         ///< N, the command for the handle drive
    double reflectedForce = 0;      ///< N, scaled, saturated, rate-limited part (no damping)
    double dampingForce = 0;        ///< N, b * v
    double needleForceTared = 0;    ///< N, sensor - bias
    double needleForceFiltered = 0; ///< N, tared and low-passed (for display and puncture detection)
    double handleVelocity = 0;      ///< m/s, filtered
    double bias = 0;                ///< N, current tare
    std::uint8_t flags = 0;         ///< ForcePathFlag bits
};

class ForcePath {
public:
    /// period in s. Configuration is assumed validated (core/config/control_config).
    ForcePath(const ForcePathConfig& config, double period);

    /// Starts a tare: the next tareSamples sensor values are averaged into the bias.
    void requestTare();
    bool taring() const { return tareRemaining_ > 0; }
    double bias() const { return bias_; }
    void setBias(double bias) { bias_ = bias; }
    /// Forgets the filter, velocity and rate-limit state (keeps the bias).
    void reset();

    /// One cycle. Real-time safe.
    ForcePathOutput update(const ForcePathInput& in);

    const ForcePathConfig& config() const { return config_; }
    /// The cut-off of the reflected force's low-pass (reflectionCutoffHz, or cutoffHz when 0).
    double reflectionCutoff() const;

private:
    ForcePathConfig config_;
    double period_;
    Butterworth2 lowPass_;        ///< measured force, cutoffHz
    Butterworth2 reflectLowPass_; ///< reflected force, reflectionCutoffHz
    double velocityAlpha_ = 1;
    int tareRemaining_ = 0;
    double tareSum_ = 0;
    double bias_ = 0;
    double lastForce_ = 0;
    double lastPosition_ = 0;
    bool havePosition_ = false;
    double velocity_ = 0;
    double reflected_ = 0; ///< rate-limited reflected force of the last cycle
    double output_ = 0;    ///< last handle force command
};

} // namespace ns
