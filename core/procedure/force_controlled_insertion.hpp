#pragma once
// Force-controlled insertion (an optional mode; the paper's "future work"): the needle advances
// at a commanded speed while the axial force stays under a set limit. The speed is scaled down
// linearly over a band below the limit and is zero at limit - holdMargin; the margin covers
// sensor noise, the drive's lag and, above all, the cutting force that comes back each time the
// needle moves again (a stick-slip cycle of about one cutting force), so the force stays under
// the limit, not on it. Above the hold point
// that it backs off slowly. Speeding up is acceleration limited, slowing down immediate; the
// depth target stays in [0, maxDepth]. One update() per cycle; real-time safe.
#include <cstdint>

namespace ns {

struct ForceControlledInsertionConfig {
    double speed = 0.002;     ///< m/s, commanded insertion speed
    double forceLimit = 2.0;  ///< N, axial force kept under this
    double band = 0.4;        ///< N, below the hold point: speed falls linearly to zero
    double holdMargin = 0.25; ///< N, held at limit - holdMargin: noise, drive lag and the cutting force that returns
                              ///< whenever the needle moves again (0.18 N in gelatin)
    double backoffSpeed = 0.0005; ///< m/s, retreat speed at (and beyond) limit + band
    double acceleration = 0.05;   ///< m/s^2, on the speed
    double maxDepth = 0.080;      ///< m
};

enum InsertionFlag : std::uint8_t {
    kInsertionForceLimited = 1u << 0, ///< the force band reduced the speed
    kInsertionBackingOff = 1u << 1,   ///< above the limit: retreating
    kInsertionAtMaxDepth = 1u << 2,
};

struct InsertionOutput {
    double depthTarget = 0; ///< m, for the needle drive (CSP)
    double speed = 0;       ///< m/s, the current commanded speed (negative: backing off)
    std::uint8_t flags = 0;
};

class ForceControlledInsertion {
public:
    ForceControlledInsertion(const ForceControlledInsertionConfig& config, double period);

    /// Starts from the current depth target (m) at zero speed.
    void start(double depth);
    void stop() { active_ = false; }
    bool active() const { return active_; }

    /// force: filtered axial force (N, positive resisting insertion). Inactive: holds the target.
    InsertionOutput update(double force);

private:
    ForceControlledInsertionConfig config_;
    double period_;
    bool active_ = false;
    double depth_ = 0;
    double speed_ = 0;
};

} // namespace ns
