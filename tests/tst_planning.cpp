// The plan check (core/planning): a refusal for each limit, constructed so that exactly that
// limit fails (the reason names it, the excess is right), a reachable plan, the clearance from a
// capsule against hand-computed geometry, the margin refusal and its configuration key; the vessel
// and the target found in the phantom's CT against the phantom's truth; the breach monitor's levels
// (warning, latched hold, hysteresis) without allocating.
#include "core/config/control_config.hpp"
#include "core/planning/breach_monitor.hpp"
#include "core/planning/image_structures.hpp"
#include "core/planning/plan_check.hpp"
#include "hardware/sim/phantom_image.hpp"
#include "support/counting_new.hpp"

#include <QtTest>
#include <cmath>

using namespace ns;
using namespace ns::planning;

namespace {

constexpr double kMm = 1e-3;

Plan robotPlan(const Vec3& entryMm, const Vec3& targetMm)
{
    Plan p;
    p.entryRobot = entryMm * kMm;
    p.targetRobot = targetMm * kMm;
    return p;
}

ProcedureConfig procedureOf(const SlaveGeometry& g)
{
    ProcedureConfig c;
    c.needleStroke = g.needleStroke;
    c.tiltLimit = g.tiltLimit;
    return c;
}

/// The leg lengths by the paper's formula, written out: |d R z + R t_i - b_i|.
Vec4 legsByHand(const SlaveGeometry& g, const SlavePose& p)
{
    const Mat3 r = rotX(p.mu[0]) * rotY(p.mu[1]) * rotZ(p.mu[2]);
    Vec4 l;
    for (std::size_t i = 0; i < 4; ++i)
        l[static_cast<Eigen::Index>(i)] = (p.d * r.col(2) + r * g.topJoints[i] - g.baseJoints[i]).norm();
    return l;
}

void checkRefused(const PlanCheck& c, PlanLimit limit, double excess, double tolerance, const char* name)
{
    QVERIFY2(c.limit == limit, (std::string(toString(c.limit)) + " / " + describe(c)).c_str());
    QVERIFY2(std::abs(c.excess - excess) < tolerance,
             (describe(c) + ": excess " + std::to_string(c.excess) + ", expected " + std::to_string(excess)).c_str());
    QVERIFY2(describe(c).find(name) == 0, describe(c).c_str());
    QVERIFY(!c.ok());
}

double lineDistance(const Vec3& p, const Vec3& a, const Vec3& b)
{
    return (p - a).cross(b - a).norm() / (b - a).norm();
}

} // namespace

class TestPlanning : public QObject {
    Q_OBJECT

private slots:
    void segmentGeometryAgainstHandComputedValues()
    {
        // Crossing at right angles 5 mm apart: the closest points are the crossing's feet.
        SegmentClosest c = closestBetweenSegments(Vec3(0, 0, 0), Vec3(0, 0, -0.04), Vec3(0.005, -0.01, -0.01),
                                                  Vec3(0.005, 0.01, -0.01));
        QVERIFY(std::abs(c.distance - 0.005) < 1e-12);
        QVERIFY(std::abs(c.s - 0.25) < 1e-12);
        QVERIFY(std::abs(c.t - 0.5) < 1e-12);
        // Parallel, overlapping: the distance between the lines.
        QVERIFY(std::abs(segmentDistance(Vec3(0, 0, 0), Vec3(0, 0, 1), Vec3(3, 4, 0.5), Vec3(3, 4, 2)) - 5) < 1e-12);
        // Beyond the end: the end point's distance.
        QVERIFY(std::abs(segmentDistance(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(4, 4, 0), Vec3(4, 8, 0)) -
                         std::sqrt(9.0 + 16.0)) < 1e-12);
        // A degenerate segment is a point.
        QVERIFY(std::abs(segmentDistance(Vec3(1, 1, 1), Vec3(1, 1, 1), Vec3(0, 0, 0), Vec3(0, 0, 2)) - std::sqrt(2.0)) <
                1e-12);
        QVERIFY(std::abs(distanceToSegment(Vec3(0, 2, 5), Vec3(0, 0, 0), Vec3(0, 0, 1)) - std::sqrt(4.0 + 16.0)) <
                1e-12);
        const Capsule cap{"v", Vec3(0, 0, 0), Vec3(1, 0, 0), 0.25};
        QVERIFY(std::abs(distanceToWall(Vec3(0.5, 1, 0), cap) - 0.75) < 1e-12);
        QVERIFY(distanceToWall(Vec3(0.5, 0.1, 0), cap) < 0);
    }

