// The procedure's steps (transition table, entry conditions, ending measurements), puncture
// detection on an Okamura-like force trace without false positives on noisy flat/ramping
// signals, and force-controlled insertion on a synthetic layered tissue.
#include "core/control/butterworth.hpp"
#include "core/procedure/force_controlled_insertion.hpp"
#include "core/procedure/procedure.hpp"
#include "core/procedure/puncture_detector.hpp"
#include "core/procedure/reach.hpp"

#include <QtTest>
#include <random>

using namespace ns;

// ns::toString() returns a static name, which QTest would delete[] when printing a failed
// QCOMPARE of such an enum: compare the names instead (readable and safe).
#define QCOMPARE_E(actual, expected) QCOMPARE(QByteArray(toString(actual)), QByteArray(toString(expected)))

namespace {

constexpr double kT = 1e-3;

ProcedureMeasurements meas(double alignDeg, double tipMm, double depthMm, double toTargetMm)
{
    ProcedureMeasurements m;
    m.alignmentError = deg2rad(alignDeg);
    m.tipToTarget = tipMm * 1e-3;
    m.depth = depthMm * 1e-3;
    m.depthToTarget = toTargetMm * 1e-3;
    return m;
}

/// A force signal through the same 30 Hz filter the force path uses, with 5 mN RMS noise.
class Signal {
public:
    explicit Signal(unsigned seed) : rng_(seed), noise_(0.0, 0.005), lp_(30, 1000) {}
    double operator()(double clean) { return lp_.step(clean + noise_(rng_)); }
    double raw(double clean) { return clean + noise_(rng_); }

private:
    std::mt19937 rng_;
    std::normal_distribution<double> noise_;
    Butterworth2 lp_;
};

/// The layered phantom of TISSUE_MODEL.md, reduced to what the axial force needs (mm, N):
/// skin stiffness until its 1.6 N puncture, then cutting + friction in gelatin, and the almond
/// (0.9 N/mm, 0.1 N/mm^2) from 35.5 mm until its 3 N puncture. Cutting acts while the needle
/// advances, fading in over a Karnopp band (0.25 mm/s; ~0: an abrupt stick-slip).
struct Tissue {
    bool skinCut = false;
    bool almondCut = false;
    double karnoppBand = 0.25; // mm/s
    double force(double tipMm, double velocity)
    {
        if (tipMm <= 0) return 0;
        if (!skinCut) {
            const double f = 0.15 * tipMm + 0.02 * tipMm * tipMm;
            if (f < 1.6) return f;
            skinCut = true;
        }
        const double friction = 0.010 * std::min(tipMm, 1.5) + 0.006 * std::max(0.0, tipMm - 1.5);
        const double cutting =
            (almondCut && tipMm > 35.5 ? 0.9 : 0.18) * std::clamp(velocity * 1e3 / karnoppBand, 0.0, 1.0);
        double stiffness = 0;
        if (!almondCut && tipMm > 35.5) {
            const double x = tipMm - 35.5;
            stiffness = 0.9 * x + 0.1 * x * x;
            if (stiffness >= 3.0) {
                almondCut = true;
                stiffness = 0;
            }
        }
        return friction + cutting + stiffness;
    }
};

} // namespace

