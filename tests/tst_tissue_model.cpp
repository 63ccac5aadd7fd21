// The simulated phantom: force profile of a constant-speed insertion (skin puncture, gelatin
// friction, the almond's second peak), retraction, static friction, steering about the entry
// point, configuration parsing and refusals, the noise generator.
#include "hardware/sim/tissue_model.hpp"
#include "support/counting_new.hpp"
#include "support/test_support.hpp"

#include <QtTest>
#include <atomic>
#include <cstdlib>
#include <functional>
#include <new>
#include <vector>

using namespace ns;
using namespace ns::sim;

namespace {

constexpr double kDt = 1e-3;     // 1 kHz
constexpr double kSpeed = 0.005; // 5 mm/s
const Vec3 kEntry = Vec3::Zero();
const Vec3 kDown(0, 0, -1); // the home needle axis into the body (-R z at R = I)

struct Sample {
    double depth, force;
    TissueLayerInfo info;
};

// Moves the needle at constant speed from `from` to `to` (m) along `axis`, one sample per step.
std::vector<Sample> sweep(TissueModel& model, double from, double to, double speed, const Vec3& axis = kDown,
                          const Vec3& entry = kEntry)
{
    std::vector<Sample> out;
    const double v = to > from ? speed : -speed;
    const int steps = static_cast<int>(std::llround(std::abs(to - from) / (speed * kDt)));
    out.reserve(static_cast<std::size_t>(steps) + 1);
    for (int k = 1; k <= steps; ++k) {
        const double depth = from + v * kDt * k;
        const double f = model.step(entry, axis, depth, v, kDt);
        out.push_back({depth, f, model.current()});
    }
    return out;
}

const Sample& at(const std::vector<Sample>& s, double depth)
{
    std::size_t best = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
        if (std::abs(s[i].depth - depth) < std::abs(s[best].depth - depth)) best = i;
    }
    return s[best];
}

Json shippedConfig()
{
    return parseJsonText(test::readFile(test::resourcePath("config/default-rig.json")), "rig").value();
}

std::string refusal(const std::function<void(Json&)>& edit)
{
    Json root = shippedConfig();
    edit(root["phantom"]);
    try {
        PhantomParams::fromJson(JsonReader(root["phantom"], "phantom"));
    } catch (const ConfigError& e) {
        return e.what();
    }
    return {};
}

bool near(double a, double b, double tol)
{
    return std::abs(a - b) <= tol;
}

} // namespace

