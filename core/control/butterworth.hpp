#pragma once
// Second-order Butterworth low-pass, discretised with the bilinear transform with the cut-off
// pre-warped (so the -3 dB point is exactly at the configured frequency). Direct form I, no
// allocation; the state starts at the first input's steady state (no start-up transient).
#include <cmath>
#include <numbers>

namespace ns {

class Butterworth2 {
public:
    Butterworth2() = default;
    /// cutoffHz in (0, sampleRateHz / 2).
    Butterworth2(double cutoffHz, double sampleRateHz) { design(cutoffHz, sampleRateHz); }

    /// Returns false (and leaves a pass-through) when the cut-off is not below Nyquist.
    bool design(double cutoffHz, double sampleRateHz)
    {
        if (!(cutoffHz > 0 && sampleRateHz > 0 && cutoffHz < 0.5 * sampleRateHz)) {
            b0_ = 1;
            b1_ = b2_ = a1_ = a2_ = 0;
            return false;
        }
        const double k = std::tan(std::numbers::pi * cutoffHz / sampleRateHz);
        const double k2 = k * k;
        const double norm = 1.0 / (1.0 + std::numbers::sqrt2 * k + k2);
        b0_ = k2 * norm;
        b1_ = 2.0 * b0_;
        b2_ = b0_;
        a1_ = 2.0 * (k2 - 1.0) * norm;
        a2_ = (1.0 - std::numbers::sqrt2 * k + k2) * norm;
        primed_ = false;
        return true;
    }

    double step(double x)
    {
        if (!primed_) reset(x);
        const double y = b0_ * x + b1_ * x1_ + b2_ * x2_ - a1_ * y1_ - a2_ * y2_;
        x2_ = x1_;
        x1_ = x;
        y2_ = y1_;
        y1_ = y;
        return y;
    }
    /// Sets the state to the steady state of a constant input x.
    void reset(double x)
    {
        x1_ = x2_ = y1_ = y2_ = x;
        primed_ = true;
    }
    void clear() { primed_ = false; }
    double output() const { return y1_; }

    /// Low-frequency group delay of the analogue prototype, sqrt(2) / (2 pi fc), s.
    static double groupDelay(double cutoffHz) { return std::numbers::sqrt2 / (2.0 * std::numbers::pi * cutoffHz); }

private:
    double b0_ = 1, b1_ = 0, b2_ = 0, a1_ = 0, a2_ = 0;
    double x1_ = 0, x2_ = 0, y1_ = 0, y2_ = 0;
    bool primed_ = false;
};

} // namespace ns