class TestProcedure : public QObject {
    Q_OBJECT
private slots:
    void fullSequenceWithSyntheticMeasurements()
    {
        Procedure p;
        double t = 0;
        std::vector<ProcedureEvent> log; // drained every call, as the control cycle does
        auto take = [&] {
            for (std::size_t i = 0; i < p.eventCount(); ++i)
                log.push_back(p.event(i));
            QCOMPARE(p.eventsDropped(), 0u);
            p.clearEvents();
        };
        auto upd = [&](const ProcedureMeasurements& m) {
            const ProcedureStep s = p.update(m, t += kT);
            take();
            return s;
        };
        auto req = [&](ProcedureTrigger trig) {
            const ProcedureRequestResult r = p.request(trig, t);
            take();
            return r;
        };
        QCOMPARE_E(p.step(), ProcedureStep::SetTargetAndEntry);
        QCOMPARE_E(req(ProcedureTrigger::PlanConfirmed).refusal, ProcedureRefusal::PlanNotSet);
        QVERIFY(p.setTarget(Vec3(0, std::sin(deg2rad(40)), -std::cos(deg2rad(40))) * 0.04)); // 40 deg: outside the cone
        QCOMPARE_E(req(ProcedureTrigger::PlanConfirmed).refusal, ProcedureRefusal::TargetUnreachable);
        QVERIFY(p.setTarget(Vec3(0, std::sin(deg2rad(10)), -std::cos(deg2rad(10))) * 0.04));
        QVERIFY(req(ProcedureTrigger::PlanConfirmed).accepted);
        QCOMPARE_E(p.step(), ProcedureStep::Align);

        // Align: the error falls; the step ends below 1 deg.
        for (double a = 10; a > 1.05; a -= 0.1)
            QCOMPARE_E(upd(meas(a, 8, 0, 40)), ProcedureStep::Align);
        QCOMPARE_E(upd(meas(0.6, 0.5, 0, 40)), ProcedureStep::Insert);
        // Insert: the target moved 2.5 mm sideways in the tissue; the tip reaches its depth -> Check.
        for (double d = 0; d < 38.9; d += 0.01)
            QCOMPARE_E(upd(meas(3.0, 2.5 + (40 - d), d, 40 - d)), ProcedureStep::Insert);
        QCOMPARE_E(upd(meas(3.0, 2.6, 39.1, 0.9)), ProcedureStep::Check);
        QCOMPARE_E(log.back().trigger, ProcedureTrigger::DepthReached);
        // Continue is refused while the needle does not point at the target.
        QCOMPARE_E(req(ProcedureTrigger::Continue).refusal, ProcedureRefusal::Misaligned);
        QVERIFY(req(ProcedureTrigger::Correct).accepted);
        QCOMPARE_E(p.step(), ProcedureStep::Steer);
        QCOMPARE(p.corrections(), 1);
        // Steer about the RCM: alignment improves, the tip sweeps toward the target.
        for (double a = 3.0; a > 1.05; a -= 0.05)
            QCOMPARE_E(upd(meas(a, 2.6 * a / 3.0 + 1.2, 39.1, 0.9)), ProcedureStep::Steer);
        QCOMPARE_E(upd(meas(0.9, 1.6, 39.1, 0.9)), ProcedureStep::Insert);
        // Back in Insert at the target's depth: DepthReached does not fire again without a crossing.
        QCOMPARE_E(upd(meas(0.9, 1.4, 39.3, 0.7)), ProcedureStep::Insert);
        QCOMPARE_E(upd(meas(0.8, 0.9, 39.8, 0.2)), ProcedureStep::Retract);
        QCOMPARE_E(log.back().trigger, ProcedureTrigger::TargetReached);
        QVERIFY(std::abs(log.back().value - 0.9e-3) < 1e-12);
        // Retract until out.
        for (double d = 39.8; d > 0.6; d -= 0.05)
            QCOMPARE_E(upd(meas(0.8, 40 - d, d, 40 - d)), ProcedureStep::Retract);
        QCOMPARE_E(upd(meas(0.8, 40, 0.3, 39.7)), ProcedureStep::Done);

        const std::vector<std::pair<ProcedureStep, ProcedureStep>> expected = {
            {ProcedureStep::SetTargetAndEntry, ProcedureStep::SetTargetAndEntry}, // refused: no plan
            {ProcedureStep::SetTargetAndEntry, ProcedureStep::SetTargetAndEntry}, // refused: unreachable
            {ProcedureStep::SetTargetAndEntry, ProcedureStep::Align},
            {ProcedureStep::Align, ProcedureStep::Insert},
            {ProcedureStep::Insert, ProcedureStep::Check},
            {ProcedureStep::Check, ProcedureStep::Check}, // refused: misaligned
            {ProcedureStep::Check, ProcedureStep::Steer},
            {ProcedureStep::Steer, ProcedureStep::Insert},
            {ProcedureStep::Insert, ProcedureStep::Retract},
            {ProcedureStep::Retract, ProcedureStep::Done}};
        QCOMPARE(log.size(), expected.size());
        for (std::size_t i = 0; i < expected.size(); ++i) {
            QCOMPARE_E(log[i].from, expected[i].first);
            QCOMPARE_E(log[i].to, expected[i].second);
        }
        QVERIFY(describe(log[3]).find("alignment error 0.60 deg") != std::string::npos);
        QVERIFY(req(ProcedureTrigger::Restart).accepted);
        QVERIFY(!p.plan().set);
        QCOMPARE(p.corrections(), 0);
    }
    void reachCheckSaysWhichLimitAndByHowMuch()
    {
        const ProcedureConfig c;
        QVERIFY(checkReach(Vec3(0, 0, -0.040), c).reachable());
        // The target: 60, 0, -40 mm is 56.3 deg from -z (limit 25 deg).
        const ReachCheck tilt = checkReach(Vec3(0.060, 0, -0.040), c);
        QVERIFY(tilt.limit == ReachCheck::Limit::Tilt);
        QVERIFY(std::abs(tilt.value * 180 / 3.14159265358979323846 - 56.31) < 0.01);
        QCOMPARE(tilt.threshold, c.tiltLimit);
        const ReachCheck far = checkReach(Vec3(0, 0, -0.095), c);
        QVERIFY(far.limit == ReachCheck::Limit::Stroke);
        QVERIFY(std::abs(far.value - 0.095) < 1e-12);
        QCOMPARE(far.threshold, c.needleStroke);
        QVERIFY(checkReach(Vec3::Zero(), c).limit == ReachCheck::Limit::AtEntryPoint);
        QVERIFY(checkReach(Vec3(std::nan(""), 0, -0.04), c).limit == ReachCheck::Limit::NotFinite);
        // The procedure refuses exactly what checkReach calls unreachable.
        Procedure p(c);
        QVERIFY(p.setTarget(Vec3(0.060, 0, -0.040)));
        const ProcedureRequestResult r = p.request(ProcedureTrigger::PlanConfirmed, 0);
        QVERIFY(!r.accepted);
        QVERIFY(r.refusal == ProcedureRefusal::TargetUnreachable);
    }