class TestTissueModel : public QObject {
    Q_OBJECT
private slots:
    void constantSpeedInsertionProfile()
    {
        const PhantomParams p = PhantomParams::defaults();
        TissueModel model(p);
        const auto s = sweep(model, -0.002, 0.060, kSpeed);

        // Outside: nothing.
        QCOMPARE(at(s, -0.001).force, 0.0);
        QCOMPARE(at(s, -0.001).info.region, TissueRegion::Outside);

        // The skin deflects ahead of the tip: the force is its stiffness alone, rising.
        const TissueMaterial& skin = p.layers[0].material;
        for (double d : {0.001, 0.002, 0.004, 0.0055}) {
            const Sample& x = at(s, d);
            QCOMPARE(x.info.indenting, 0);
            QVERIFY(near(x.info.deflection, x.depth, 1e-15));
            QVERIFY(near(x.force, skin.k1 * x.depth + skin.k2 * x.depth * x.depth, 1e-12));
            QCOMPARE(x.info.contactLength, 0.0);
        }
        // Puncture: first event is the skin, at the deflection where k1 x + k2 x^2 = 1.6 N.
        QVERIFY(model.punctureCount() == 2);
        const PunctureEvent skinPuncture = model.puncture(0);
        const double expectedDepth = skin.punctureDeflection(); // 5.95 mm
        qInfo("skin puncture at depth %.3f mm (deflection %.3f mm), force %.4f N, t = %.3f s", skinPuncture.depth * 1e3,
              skinPuncture.deflection * 1e3, skinPuncture.force, skinPuncture.time);
        QCOMPARE(skinPuncture.boundary, 0);
        QVERIFY(near(expectedDepth, 0.00595, 0.0001));
        QVERIFY(skinPuncture.depth >= expectedDepth && skinPuncture.depth < expectedDepth + kSpeed * kDt + 1e-12);
        QVERIFY(skinPuncture.force >= 1.6 && skinPuncture.force < 1.61);
        QVERIFY(skinPuncture.depth > 0.003 && skinPuncture.depth < 0.010); // a few mm of skin tenting

        // The peak before the puncture is ~1.6 N and the force then drops sharply (one step).
        std::size_t peak = 0;
        for (std::size_t i = 0; i < s.size() && s[i].depth < 0.010; ++i) {
            if (s[i].force > s[peak].force) peak = i;
        }
        QVERIFY(s[peak].force > 1.595 && s[peak].force < 1.61);
        QVERIFY(s[peak + 1].force < 0.4);
        QVERIFY(s[peak].force - s[peak + 1].force > 1.2);
        // The tip jumped forward by the released deflection: through the skin into the gelatin.
        QCOMPARE(s[peak + 1].info.region, TissueRegion::Layer);
        QCOMPARE(s[peak + 1].info.layer, 1);
        QVERIFY(s[peak + 1].info.layerPunctured[0] && s[peak + 1].info.layerPunctured[1]);
        QCOMPARE(s[peak + 1].info.deflection, 0.0);

        // In the gelatin: cutting + friction along the contact + viscous, exactly.
        const TissueMaterial& gel = p.layers[1].material;
        for (double d : {0.010, 0.020, 0.030}) {
            const Sample& x = at(s, d);
            const double expected =
                gel.cuttingForce + skin.friction * 0.0015 + gel.friction * (x.depth - 0.0015) + p.viscous * kSpeed;
            QVERIFY2(near(x.force, expected, 1e-12), qPrintable(QString("%1 vs %2").arg(x.force).arg(expected)));
            QVERIFY(near(x.info.contactLength, x.depth, 1e-15));
            QCOMPARE(x.info.cuttingForce, gel.cuttingForce);
        }
        // ... growing slowly: monotone, at the gelatin's friction per mm.
        for (std::size_t i = peak + 2; i < s.size() && s[i].depth < 0.035; ++i)
            QVERIFY(s[i].force >= s[i - 1].force);
        const double slope = (at(s, 0.030).force - at(s, 0.010).force) / 0.020;
        QVERIFY(near(slope, gel.friction, 1e-9)); // 0.006 N/mm
        QVERIFY(at(s, 0.010).force < 0.35 && at(s, 0.030).force < 0.45);

        // The almond (top at 35.5 mm on the home axis): a second, larger peak ~3 N.
        const PunctureEvent almond = model.puncture(1);
        QCOMPARE(almond.boundary, kTargetBoundary);
        const double almondTop = 0.040 - 0.0045;
        const double almondDeflection = p.target.material.punctureDeflection(); // 2.59 mm
        QVERIFY(near(almond.depth, almondTop + almondDeflection, kSpeed * kDt + 1e-12));
        QVERIFY(almond.force >= 3.0 && almond.force < 3.01);
        std::size_t peak2 = peak + 1;
        for (std::size_t i = peak + 1; i < s.size(); ++i) {
            if (s[i].force > s[peak2].force) peak2 = i;
        }
        qInfo("almond puncture at depth %.3f mm (deflection %.3f mm), peak force %.4f N", almond.depth * 1e3,
              almond.deflection * 1e3, s[peak2].force);
        QVERIFY(s[peak2].force > 3.0 && s[peak2].force < 3.4); // stiffness 3 N + friction along 35 mm
        QVERIFY(near(s[peak2].depth, almond.depth, kSpeed * kDt + 1e-12));
        QVERIFY(s[peak2].force - s[peak2 + 1].force > 1.5);
        QCOMPARE(at(s, 0.037).info.indenting, kTargetBoundary);
        QCOMPARE(at(s, 0.037).info.region, TissueRegion::Layer); // still in the gelatin, pushing the almond
        QCOMPARE(at(s, 0.042).info.region, TissueRegion::Target);
        QCOMPARE(at(s, 0.042).info.cuttingForce, p.target.material.cuttingForce);
        QVERIFY(at(s, 0.042).info.targetPunctured);
        // Through the almond's far side (44.5 mm) and back in the gelatin.
        QCOMPARE(at(s, 0.050).info.region, TissueRegion::Layer);
        QCOMPARE(at(s, 0.050).info.cuttingForce, gel.cuttingForce);
        const double expected50 = gel.cuttingForce + skin.friction * 0.0015 + gel.friction * (0.050 - 0.0015 - 0.009) +
                                  p.target.material.friction * 0.009 + p.viscous * kSpeed;
        QVERIFY(near(at(s, 0.050).force, expected50, 1e-12));
        // No gelatin puncture under the skin: exactly two events.
        QCOMPARE(model.current().punctureCount, 2);
    }

