// The force path: tare, Butterworth low-pass, scaling, saturation, rate limit, handle damping,
// ramp to zero, and the stability argument (a stiff skin contact at 1 kHz with and without damping).
#include "core/control/butterworth.hpp"
#include "core/control/force_path.hpp"

#include <QtTest>
#include <cmath>
#include <random>

using namespace ns;

namespace {

constexpr double kT = 1e-3;

/// Steady-state amplitude of the filter's response to a unit sine at f.
double sineGain(double fc, double f)
{
    Butterworth2 lp(fc, 1.0 / kT);
    double peak = 0;
    const int n = static_cast<int>(20.0 / f / kT) + 4000;
    for (int i = 0; i < n; ++i) {
        const double y = lp.step(std::sin(2 * std::numbers::pi * f * i * kT));
        if (i > n / 2) peak = std::max(peak, std::abs(y));
    }
    return peak;
}

struct ContactRun {
    double peakToPeak = 0;      ///< handle position oscillation over the last 2 s, m
    int contactLosses = 0;      ///< times the needle left the skin after first contact settled
    double minPortEnergy = 0;   ///< J: min over time of the energy absorbed at the handle port
    double finalForce = 0;      ///< N, handle force at the end
    double forcePeakToPeak = 0; ///< N, the sensed needle force over the last 2 s
};

/// A lightly held handle pushing the needle onto a linear skin: hand = mass m on a spring kh
/// (damper bh) to a reference that advances at 20 mm/s and stops 10 mm (handle) past contact;
/// needle depth = handle / 2 through a first-order drive lag tauS; skin force k (depth - 10 mm)+
/// sampled at 1 kHz; the force path's output held for the next period. Hand physics at 50 us.
ContactRun runContact(double damping, double m, double kh, double bh, double kSkin, double tauS = 0.005,
                      double reflectionCutoffHz = ForcePathConfig{}.reflectionCutoffHz)
{
    ForcePathConfig c;
    c.damping = damping;
    c.reflectionCutoffHz = reflectionCutoffHz;
    ForcePath fp(c, kT);
    const int sub = 20;
    const double h = kT / sub;
    const double surface = 0.010;
    double x = 0, v = 0, depth = 0, sensed = 0, energy = 0;
    bool contact = false;
    ContactRun r;
    double lo = 1e9, hi = -1e9, fLo = 1e9, fHi = -1e9;
    for (int n = 0; n < 6000; ++n) {
        const double t = n * kT;
        const double xRef = std::min(0.020 * t, 2 * surface + 0.010);
        ForcePathInput in;
        in.needleForce = sensed;
        in.handlePosition = x;
        const double f = fp.update(in).handleForce;
        const double depthCmd = x / 2;
        for (int s = 0; s < sub; ++s) {
            const double a = (kh * (xRef - x) - bh * v - f) / m;
            v += a * h;
            x += v * h;
            depth += (depthCmd - depth) * (h / tauS);
            energy += f * v * h;
        }
        r.minPortEnergy = std::min(r.minPortEnergy, energy);
        sensed = depth > surface ? kSkin * (depth - surface) : 0.0;
        const bool now = sensed > 0;
        if (contact && !now && t > 1.5) ++r.contactLosses;
        contact = now;
        if (t > 4.0) {
            lo = std::min(lo, x);
            hi = std::max(hi, x);
            fLo = std::min(fLo, sensed);
            fHi = std::max(fHi, sensed);
        }
        r.finalForce = f;
    }
    r.peakToPeak = hi - lo;
    r.forcePeakToPeak = fHi - fLo;
    return r;
}

} // namespace