    void reachablePlanPointsTheNeedleAtTheTarget()
    {
        const SlaveGeometry g = SlaveGeometry::defaults();
        const Plan p = robotPlan(Vec3(2, 1, 0), Vec3(8, -3, -40));
        const PlanCheck c = checkPlan(p, g, procedureOf(g));
        QVERIFY2(c.ok(), describe(c).c_str());
        QVERIFY(describe(c).find("reachable") == 0);
        QVERIFY(std::abs(c.depth - (Vec3(6, -4, -40) * kMm).norm()) < 1e-12);
        // The tip at that depth (from the RCM on the entry point) is on the target.
        QVERIFY((needleTip(c.pose, c.depth) - p.targetFromRcm()).norm() < 1e-12);
        QCOMPARE(c.pose.mu[2], 0.0);
        QCOMPARE(c.pose.d, g.plateDistanceNominal);
        QVERIFY((c.legs - legsByHand(g, c.pose)).norm() < 1e-12);
        for (int i = 0; i < 4; ++i)
            QVERIFY(c.legs[i] >= g.legMin && c.legs[i] <= g.legMax);
        QVERIFY(!c.clearance.checked);
        // The roll is kept, the plate distance given.
        PlanCheckOptions o;
        o.roll = deg2rad(10);
        o.plateDistance = 0.085;
        const PlanCheck r = checkPlan(p, g, procedureOf(g), nullptr, o);
        QVERIFY2(r.ok(), describe(r).c_str());
        QCOMPARE(r.pose.mu[2], deg2rad(10));
        QCOMPARE(r.pose.d, 0.085);
        QVERIFY((needleTip(r.pose, r.depth) - p.targetFromRcm()).norm() < 1e-12);
    }

    void eachLimitRefusedByHowMuch()
    {
        const SlaveGeometry g = SlaveGeometry::defaults();
        const ProcedureConfig pc = procedureOf(g);
        const double nan = std::nan("");
        checkRefused(checkPlan(robotPlan(Vec3(0, 0, 0), Vec3(nan, 0, -40)), g, pc), PlanLimit::NotFinite, 0, 1e-12,
                     "not-finite");
        PlanCheckOptions badRoll;
        badRoll.roll = std::numeric_limits<double>::infinity();
        checkRefused(checkPlan(robotPlan(Vec3(0, 0, 0), Vec3(0, 0, -40)), g, pc, nullptr, badRoll),
                     PlanLimit::NotFinite, 0, 1e-12, "not-finite");
        checkRefused(checkPlan(robotPlan(Vec3(3, 4, -1), Vec3(3, 4, -1)), g, pc), PlanLimit::AtEntryPoint, 0, 1e-12,
                     "at-entry-point");
        // 30 deg from the axis at 40 mm deep (46 mm from the entry, within the stroke): 5 deg too far.
        const PlanCheck tilt = checkPlan(robotPlan(Vec3(0, 0, 0), Vec3(40 * std::tan(deg2rad(30)), 0, -40)), g, pc);
        checkRefused(tilt, PlanLimit::Tilt, deg2rad(5), 1e-9, "tilt-limit");
        QVERIFY(std::abs(tilt.value - deg2rad(30)) < 1e-9 && std::abs(tilt.threshold - deg2rad(25)) < 1e-12);
        // Straight down 90 mm: 10 mm beyond the 80 mm stroke.
        const PlanCheck deep = checkPlan(robotPlan(Vec3(0, 0, 0), Vec3(0, 0, -90)), g, pc);
        checkRefused(deep, PlanLimit::InsertionStroke, 0.010, 1e-12, "insertion-stroke");
        QCOMPARE(deep.threshold, g.needleStroke);
        // Straight down with the roll kept at 35 deg: 5 deg beyond the 30 deg limit.
        PlanCheckOptions roll;
        roll.roll = deg2rad(35);
        checkRefused(checkPlan(robotPlan(Vec3(0, 0, 0), Vec3(0, 0, -40)), g, pc, nullptr, roll), PlanLimit::Roll,
                     deg2rad(5), 1e-9, "roll-limit");
        // Plate distance 95 mm (range 70..90) and 64 mm.
        PlanCheckOptions far, near;
        far.plateDistance = 0.095;
        near.plateDistance = 0.064;
        const PlanCheck dFar = checkPlan(robotPlan(Vec3(0, 0, 0), Vec3(0, 0, -40)), g, pc, nullptr, far);
        checkRefused(dFar, PlanLimit::PlateDistance, 0.005, 1e-12, "plate-distance");
        QCOMPARE(dFar.threshold, g.plateDistanceMax);
        const PlanCheck dNear = checkPlan(robotPlan(Vec3(0, 0, 0), Vec3(0, 0, -40)), g, pc, nullptr, near);
        checkRefused(dNear, PlanLimit::PlateDistance, 0.006, 1e-12, "plate-distance");
        QCOMPARE(dNear.threshold, g.plateDistanceMin);
    }