    void retractionIsFrictionOfOppositeSign()
    {
        const PhantomParams p = PhantomParams::defaults();
        TissueModel model(p);
        sweep(model, -0.001, 0.030, kSpeed);
        const double inForce = model.current().totalForce;
        QVERIFY(inForce > 0);
        const auto back = sweep(model, 0.030, -0.002, kSpeed);
        const TissueMaterial& skin = p.layers[0].material;
        const TissueMaterial& gel = p.layers[1].material;
        // 2 mm back the compressed gelatin ahead of the tip still pushes it (3.6 mm to nothing).
        QVERIFY(near(at(back, 0.028).info.cuttingForce, gel.tipLoadBackedOff(0.030 - at(back, 0.028).depth), 1e-9));
        for (double d : {0.026, 0.020, 0.010, 0.003}) {
            const Sample& x = at(back, d);
            const double expected = -(skin.friction * 0.0015 + gel.friction * (x.depth - 0.0015)) - p.viscous * kSpeed;
            QVERIFY2(near(x.force, expected, 1e-12), qPrintable(QString("%1 vs %2").arg(x.force).arg(expected)));
            QCOMPARE(x.info.cuttingForce, 0.0);
            QCOMPARE(x.info.stiffnessForce, 0.0);
            QVERIFY(x.force < 0);
        }
        // Its size shrinks with the contact length; outside it is zero.
        QVERIFY(at(back, 0.010).force > at(back, 0.020).force);
        QCOMPARE(back.back().force, 0.0);
        QCOMPARE(back.back().info.region, TissueRegion::Outside);

        // Re-insertion: through the existing hole (no puncture peak), no cutting inside the old
        // channel, cutting again beyond the old depth.
        const auto again = sweep(model, -0.002, 0.035, kSpeed);
        QCOMPARE(model.punctureCount(), 1);
        double maxForce = 0;
        for (const Sample& x : again)
            maxForce = std::max(maxForce, x.force);
        QVERIFY(maxForce < 0.5);
        QCOMPARE(at(again, 0.020).info.cuttingForce, 0.0);
        QCOMPARE(at(again, 0.033).info.cuttingForce, gel.cuttingForce);
    }

    void indentationRelaxesOnRetraction()
    {
        // Backing off before the puncture: the skin springs back, no puncture, no friction.
        const PhantomParams p = PhantomParams::defaults();
        TissueModel model(p);
        sweep(model, -0.001, 0.004, kSpeed);
        const double f4 = model.current().totalForce;
        QVERIFY(near(f4, p.layers[0].material.stiffness(0.004), 1e-12));
        const auto back = sweep(model, 0.004, -0.001, kSpeed);
        QVERIFY(near(at(back, 0.002).force, p.layers[0].material.stiffness(0.002), 1e-12));
        QCOMPARE(back.back().force, 0.0);
        QCOMPARE(model.punctureCount(), 0);
    }