class TestForcePath : public QObject {
    Q_OBJECT
private slots:
    void butterworthDcCutoffAndStopBand()
    {
        Butterworth2 lp(30, 1000);
        double y = 0;
        for (int i = 0; i < 2000; ++i)
            y = lp.step(1.0);
        QVERIFY(std::abs(y - 1.0) < 1e-12);
        QVERIFY(std::abs(sineGain(30, 30) - std::sqrt(0.5)) < 0.01); // -3 dB exactly at fc (pre-warped)
        QVERIFY(sineGain(30, 300) < 0.015);                          // about -40 dB a decade up
        QVERIFY(sineGain(30, 3) > 0.999);
        Butterworth2 bad;
        QVERIFY(!bad.design(600, 1000)); // above Nyquist: refused
    }
    void tareAveragesAndHoldsReflectionAtZero()
    {
        ForcePathConfig c;
        c.tareSamples = 200;
        ForcePath fp(c, kT);
        std::mt19937 rng(3);
        std::normal_distribution<double> noise(0.0, 0.005);
        fp.requestTare();
        QVERIFY(fp.taring());
        for (int i = 0; i < 200; ++i) {
            const auto o = fp.update({0.3 + noise(rng), 0.0, true, false});
            if (i < 199) {
                QVERIFY(o.flags & kForceTaring);
                QCOMPARE(o.reflectedForce, 0.0);
            }
        }
        QVERIFY(!fp.taring());
        QVERIFY(std::abs(fp.bias() - 0.3) < 0.002);
        ForcePathOutput o;
        for (int i = 0; i < 300; ++i)
            o = fp.update({0.3 + 1.0, 0.0, true, false});
        QVERIFY(std::abs(o.needleForceFiltered - 1.0) < 0.005);
        QVERIFY(std::abs(o.handleForce - 1.0) < 0.005);
    }
    void scalingSaturationAndRateLimit()
    {
        ForcePathConfig c;
        c.scale = 0.5;
        c.damping = 0;
        ForcePath half(c, kT);
        ForcePathOutput o;
        for (int i = 0; i < 500; ++i)
            o = half.update({2.0, 0.0, true, false});
        QVERIFY(std::abs(o.handleForce - 1.0) < 1e-9);

        ForcePathConfig d;
        d.damping = 0;
        ForcePath fp(d, kT);
        double last = 0;
        bool sawLimit = false, sawSat = false;
        for (int i = 0; i < 300; ++i) {
            o = fp.update({8.0, 0.0, true, false}); // needle 8 N -> handle saturates at 5 N
            QVERIFY2(std::abs(o.handleForce - last) <= 200 * kT + 1e-12, "rate limit exceeded");
            QVERIFY(std::abs(o.handleForce) <= 5.0 + 1e-12);
            sawLimit |= (o.flags & kForceRateLimited) != 0;
            sawSat |= (o.flags & kForceSaturated) != 0;
            last = o.handleForce;
        }
        QVERIFY(sawLimit && sawSat);
        QCOMPARE(o.handleForce, 5.0);
    }
    void dampingOpposesHandleMotion()
    {
        ForcePathConfig c; // damping 12 N s/m
        ForcePath fp(c, kT);
        ForcePathOutput o;
        for (int i = 0; i < 500; ++i)
            o = fp.update({0.0, 0.010 * i * kT, true, false}); // inserting at 10 mm/s
        QVERIFY(std::abs(o.handleVelocity - 0.010) < 1e-6);
        QVERIFY(std::abs(o.handleForce - c.damping * 0.010) < 1e-6); // pushes back against insertion
        for (int i = 0; i < 500; ++i)
            o = fp.update({0.0, 0.005 - 0.010 * i * kT, true, false}); // retracting
        QVERIFY(o.handleForce < 0);
    }
    void safetyRampAndInvalidSensorGoToZero()
    {
        ForcePathConfig c;
        c.damping = 0;
        ForcePath fp(c, kT);
        ForcePathOutput o;
        for (int i = 0; i < 300; ++i)
            o = fp.update({3.0, 0.0, true, false});
        QCOMPARE(o.handleForce, 3.0);
        int cycles = 0;
        double last = o.handleForce;
        do {
            o = fp.update({3.0, 0.0, true, true});
            QVERIFY(o.flags & kForceRampingToZero);
            QVERIFY(last - o.handleForce <= 200 * kT + 1e-12); // a ramp, not a jump
            QVERIFY(o.handleForce <= last);
            last = o.handleForce;
            ++cycles;
        } while (o.handleForce > 0 && cycles < 100);
        QCOMPARE(o.handleForce, 0.0);
        QVERIFY(cycles >= 15 && cycles <= 16); // 3 N at 200 N/s: 15 ms (+1 for rounding)
        // Released: the reflection comes back rate limited (no jump).
        o = fp.update({3.0, 0.0, true, false});
        QVERIFY(o.handleForce <= 0.2 + 1e-12);

        ForcePath g(c, kT);
        for (int i = 0; i < 300; ++i)
            o = g.update({2.0, 0.0, true, false});
        for (int i = 0; i < 20; ++i)
            o = g.update({2.0, 0.0, false, false});
        QVERIFY(o.flags & kForceSensorInvalid);
        QCOMPARE(o.handleForce, 0.0);
    }
    void nonFiniteInputsAreContained()
    {
        ForcePath fp(ForcePathConfig{}, kT);
        ForcePathOutput o;
        for (int i = 0; i < 100; ++i)
            o = fp.update({1.0, 0.0, true, false});
        o = fp.update({std::nan(""), std::nan(""), true, false});
        QVERIFY(o.flags & kForceNonFinite);
        QVERIFY(std::isfinite(o.handleForce) && std::isfinite(o.needleForceFiltered) &&
                std::isfinite(o.handleVelocity));
        o = fp.update({1.0, 0.0, true, false});
        QVERIFY(std::isfinite(o.handleForce));
    }
    void dampingBoundFormula()
    {
        // Default skin just before puncture: 0.39 N/mm, 2:1 motion, 1:1 force, 1 ms, 30 Hz, 5 ms.
        const double b = requiredHandleDamping(390, 2, 1, 1e-3, 30, 5e-3);
        const double tau = 1.5e-3 + std::sqrt(2.0) / (2 * std::numbers::pi * 30) + 5e-3;
        QVERIFY(std::abs(b - 195 * tau) < 1e-12);
        QVERIFY(b > 2.6 && b < 2.8);
        QVERIFY(ForcePathConfig{}.damping > b); // the default satisfies it
        // ... and for the stiffest contact of the default phantom, the almond (1.42 N/mm).
        QVERIFY(ForcePathConfig{}.damping > requiredHandleDamping(1420, 2, 1, 1e-3, 30, 5e-3));
    }
    void stiffSkinContactChattersWithoutDampingNotWith()
    {
        // Skin 0.15 N/mm (scaled 2:1 -> 75 N/m at the handle), operator's hand 0.2 kg on 200 N/m, no hand damping.
        const ContactRun undamped = runContact(0.0, 0.2, 200, 0.0, 150);
        const ContactRun damped = runContact(ForcePathConfig{}.damping, 0.2, 200, 0.0, 150);
        QVERIFY2(
            undamped.contactLosses >= 5 && undamped.peakToPeak > 0.005,
            qPrintable(
                QString("undamped: losses %1 p2p %2 mm").arg(undamped.contactLosses).arg(undamped.peakToPeak * 1e3)));
        QVERIFY(undamped.minPortEnergy < -0.01); // the loop delivered energy to the hand
        QVERIFY2(
            damped.contactLosses == 0 && damped.peakToPeak < 1e-5,
            qPrintable(QString("damped: losses %1 p2p %2 mm").arg(damped.contactLosses).arg(damped.peakToPeak * 1e3)));
        QVERIFY(damped.minPortEnergy > -1e-6); // passive: never a net energy source
        QVERIFY(damped.finalForce > 0.3);      // and the operator still feels the skin
    }
    void dampingBoundSeparatesStableFromUnstable()
    {
        // Skin just before puncture (0.39 N/mm), lighter grip: bound 2.73 N s/m.
        // (At a 30 Hz reflection cut-off, where the bound is largest and the margin clearest.)
        const double bound = requiredHandleDamping(390, 2, 1, kT, 30, 0.005);
        const ContactRun below = runContact(0.4 * bound, 0.3, 100, 0.3, 390, 0.005, 30);
        const ContactRun above = runContact(1.1 * bound, 0.3, 100, 0.3, 390, 0.005, 30);
        QVERIFY2(below.contactLosses >= 5, qPrintable(QString::number(below.contactLosses)));
        QVERIFY2(above.contactLosses == 0 && above.peakToPeak < 1e-4,
                 qPrintable(QString("%1 %2").arg(above.contactLosses).arg(above.peakToPeak)));
        QVERIFY(above.minPortEnergy > -1e-6);
    }
    void stuckNeedleAtTheTargetIsStableWithTheHandStill()
    {
        // Issue 10: the hand held still at the almond's centre, the force oscillated 0-1.2 N. The
        // needle at rest is stuck: the tissue along the shaft shears elastically before it slips
        // (0.3 N of friction over the phantom's 0.1 mm pre-sliding: 3 N/mm) in parallel with the
        // compressed almond ahead of the tip (its tangent stiffness at the cutting load, 1.08
        // N/mm): 4.1 N/mm at the needle, 2050 N/m at the handle. The GUI's hand: 0.15 kg of
        // handle on 300 N/m, 4.5 N s/m (hand and device friction).
        const double kStuck = 4100;
        // Reflecting through the display's 30 Hz filter (7.5 ms of group delay in a 14 ms loop)
        // the delayed spring's negative damping, 2050 x 0.0145 = 30 N s/m, beats 12 + 4.5.
        const ContactRun slow = runContact(ForcePathConfig{}.damping, 0.15, 300, 4.5, kStuck, 0.005, 30);
        QVERIFY2(slow.forcePeakToPeak > 0.3, qPrintable(QString::number(slow.forcePeakToPeak)));
        // The reflected force's own 200 Hz filter (1.1 ms): 2050 x 0.0076 = 15.6 N s/m, within
        // the handle's 12 N s/m with the hand's 4.5: held still, the force is steady.
        const ContactRun fast = runContact(ForcePathConfig{}.damping, 0.15, 300, 4.5, kStuck);
        QVERIFY2(fast.forcePeakToPeak < 0.005 && fast.contactLosses == 0,
                 qPrintable(QString("%1 N, %2 losses").arg(fast.forcePeakToPeak).arg(fast.contactLosses)));
        QVERIFY(fast.minPortEnergy > -1e-6);
        QVERIFY(fast.finalForce > 1.0); // the operator feels the stuck needle
    }
};

QTEST_GUILESS_MAIN(TestForcePath)
#include "tst_force_path.moc"