    void legStrokeNamesTheLegAndTheExcess()
    {
        // A tilted aim makes the legs differ; the stroke's top is set between the longest and the
        // second longest, so exactly one leg fails, by (longest - legMax).
        SlaveGeometry g = SlaveGeometry::defaults();
        const Plan p = robotPlan(Vec3(0, 0, 0), Vec3(12, 5, -40));
        const PlanCheck free = checkPlan(p, g, procedureOf(g));
        QVERIFY2(free.ok(), describe(free).c_str());
        const Vec4 legs = legsByHand(g, free.pose);
        Eigen::Index longest = 0;
        legs.maxCoeff(&longest);
        double second = 0;
        for (Eigen::Index i = 0; i < 4; ++i)
            if (i != longest) second = std::max(second, legs[i]);
        QVERIFY(legs[longest] - second > 1e-4);
        g.legMax = 0.5 * (legs[longest] + second);
        const PlanCheck c = checkPlan(p, g, procedureOf(g));
        checkRefused(c, PlanLimit::LegStroke, legs[longest] - g.legMax, 1e-12, "leg-stroke");
        QCOMPARE(c.leg, static_cast<int>(longest));
        QCOMPARE(c.threshold, g.legMax);
        QVERIFY(describe(c).find("leg " + std::to_string(longest + 1)) != std::string::npos);
        // And below the stroke's bottom: the shortest leg.
        g = SlaveGeometry::defaults();
        Eigen::Index shortest = 0;
        legs.minCoeff(&shortest);
        double secondShort = 1;
        for (Eigen::Index i = 0; i < 4; ++i)
            if (i != shortest) secondShort = std::min(secondShort, legs[i]);
        g.legMin = 0.5 * (legs[shortest] + secondShort);
        const PlanCheck low = checkPlan(p, g, procedureOf(g));
        checkRefused(low, PlanLimit::LegStroke, g.legMin - legs[shortest], 1e-12, "leg-stroke");
        QCOMPARE(low.leg, static_cast<int>(shortest));
    }

    void clearanceAgainstHandComputedGeometry()
    {
        const SlaveGeometry g = SlaveGeometry::defaults();
        ProcedureConfig pc = procedureOf(g);
        QCOMPARE(pc.clearanceMargin, 0.003); // the default
        const Plan p = robotPlan(Vec3(0, 0, 0), Vec3(0, 0, -40));
        // A tube in the plane x = 5 mm, crossing the path's line at 20 mm deep: its axis is 5 mm
        // from the path there, its wall 5 - 1.5 = 3.5 mm.
        const Capsule skew{"vessel", Vec3(5, -10, -30) * kMm, Vec3(5, 10, -10) * kMm, 1.5 * kMm};
        const PlanCheck c = checkPlan(p, g, pc, &skew);
        QVERIFY2(c.ok(), describe(c).c_str());
        QVERIFY(c.clearance.checked);
        QCOMPARE(c.clearance.structure, std::string("vessel"));
        QVERIFY(std::abs(c.clearance.distance - 3.5e-3) < 1e-12);
        QVERIFY(std::abs(c.clearance.alongPath - 20e-3) < 1e-12);
        QVERIFY((c.clearance.pointOnPath - Vec3(0, 0, -20) * kMm).norm() < 1e-12);
        QVERIFY((c.clearance.pointOnStructure - Vec3(5, 0, -20) * kMm).norm() < 1e-12);
        QVERIFY(describe(c).find("3.50 mm clear of vessel") != std::string::npos);
        // Beyond the target: the least distance is from the target (the path's end), 10 mm below.
        const Capsule below{"vessel", Vec3(-10, 0, -50) * kMm, Vec3(10, 0, -50) * kMm, 1 * kMm};
        const PlanCheck b = checkPlan(p, g, pc, &below);
        QVERIFY(std::abs(b.clearance.distance - 9e-3) < 1e-12);
        QVERIFY(std::abs(b.clearance.alongPath - 40e-3) < 1e-12);
        // The margin: 4 mm refuses the skew tube by 0.5 mm.
        pc.clearanceMargin = 0.004;
        checkRefused(checkPlan(p, g, pc, &skew), PlanLimit::Clearance, 0.5e-3, 1e-12, "clearance");
        // A tube across the path: negative clearance (inside the structure), refused.
        const Capsule across{"vessel", Vec3(-10, 0, -25) * kMm, Vec3(10, 0, -25) * kMm, 1.5 * kMm};
        const PlanCheck x = checkPlan(p, g, pc, &across);
        checkRefused(x, PlanLimit::Clearance, 0.004 + 1.5e-3, 1e-12, "clearance");
        QVERIFY(x.clearance.distance < 0);
        // A kinematic limit comes first; the clearance is still reported.
        const PlanCheck deep = checkPlan(robotPlan(Vec3(0, 0, 0), Vec3(0, 0, -90)), g, pc, &across);
        QVERIFY(deep.limit == PlanLimit::InsertionStroke && deep.clearance.checked);
    }