    void staticFrictionBandHoldsAtZeroVelocity()
    {
        const PhantomParams p = PhantomParams::defaults();
        TissueModel model(p);
        sweep(model, -0.001, 0.020, kSpeed);
        const double coulomb = p.layers[0].material.friction * 0.0015 + p.layers[1].material.friction * 0.0185;
        const double limit = p.staticFrictionFactor * coulomb;
        QVERIFY(model.current().totalForce > limit); // it was cutting, and sliding

        // Stopped: the drive holds what it pushed with. The tip stays loaded against the end of its
        // cut and the tissue stays sheared along the shaft: the force does not drop.
        const double sliding = model.current().totalForce;
        const double cutting = p.layers[1].material.cuttingForce;
        for (int k = 0; k < 1000; ++k) {
            const double f = model.step(kEntry, kDown, 0.020, 0.0, kDt);
            QCOMPARE(f, sliding);
            QVERIFY(model.current().staticFriction);
            QCOMPARE(model.current().cuttingForce, cutting);
        }

        // Backing off by a micrometre (a position-controlled drive's jitter, at 1 mm/s) changes the
        // force by the tissue's pre-sliding stiffness only, not by 2 x friction + cutting in a step.
        const double micro = model.step(kEntry, kDown, 0.020 - 1e-6, -0.001, kDt);
        // The tip's load relaxes along the gelatin's own stiffness curve: its tangent at the
        // deflection that carries the cutting force.
        const TissueMaterial& gel = p.layers[1].material;
        const double compressed = gel.deflectionAt(cutting);
        QVERIFY(near(gel.stiffness(compressed), cutting, 1e-12));
        const double preStiffness = coulomb / p.presliding + gel.k1 + 2 * gel.k2 * compressed; // N/m
        QVERIFY2(near(sliding - micro, preStiffness * 1e-6, 1e-6), qPrintable(QString::number(sliding - micro)));
        QVERIFY(sliding - micro < 0.01);
        // Backing off further: the cutting load relaxes along the gelatin's curve (3.6 mm to
        // nothing), the friction reverses over twice the pre-sliding travel, then it is the
        // dynamic level of the opposite sign.
        double d = 0.020 - 1e-6;
        for (int k = 0; k < 300; ++k) {
            d -= 0.001 * kDt;
            model.step(kEntry, kDown, d, -0.001, kDt);
            const TissueLayerInfo info = model.current();
            const double back = 0.020 - d;
            QVERIFY(near(info.cuttingForce, gel.tipLoadBackedOff(back), 1e-12));
            QVERIFY(info.cuttingForce <= cutting && info.cuttingForce > 0);
            const double coulombHere =
                p.layers[0].material.friction * 0.0015 + p.layers[1].material.friction * (d - 0.0015);
            if (back > 2.5 * p.presliding) QVERIFY(near(info.frictionForce, -coulombHere - p.viscous * 0.001, 1e-9));
        }
        QCOMPARE(gel.tipLoadBackedOff(compressed), 0.0);
        QCOMPARE(gel.tipLoadBackedOff(0.0), cutting);
        QVERIFY(gel.tipLoadBackedOff(0.5 * compressed) < 0.5 * cutting); // the curve is convex
        while (0.020 - d < compressed + 1e-4) {
            d -= 0.001 * kDt;
            model.step(kEntry, kDown, d, -0.001, kDt);
        }
        QCOMPARE(model.current().cuttingForce, 0.0); // backed off past the compressed tissue

        // With an applied load: balanced exactly inside the limit, capped outside it.
        const double limitHere = p.staticFrictionFactor * (p.layers[0].material.friction * 0.0015 +
                                                           p.layers[1].material.friction * (d - 0.0015));
        for (double applied : {0.0, 0.05, -0.05, 0.12, -0.12}) {
            QVERIFY(std::abs(applied) < limitHere);
            QVERIFY(near(model.stepWithAppliedForce(kEntry, kDown, d, 0.0, kDt, applied), applied, 1e-15));
        }
        QVERIFY(near(model.stepWithAppliedForce(kEntry, kDown, d, 0.0, kDt, 1.0), limitHere, 1e-12));
        QVERIFY(near(model.stepWithAppliedForce(kEntry, kDown, d, 0.0, kDt, -1.0), -limitHere, 1e-12));
        // Still static a hair inside the band (dv/2 = 0.25 mm/s).
        QVERIFY(near(model.stepWithAppliedForce(kEntry, kDown, d, 0.00024, kDt, 0.03), 0.03, 1e-15));
        QVERIFY(model.current().staticFriction);
        // Just outside it the needle slides, but the friction reverses with the travel, not with the
        // sign of the velocity: at no displacement it keeps its value...
        QVERIFY(near(model.step(kEntry, kDown, d, -0.00026, kDt), 0.03, 1e-15));
        QVERIFY(!model.current().staticFriction);
        // ... and reaches the dynamic level after the pre-sliding travel.
        double dyn = 0;
        for (int k = 0; k < 2000; ++k) {
            d -= 0.00026 * kDt;
            dyn = model.step(kEntry, kDown, d, -0.00026, kDt);
        }
        const double coulombHere =
            p.layers[0].material.friction * 0.0015 + p.layers[1].material.friction * (d - 0.0015);
        QVERIFY(near(dyn, -coulombHere - p.viscous * 0.00026, 1e-9));

        // Outside the tissue there is nothing to hold.
        TissueModel fresh(p);
        QCOMPARE(fresh.stepWithAppliedForce(kEntry, kDown, -0.001, 0.0, kDt, 1.0), 0.0);
    }