    void namesRoundTrip()
    {
        for (int i = 0; i < static_cast<int>(ProcedureTrigger::Count); ++i)
            QVERIFY(procedureTriggerNamed(toString(static_cast<ProcedureTrigger>(i))) ==
                    static_cast<ProcedureTrigger>(i));
        for (int i = 0; i <= static_cast<int>(ProcedureRefusal::NotRetracted); ++i)
            QVERIFY(procedureRefusalNamed(toString(static_cast<ProcedureRefusal>(i))) ==
                    static_cast<ProcedureRefusal>(i));
        QVERIFY(procedureTriggerNamed("no-such-trigger") == ProcedureTrigger::Count);
    }

    void pauseContinueAndAbort()
    {
        Procedure p;
        // Entry and target in the phantom's frame: the slave sits at the entry point.
        QVERIFY(p.setPlan(Vec3(0.010, 0.020, 0.0), Vec3(0.010, 0.020, -0.090)));
        QCOMPARE_E(p.request(ProcedureTrigger::PlanConfirmed, 0).refusal,
                   ProcedureRefusal::TargetUnreachable); // 90 mm > stroke
        QVERIFY(p.setPlan(Vec3(0.010, 0.020, 0.0), Vec3(0.010, 0.020, -0.040)));
        QVERIFY((p.plan().targetFromRcm() - Vec3(0, 0, -0.04)).norm() < 1e-15);
        QVERIFY(p.request(ProcedureTrigger::PlanConfirmed, 0).accepted);
        QVERIFY(!p.setPlan(Vec3::Zero(), Vec3(0, 0, -0.03)));     // the plan is fixed once confirmed
        QVERIFY(!p.request(ProcedureTrigger::Pause, 0).accepted); // not while aligning
        p.update(meas(0.2, 40, 0, 40), 0);
        QCOMPARE_E(p.step(), ProcedureStep::Insert);
        p.update(meas(0.2, 20, 20, 20), 0);
        QVERIFY(p.request(ProcedureTrigger::Pause, 0).accepted);
        QCOMPARE_E(p.step(), ProcedureStep::Check);
        QVERIFY(p.request(ProcedureTrigger::Continue, 0).accepted);
        QCOMPARE_E(p.step(), ProcedureStep::Insert);
        QVERIFY(p.request(ProcedureTrigger::StartRetract, 0).accepted); // abort
        QCOMPARE_E(p.request(ProcedureTrigger::Restart, 0).refusal, ProcedureRefusal::NotAllowedInStep);
        p.update(meas(0.2, 20, 20, 20), 0);
        QCOMPARE_E(p.step(), ProcedureStep::Retract); // not out yet
        p.update(meas(0.2, 40, 0.0, 40), 0);
        QCOMPARE_E(p.step(), ProcedureStep::Done);
    }
    void everyStepSaysWhatToDoAndWhatEndsIt()
    {
        for (int s = 0; s < static_cast<int>(ProcedureStep::Count); ++s) {
            const StepInfo info = stepInfo(static_cast<ProcedureStep>(s));
            QVERIFY(std::strlen(info.instruction) > 20);
            QVERIFY(std::strlen(info.endsWhen) > 5);
        }
        QCOMPARE_E(stepInfo(ProcedureStep::Align).measurement, EndingMeasurement::AlignmentError);
        QCOMPARE_E(stepInfo(ProcedureStep::Steer).measurement, EndingMeasurement::AlignmentError);
        QCOMPARE_E(stepInfo(ProcedureStep::Insert).measurement, EndingMeasurement::TipToTarget);
        QCOMPARE_E(stepInfo(ProcedureStep::Check).measurement, EndingMeasurement::TipToTarget);
        QCOMPARE_E(stepInfo(ProcedureStep::Retract).measurement, EndingMeasurement::Depth);
    }
    void measurementsFromTheSlavePose()
    {
        // Target 40 mm along a 10 deg tilt about x; a pose with mu1 = -10 deg points the needle there.
        const Vec3 target = Vec3(0, std::sin(deg2rad(10)), -std::cos(deg2rad(10))) * 0.04;
        SlavePose pose;
        pose.mu = Vec3(deg2rad(10), 0, 0);
        const Vec3 axis = -(eulerXyz(pose.mu) * Vec3::UnitZ());
        QVERIFY((axis - target.normalized()).norm() < 1e-12);
        ProcedureMeasurements m = measureProcedure(pose, 0.03, target);
        QVERIFY(m.alignmentError < 1e-9);
        QVERIFY(std::abs(m.tipToTarget - 0.01) < 1e-12);
        QVERIFY(std::abs(m.depthToTarget - 0.01) < 1e-12);
        pose.mu = Vec3(deg2rad(12), 0, 0);
        m = measureProcedure(pose, 0.04, target);
        QVERIFY(std::abs(m.alignmentError - deg2rad(2)) < 1e-9);
        QVERIFY(std::abs(m.tipToTarget - 2 * 0.04 * std::sin(deg2rad(1))) < 1e-12); // chord
    }
    void punctureOnAnOkamuraLikeTrace()
    {
        PunctureDetector det(PunctureDetectorConfig{}, kT, PhantomLayout::defaults());
        Signal sig(11);
        // Needle at 5 mm/s: skin stiffness to 1.6 N, puncture, drop to 0.4 N within 3 ms, then
        // friction grows; the almond's stiffness from 35.5 mm to 3.0 N, puncture, drop by 1.8 N.
        std::vector<PunctureEvent> events;
        enum { Skin, SkinDrop, Gel, Almond, AlmondDrop, Inside } phase = Skin;
        double dropStart = 0, clean = 0;
        for (int i = 0; i < 9000; ++i) {
            const double t = i * kT;
            const double x = 5.0 * t; // mm
            const double gel = 0.4 + 0.006 * std::max(0.0, x - 5.95);
            switch (phase) {
            case Skin:
                clean = 0.15 * x + 0.02 * x * x;
                if (clean >= 1.6) phase = SkinDrop, dropStart = x;
                break;
            case SkinDrop:
                clean = 1.6 - 1.2 * std::min(1.0, (x - dropStart) / 0.015);
                if (x - dropStart >= 0.015) phase = Gel;
                break;
            case Gel:
                clean = gel;
                if (x >= 35.5) phase = Almond;
                break;
            case Almond: {
                const double y = x - 35.5;
                clean = gel + 0.9 * y + 0.1 * y * y;
                if (clean >= 3.0) phase = AlmondDrop, dropStart = x;
                break;
            }
            case AlmondDrop:
                clean = 3.0 - 1.8 * std::min(1.0, (x - dropStart) / 0.01);
                if (x - dropStart >= 0.01) phase = Inside;
                break;
            case Inside: clean = 1.2 + 0.02 * (x - dropStart); break;
            }
            if (det.update(sig(clean), x * 1e-3, t)) events.push_back(det.lastEvent());
        }
        QCOMPARE(events.size(), std::size_t{2});
        QVERIFY2(std::abs(events[0].peakForce - 1.6) < 0.08, qPrintable(QString::number(events[0].peakForce)));
        QVERIFY(events[0].forceAfter < 1.0);
        QVERIFY(std::abs(events[0].depth - 5.95e-3) < 0.3e-3);
        QCOMPARE(std::string(events[0].layer.name.data()), std::string("gelatin"));
        QCOMPARE(events[0].layer.kind, LayerKind::Layer);
        QVERIFY(std::abs(events[1].peakForce - 3.0) < 0.1);
        QCOMPARE(events[1].layer.kind, LayerKind::Target);
        QCOMPARE(std::string(events[1].layer.name.data()), std::string("almond"));
        QCOMPARE(det.count(), 2);
    }
    void unloadingByARetreatIsNotAPuncture()
    {
        // A needle pressing the almond (1.5 N) that is pulled back 0.3 mm in 20 ms (a haptic loop
        // bouncing it off the target): the force falls by 1.1 N as the tissue unloads. The same
        // fall with the needle still advancing is a rupture. Measured in the scenario at 3 mm/s of
        // handle (before the fix): 0.6-0.9 N drops within 20 ms with the needle 0.1-0.3 mm back.
        for (bool retreat : {true, false}) {
            PunctureDetector det(PunctureDetectorConfig{}, kT, PhantomLayout::defaults());
            Signal sig(7);
            int n = 0;
            for (int i = 0; i < 1000; ++i) {
                const double t = i * kT;
                const double u = std::clamp((t - 0.5) / 0.02, 0.0, 1.0); // the fall, 0.5 .. 0.52 s
                const double clean = 1.5 - 1.1 * u;
                const double depth = retreat ? 0.0366 - 0.0003 * u : 0.0366 + 0.0015 * (t - 0.5) * (t > 0.5);
                if (det.update(sig(clean), depth, t)) ++n;
            }
            QVERIFY2(n == (retreat ? 0 : 1), qPrintable(QString("retreat %1: %2 events").arg(retreat).arg(n)));
        }
        // The tolerance: a few micrometres of drive jitter during a real rupture do not hide it.
        PunctureDetectorConfig c;
        QVERIFY(c.maxRetreat > 5e-6 && c.maxRetreat < 0.1e-3);
        PunctureDetector det(c, kT, PhantomLayout::defaults());
        int n = 0;
        for (int i = 0; i < 1000; ++i) {
            const double t = i * kT;
            const double clean = t < 0.5 ? 2.0 : 0.5;
            const double jitter = (i % 2) ? 3e-6 : 0.0;
            if (det.update(clean, 0.02 - jitter, t)) ++n;
        }
        QCOMPARE(n, 1);
    }
    void noFalsePositivesOnNoisyFlatAndRampingSignals()
    {
        struct Case {
            const char* name;
            std::function<double(double)> clean;
        };
        const std::vector<Case> cases = {
            {"flat 0 N", [](double) { return 0.0; }},
            {"flat 1 N", [](double) { return 1.0; }},
            {"flat 4 N", [](double) { return 4.0; }},
            {"ramp up 1 N/s", [](double t) { return 1.0 * t; }},
            {"ramp down 2 N/s", [](double t) { return std::max(0.0, 6.0 - 2.0 * t); }},
            {"ramp down 8 N/s", [](double t) { return std::max(0.0, 6.0 - 8.0 * t); }},
            {"slow wave", [](double t) { return 1.0 + 0.5 * std::sin(2 * std::numbers::pi * 0.5 * t); }},
        };
        unsigned seed = 100;
        for (const Case& c : cases) {
            for (bool filtered : {true, false}) {
                PunctureDetector det(PunctureDetectorConfig{}, kT, PhantomLayout::defaults());
                Signal sig(seed++);
                int n = 0;
                for (int i = 0; i < 10000; ++i) {
                    const double t = i * kT;
                    const double f = filtered ? sig(c.clean(t)) : sig.raw(c.clean(t));
                    if (det.update(f, 0.01, t)) ++n;
                }
                QVERIFY2(n == 0, qPrintable(QString("%1 (%2): %3 false events").arg(c.name).arg(filtered).arg(n)));
            }
        }
    }
    void layersFromDepth()
    {
        const PhantomLayout p = PhantomLayout::defaults();
        QCOMPARE(layerAt(p, -0.001).kind, LayerKind::Outside);
        QCOMPARE(std::string(layerAt(p, 0.001).name.data()), std::string("skin"));
        QCOMPARE(std::string(layerAt(p, 0.010).name.data()), std::string("gelatin"));
        QCOMPARE(layerAt(p, 0.040).kind, LayerKind::Target);
        QCOMPARE(std::string(layerAt(p, 0.050).name.data()), std::string("gelatin"));
        QCOMPARE(layerAt(p, 0.070).kind, LayerKind::Beyond);
        PhantomLayout q;
        for (int i = 0; i < 6; ++i)
            QVERIFY(q.addLayer("a-very-long-layer-name-that-gets-cut", 0.001));
        QVERIFY(!q.addLayer("x", 0.001));
        QCOMPARE(std::strlen(layerAt(q, 0.0005).name.data()), std::size_t{23});
    }
    void forceControlledInsertionKeepsForceUnderTheLimit()
    {
        for (const auto& [limit, band] : {std::pair{1.2, 0.25}, std::pair{2.0, 0.25}, std::pair{2.0, 1e-6}}) {
            ForceControlledInsertionConfig c;
            c.forceLimit = limit;
            c.speed = 0.003;
            ForceControlledInsertion ctl(c, kT);
            Tissue tissue;
            tissue.karnoppBand = band;
            Signal sig(5);
            ctl.start(0.0);
            double depth = 0, lastDepth = 0, maxForce = 0, sensed = 0;
            for (int i = 0; i < 30000; ++i) {
                const InsertionOutput o = ctl.update(sensed);
                depth += (o.depthTarget - depth) * (kT / 0.005); // needle drive lag 5 ms
                const double f = tissue.force(depth * 1e3, (depth - lastDepth) / kT);
                lastDepth = depth;
                maxForce = std::max(maxForce, f);
                sensed = sig(f);
            }
            QVERIFY2(maxForce < limit,
                     qPrintable(QString("limit %1, band %2: max %3").arg(limit).arg(band).arg(maxForce)));
            if (limit < 1.6) {
                QVERIFY(!tissue.skinCut); // stopped against the skin, never punctured it
                QVERIFY(maxForce > limit - 0.4);
            } else {
                QVERIFY(tissue.skinCut);    // 1.6 N < limit: through the skin
                QVERIFY(!tissue.almondCut); // but the almond (3 N) stops it
                QVERIFY(depth > 0.0355 && depth < 0.040);
            }
        }
        // Inactive: holds; at the stroke end it stops.
        ForceControlledInsertionConfig c;
        c.maxDepth = 0.005;
        c.speed = 0.01;
        ForceControlledInsertion ctl(c, kT);
        QCOMPARE(ctl.update(0).depthTarget, 0.0);
        ctl.start(0.004);
        InsertionOutput o;
        for (int i = 0; i < 1000; ++i)
            o = ctl.update(0);
        QCOMPARE(o.depthTarget, 0.005);
        QVERIFY(o.flags & kInsertionAtMaxDepth);
        o = ctl.update(std::nan(""));
        QCOMPARE(o.speed, 0.0);
    }
};

QTEST_GUILESS_MAIN(TestProcedure)
#include "tst_procedure.moc"