    void marginKeyReadAndValidated()
    {
        Json root = Json::parse(R"({"procedure": {"clearance_margin_mm": 4.5}})");
        QCOMPARE(ControlConfig::fromJson(root).procedure.steps.clearanceMargin, 4.5e-3);
        QCOMPARE(ControlConfig::fromJson(Json::object()).procedure.steps.clearanceMargin, 3e-3);
        for (const char* bad :
             {R"({"procedure": {"clearance_margin_mm": -1}})", R"({"procedure": {"clearance_margin_mm": 60}})",
              R"({"procedure": {"clearance_margin_mm": "3"}})"}) {
            try {
                (void)ControlConfig::fromJson(Json::parse(bad));
                QFAIL(bad);
            } catch (const ConfigError& e) {
                QVERIFY2(std::string(e.what()).find("procedure.clearance_margin_mm") != std::string::npos, e.what());
            }
        }
    }

    void breachMonitorWarnsThenHolds()
    {
        // A tube along x at the origin, radius 1 mm; the tip comes down the z axis onto it.
        BreachMonitor m(breachConfigOf(ProcedureConfig{})); // warning 3 mm, hold 1.5 mm
        const Vec3 above(0, 0, 1);
        QVERIFY(m.update(above * 0.010) == BreachLevel::Clear); // no structure yet: clear
        QVERIFY(!m.hasStructure());
        m.setStructure(Capsule{"vessel", Vec3(-0.02, 0, 0), Vec3(0.02, 0, 0), 0.001});
        const auto at = [&](double wallMm) { return m.update(above * (0.001 + wallMm * 1e-3)); };
        QVERIFY(at(10) == BreachLevel::Clear);
        QVERIFY(std::abs(m.distance() - 0.010) < 1e-12);
        QVERIFY(at(3.0) == BreachLevel::Warning); // at the warning distance
        QCOMPARE(m.warnings(), 1u);
        QVERIFY(at(3.3) == BreachLevel::Warning); // within the 0.5 mm hysteresis
        QVERIFY(at(3.6) == BreachLevel::Clear);
        QVERIFY(at(2.0) == BreachLevel::Warning);
        QCOMPARE(m.warnings(), 2u);
        QVERIFY(at(1.5) == BreachLevel::Hold);
        QCOMPARE(m.holds(), 1u);
        QVERIFY(at(20) == BreachLevel::Hold); // latched
        QVERIFY(std::abs(m.minDistance() - 0.0015) < 1e-12);
        m.reset();
        QVERIFY(m.level() == BreachLevel::Clear);
        QVERIFY(at(20) == BreachLevel::Clear);
        // A non-finite tip is taken as at the wall.
        QVERIFY(m.update(Vec3(std::nan(""), 0, 0)) == BreachLevel::Hold);
        QCOMPARE(std::string(toString(BreachLevel::Hold)), std::string("hold"));
        // Real-time safe: thousands of cycles, no allocation.
        m.reset();
        const std::uint64_t before = tAllocations;
        double sum = 0;
        for (int i = 0; i < 10000; ++i)
            sum += static_cast<double>(m.update(Vec3(0.001 * std::sin(i * 1e-3), 0, 0.002 + 0.01 * (i % 100) * 1e-2)));
        QCOMPARE(tAllocations - before, std::uint64_t{0});
        QVERIFY(sum > 0);
    }