    void steeringPivotsAboutTheEntryPoint()
    {
        const PhantomParams p = PhantomParams::defaults();
        TissueModel model(p);
        // Aimed 20 deg off the home axis (toward +x), the line misses the almond.
        const auto axisAt = [](double tiltDeg) {
            const double t = deg2rad(tiltDeg);
            return Vec3(std::sin(t), 0, -std::cos(t));
        };
        sweep(model, -0.001, 0.025, kSpeed, axisAt(20));
        QVERIFY(!model.current().targetOnPath);
        QCOMPARE(model.punctureCount(), 1);
        // The skin path is longer when tilted: 1.5 mm / cos 20.
        const double skinPath = 0.0015 / std::cos(deg2rad(20));
        const double coulomb20 =
            p.layers[0].material.friction * skinPath + p.layers[1].material.friction * (0.025 - skinPath);
        QVERIFY(near(model.current().frictionForce, coulomb20 + p.viscous * kSpeed, 1e-12));

        // Steer back to the home axis at constant depth: the entry stays, the tip sweeps an arc.
        for (int k = 1; k <= 2000; ++k) {
            const double tilt = 20.0 * (1.0 - k / 2000.0);
            model.step(kEntry, axisAt(tilt), 0.025, 0.0, kDt);
            const TissueLayerInfo info = model.current();
            QVERIFY(near((info.tip - kEntry).norm(), 0.025, 1e-15));
            QVERIFY(near(info.tip.x(), 0.025 * std::sin(deg2rad(tilt)), 1e-15));
            QVERIFY(near(info.contactLength, 0.025, 1e-15));
            QCOMPARE(info.region, TissueRegion::Layer);
        }
        QVERIFY(model.current().targetOnPath);
        QVERIFY(near(model.current().targetEntryDepth, 0.0355, 1e-12));
        // Now the insertion reaches the almond: its puncture comes, at the same depth as straight in.
        sweep(model, 0.025, 0.042, kSpeed, axisAt(0));
        QCOMPARE(model.punctureCount(), 2);
        QCOMPARE(model.puncture(1).boundary, kTargetBoundary);
        QVERIFY(near(model.puncture(1).depth, 0.0355 + p.target.material.punctureDeflection(), kSpeed * kDt + 1e-12));
        QCOMPARE(model.current().region, TissueRegion::Target);
    }

    void entryAboveTheSurface()
    {
        // The RCM 2 mm above the phantom surface: contact starts 2 mm into the stroke.
        const PhantomParams p = PhantomParams::defaults();
        TissueModel model(p);
        const Vec3 entry(0, 0, 0.002);
        const auto s = sweep(model, 0.0, 0.012, kSpeed, kDown, entry);
        QCOMPARE(at(s, 0.0015).force, 0.0);
        QVERIFY(near(at(s, 0.004).force, p.layers[0].material.stiffness(0.002), 1e-12));
        QVERIFY(near(model.puncture(0).depth, 0.002 + p.layers[0].material.punctureDeflection(), kSpeed * kDt + 1e-12));
    }

    void barePhantomPuncturesTheGelatin()
    {
        PhantomParams p = PhantomParams::defaults();
        p.layers[0] = p.layers[1];
        p.layerCount = 1;
        p.validate();
        TissueModel model(p);
        const auto s = sweep(model, -0.001, 0.020, kSpeed);
        QCOMPARE(model.punctureCount(), 1);
        const double x = p.layers[0].material.punctureDeflection(); // 0.45 N on 0.04 N/mm + 0.002 N/mm^2: 8.0 mm
        qInfo("bare gelatin puncture at %.3f mm, force %.3f N", model.puncture(0).depth * 1e3, model.puncture(0).force);
        QVERIFY(near(x, 0.00803, 0.00002));
        QVERIFY(near(model.puncture(0).depth, x, kSpeed * kDt + 1e-12));
        QVERIFY(model.puncture(0).force >= 0.45 && model.puncture(0).force < 0.455);
        QVERIFY(at(s, 0.015).force < 0.35);
    }

    void invalidInputKeepsState()
    {
        TissueModel model;
        sweep(model, -0.001, 0.010, kSpeed);
        const TissueLayerInfo before = model.current();
        const double nan = std::numeric_limits<double>::quiet_NaN();
        QCOMPARE(model.step(kEntry, kDown, nan, kSpeed, kDt), before.totalForce);
        QVERIFY(!model.current().validInput);
        QCOMPARE(model.step(kEntry, Vec3::Zero(), 0.011, kSpeed, kDt), before.totalForce);
        QCOMPARE(model.step(kEntry, kDown, 0.011, kSpeed, -1.0), before.totalForce);
        model.step(kEntry, kDown, 0.010 + kSpeed * kDt, kSpeed, kDt);
        QVERIFY(model.current().validInput);
        QVERIFY(near(model.current().materialDepth, 0.010 + kSpeed * kDt, 1e-15));
        // reset(): an intact phantom again.
        model.reset();
        QCOMPARE(model.punctureCount(), 0);
        sweep(model, -0.001, 0.003, kSpeed);
        QCOMPARE(model.current().indenting, 0);
        // A non-unit axis is normalised.
        TissueModel other;
        sweep(other, -0.001, 0.003, kSpeed, Vec3(0, 0, -5));
        QVERIFY(near(other.current().totalForce, model.current().totalForce, 1e-15));
    }

    void stepDoesNotAllocate()
    {
        TissueModel model;
        double sum = 0;
        const long before = static_cast<long>(tAllocations);
        for (int k = 0; k < 12000; ++k) {
            const double depth = -0.001 + kSpeed * kDt * k;
            sum += model.step(kEntry, Vec3(0.1, 0.05, -1), depth, kSpeed, kDt);
            sum += model.current().contactLength;
        }
        QCOMPARE(static_cast<long>(tAllocations) - before, 0L);
        QVERIFY(sum > 0);
        QCOMPARE(model.punctureCount(), 2);
    }