    void breachKeysReadAndValidated()
    {
        const Json root = Json::parse(R"({"procedure": {"breach_warning_mm": 5, "breach_hold_mm": 2}})");
        const ProcedureConfig p = ControlConfig::fromJson(root).procedure.steps;
        QCOMPARE(p.breachWarning, 5e-3);
        QCOMPARE(p.breachHold, 2e-3);
        const ProcedureConfig d = ControlConfig::fromJson(Json::object()).procedure.steps;
        QCOMPARE(d.breachWarning, 3e-3);
        QCOMPARE(d.breachHold, 1.5e-3);
        try {
            (void)ControlConfig::fromJson(
                Json::parse(R"({"procedure": {"breach_warning_mm": 2, "breach_hold_mm": 2}})"));
            QFAIL("a hold distance not below the warning was accepted");
        } catch (const ConfigError& e) {
            QVERIFY2(std::string(e.what()).find("procedure.breach_hold_mm") != std::string::npos, e.what());
            QVERIFY2(std::string(e.what()).find("breach_warning_mm") != std::string::npos, e.what());
        }
    }

    void planKeptInImageAndRobotCoordinates()
    {
        const imaging::RigidTransform toImage = sim::phantomRobotToImage();
        const imaging::RigidTransform toRobot = toImage.inverse();
        const Vec3 entry = toImage.apply(Vec3::Zero()), target = toImage.apply(Vec3(6, -4, -40) * kMm);
        const Plan p = planFromImage(toRobot, entry, target);
        QVERIFY(p.entryLps == entry && p.targetLps == target);
        QVERIFY(p.entryRobot.norm() < 1e-12);
        QVERIFY((p.targetRobot - Vec3(6, -4, -40) * kMm).norm() < 1e-12);
    }

    void vesselAndTargetFoundInThePhantomCt()
    {
        sim::PhantomParams phantom = sim::PhantomParams::defaults();
        phantom.target.centre = Vec3(6, -4, -40) * kMm; // the target-tracking scenario's almond
        const imaging::Volume ct = sim::makePhantomCt(phantom);
        const imaging::RigidTransform toRobot = sim::phantomRobotToImage().inverse();
        const double voxel = ct.spacing.maxCoeff(), pixel = ct.spacing.minCoeff();

        const auto v = segmentVessel(ct);
        QVERIFY2(v.ok(), v.ok() ? "" : v.error().message().c_str());
        const Vec3 from = toRobot.apply(v->capsule.from), to = toRobot.apply(v->capsule.to);
        const sim::PhantomVessel& truth = phantom.features.vessel;
        // The truth's end points lie on the fitted axis (within a pixel), the ends within a voxel.
        QVERIFY2(lineDistance(truth.from, from, to) < pixel && lineDistance(truth.to, from, to) < pixel,
                 (std::to_string(lineDistance(truth.from, from, to)) + " " +
                  std::to_string(lineDistance(truth.to, from, to)))
                     .c_str());
        const bool same = (from - truth.from).norm() < (from - truth.to).norm();
        const Vec3 a = same ? from : to, b = same ? to : from;
        QVERIFY2((a - truth.from).norm() < voxel && (b - truth.to).norm() < voxel,
                 (std::to_string((a - truth.from).norm()) + " " + std::to_string((b - truth.to).norm())).c_str());
        QVERIFY2(std::abs(v->capsule.radius - truth.radius) < pixel, std::to_string(v->capsule.radius).c_str());
        QVERIFY(v->elongation > 4);

        const auto t = findTarget(ct);
        QVERIFY2(t.ok(), t.ok() ? "" : t.error().message().c_str());
        const double err = (toRobot.apply(t->centroidLps) - phantom.target.centre).norm();
        QVERIFY2(err < pixel, std::to_string(err).c_str());
        // Seeded from a pick inside the almond: the same component.
        TargetSearch seeded;
        seeded.seedIjk = ct.lpsToIjk(sim::phantomRobotToImage().apply(phantom.target.centre + Vec3(3, 0, 0) * kMm));
        const auto s = findTarget(ct, seeded);
        QVERIFY(s.ok() && (s->centroidLps - t->centroidLps).norm() < 1e-9);
        qInfo("vessel: ends %.3f, %.3f mm off, axis %.3f, %.3f mm off, radius %.3f mm (truth %.3f); target %.3f mm off",
              (a - truth.from).norm() * 1e3, (b - truth.to).norm() * 1e3, lineDistance(truth.from, from, to) * 1e3,
              lineDistance(truth.to, from, to) * 1e3, v->capsule.radius * 1e3, truth.radius * 1e3, err * 1e3);
        // Without a vessel there is nothing elongated to find: refused with the band.
        phantom.features.hasVessel = false;
        const auto none = segmentVessel(sim::makePhantomCt(phantom));
        QVERIFY(!none.ok());
        QVERIFY2(none.error().message().find("[140, 1000]") != std::string::npos, none.error().message().c_str());
    }
};

QTEST_GUILESS_MAIN(TestPlanning)
#include "tst_planning.moc"