    void shippedConfigParses()
    {
        const Json root = shippedConfig();
        const PhantomParams p = PhantomParams::fromJson(JsonReader(root["phantom"], "phantom"));
        const PhantomParams d = PhantomParams::defaults();
        QCOMPARE(p.layerCount, 2);
        QCOMPARE(p.layers[0].name, std::string("skin"));
        QCOMPARE(p.layers[1].name, std::string("gelatin"));
        QCOMPARE(p.target.name, std::string("almond"));
        QVERIFY(p.hasTarget);
        const auto same = [](const TissueMaterial& a, const TissueMaterial& b) {
            return near(a.k1, b.k1, 1e-9) && near(a.k2, b.k2, 1e-6) && near(a.punctureForce, b.punctureForce, 1e-12) &&
                   near(a.cuttingForce, b.cuttingForce, 1e-12) && near(a.friction, b.friction, 1e-9);
        };
        for (int i = 0; i < 2; ++i) {
            QVERIFY(near(p.layers[std::size_t(i)].thickness, d.layers[std::size_t(i)].thickness, 1e-15));
            QVERIFY(same(p.layers[std::size_t(i)].material, d.layers[std::size_t(i)].material));
        }
        QVERIFY(same(p.target.material, d.target.material));
        QVERIFY((p.target.centre - Vec3(0, 0, -0.040)).norm() < 1e-15);
        QVERIFY((p.target.semiAxes - Vec3(0.011, 0.007, 0.0045)).norm() < 1e-15);
        QVERIFY(p.entryPoint.norm() == 0);
        QVERIFY(near(p.noiseRms, 0.005, 1e-15) && near(p.bias, 0.02, 1e-15));
        QVERIFY(near(p.karnoppDv, 0.0005, 1e-15)); // m/s
        QVERIFY(near(p.viscous, 2.0, 1e-12));      // N s/m
        QVERIFY(near(p.staticFrictionFactor, 1.2, 1e-15));
        QVERIFY(near(p.layers[0].material.k1, 150, 1e-9));   // N/m
        QVERIFY(near(p.layers[0].material.k2, 20000, 1e-6)); // N/m^2
        d.validate();
        // The model built from the file matches the defaults' profile.
        TissueModel a(p), b(d);
        for (int k = 0; k < 9000; ++k) {
            const double depth = -0.001 + kSpeed * kDt * k;
            // (1e-9: the file's 35.5 mm and the defaults' 40 - 4.5 mm differ in the last bit.)
            const double fa = a.step(kEntry, kDown, depth, kSpeed, kDt), fb = b.step(kEntry, kDown, depth, kSpeed, kDt);
            QVERIFY2(near(fa, fb, 1e-9), qPrintable(QString("%1 vs %2 at %3 m").arg(fa).arg(fb).arg(depth)));
        }
    }

    void badParametersAreRefusedNamingTheField()
    {
        auto check = [](const std::string& msg, const char* field, const char* reason) {
            QVERIFY2(msg.find(field) != std::string::npos, msg.c_str());
            QVERIFY2(msg.find(reason) != std::string::npos, msg.c_str());
        };
        QVERIFY(refusal([](Json&) {}).empty());
        check(refusal([](Json& ph) { ph["layers"][1].erase("k1_n_per_mm"); }), "phantom.layers[1].k1_n_per_mm",
              "missing");
        check(refusal([](Json& ph) {
                  ph["layers"][0].erase("thickness_mm");
                  ph["layers"][0]["thickness_m"] = 0.0015;
              }),
              "phantom.layers[0].thickness_mm", "wrong unit");
        check(refusal([](Json& ph) { ph["layers"][0]["friction_n_per_mm"] = "NaN"; }),
              "phantom.layers[0].friction_n_per_mm", "finite");
        check(refusal([](Json& ph) { ph["layers"][0]["thickness_mm"] = 0; }), "phantom.layers[0].thickness_mm",
              "positive");
        check(refusal([](Json& ph) { ph["layers"][0]["k2_n_per_mm2"] = -0.1; }), "phantom.layers[0].k2_n_per_mm2",
              "out of range");
        check(refusal([](Json& ph) {
                  ph["layers"][0]["k1_n_per_mm"] = 0;
                  ph["layers"][0]["k2_n_per_mm2"] = 0;
              }),
              "phantom.layers[0].k1_n_per_mm", "never be punctured");
        check(refusal([](Json& ph) { ph["layers"] = Json::array(); }), "phantom.layers", "expected 1 to 4");
        check(refusal([](Json& ph) { ph["layers"][1].erase("name"); }), "phantom.layers[1].name", "missing");
        check(refusal([](Json& ph) {
                  ph["target"]["centre_mm"] = {0, 0, 5};
              }),
              "phantom.target.centre_mm", "inside the phantom");
        check(refusal([](Json& ph) {
                  ph["target"]["centre_mm"] = {0, 0, -80};
              }),
              "phantom.target.centre_mm", "inside the phantom");
        check(refusal([](Json& ph) {
                  ph["target"]["centre_mm"] = {0, 0};
              }),
              "phantom.target.centre_mm", "expected 3 entries");
        check(refusal([](Json& ph) { ph["target"]["centre_mm"][1] = nullptr; }), "phantom.target.centre_mm[1]", "null");
        check(refusal([](Json& ph) { ph["target"]["semi_axes_mm"][2] = 0; }), "phantom.target.semi_axes_mm",
              "positive");
        check(refusal([](Json& ph) { ph["target"]["puncture_force_n"] = 0; }), "phantom.target.puncture_force_n",
              "positive");
        check(refusal([](Json& ph) { ph["entry_point_mm"][0] = "x"; }), "phantom.entry_point_mm[0]", "number");
        check(refusal([](Json& ph) { ph["karnopp_dv_mm_per_s"] = 0; }), "phantom.karnopp_dv_mm_per_s", "positive");
        check(refusal([](Json& ph) { ph["static_friction_factor"] = 0.8; }), "phantom.static_friction_factor",
              "at least 1");
        check(refusal([](Json& ph) { ph["noise_rms_n"] = -0.1; }), "phantom.noise_rms_n", "out of range");
        check(refusal([](Json& ph) { ph.erase("viscous_n_s_per_mm"); }), "phantom.viscous_n_s_per_mm", "missing");
        // The target is optional.
        QVERIFY(refusal([](Json& ph) { ph.erase("target"); }).empty());
        Json root = shippedConfig();
        root["phantom"].erase("target");
        QVERIFY(!PhantomParams::fromJson(JsonReader(root["phantom"], "phantom")).hasTarget);
    }

    void noiseIsDeterministicGaussian()
    {
        GaussianNoise a(0.005, 42), b(0.005, 42), c(0.005, 43);
        const int n = 200000;
        double sum = 0, sum2 = 0, sum4 = 0;
        bool differs = false;
        for (int i = 0; i < n; ++i) {
            const double x = a.next();
            QCOMPARE(b.next(), x);
            if (c.next() != x) differs = true;
            sum += x;
            sum2 += x * x;
            sum4 += x * x * x * x;
        }
        const double mean = sum / n, rms = std::sqrt(sum2 / n);
        const double kurtosis = (sum4 / n) / (sum2 / n * sum2 / n);
        qInfo("noise: mean %.3g N, rms %.5f N, kurtosis %.3f", mean, rms, kurtosis);
        QVERIFY(differs);
        QVERIFY(std::abs(mean) < 0.005 * 0.01);
        QVERIFY(near(rms, 0.005, 0.005 * 0.01));
        QVERIFY(near(kurtosis, 3.0, 0.1)); // Gaussian, not uniform (1.8)
        GaussianNoise silent(0.0, 1);
        QCOMPARE(silent.next(), 0.0);
    }
};

QTEST_GUILESS_MAIN(TestTissueModel)
#include "tst_tissue_model.moc"
