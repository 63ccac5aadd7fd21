// Slave kinematics over the workspace: IK/FK round trip, Jacobian, conditioning, limit statuses,
// the RCM property and configuration refusals.
#include "core/kinematics/slave_kinematics.hpp"
#include "support/test_support.hpp"

#include <QtTest>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <new>

// Counts heap allocations so the real-time functions can be checked for none.
#include "support/counting_new.hpp"

using namespace ns;

namespace {

#ifdef NDEBUG
constexpr int kSamples = 5000;
constexpr int kGridFkStride = 1; // FK round trip on every boundary grid point
#else
constexpr int kSamples = 1000; // sanitizer / debug builds: still thousands of FK iterations
constexpr int kGridFkStride = 9;
#endif

// Deterministic uniform numbers (independent of the standard library's distributions).
struct Rng {
    std::uint64_t s;
    explicit Rng(std::uint64_t seed) : s(seed) {}
    std::uint64_t next()
    {
        s += 0x9E3779B97F4A7C15ull; // splitmix64
        std::uint64_t z = s;
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    double uniform(double a, double b) { return a + (b - a) * static_cast<double>(next() >> 11) * 0x1.0p-53; }
};

// A pose with the axis R z at the given tilt and azimuth (R z = (s2, -s1 c2, c1 c2)).
SlavePose poseFromAxis(double tilt, double azimuth, double roll, double d)
{
    const Vec3 axis(std::sin(tilt) * std::cos(azimuth), std::sin(tilt) * std::sin(azimuth), std::cos(tilt));
    SlavePose p;
    p.mu = Vec3(std::atan2(-axis[1], axis[2]), std::asin(axis[0]), roll);
    p.d = d;
    return p;
}

// Uniform over the workspace: tilt <= 25 deg (area-uniform over the cone), |roll| <= 30 deg, d in [70, 90] mm.
SlavePose randomWorkspacePose(Rng& rng)
{
    const double tilt = deg2rad(25.0) * std::sqrt(rng.uniform(0, 1));
    return poseFromAxis(tilt, rng.uniform(-kPi, kPi), deg2rad(rng.uniform(-30, 30)), rng.uniform(0.070, 0.090));
}

double poseError(const SlavePose& a, const SlavePose& b)
{
    return std::max((a.mu - b.mu).cwiseAbs().maxCoeff(), std::abs(a.d - b.d));
}

Json shippedConfig()
{
    return parseJsonText(test::readFile(test::resourcePath("config/default-rig.json")), "rig").value();
}

std::string errorOf(const std::function<void()>& f)
{
    try {
        f();
    } catch (const ConfigError& e) {
        return e.what();
    }
    return {};
}

// Loads the shipped "slave" section after `edit` changed it.
std::string refusal(const std::function<void(Json&)>& edit)
{
    Json root = shippedConfig();
    edit(root["slave"]);
    return errorOf([&] { SlaveGeometry::fromJson(JsonReader(root["slave"], "slave")); });
}

} // namespace

class TestSlaveKinematics : public QObject {
    Q_OBJECT
private slots:
    void shippedConfigIsTheDefault()
    {
        const Json root = shippedConfig();
        const SlaveGeometry g = SlaveGeometry::fromJson(JsonReader(root["slave"], "slave"));
        const SlaveGeometry d = SlaveGeometry::defaults();
        QCOMPARE(g.baseRadius, 0.060);
        QCOMPARE(g.topRadius, 0.040);
        QVERIFY(std::abs(g.baseOffset - deg2rad(30)) < 1e-15 && std::abs(g.topOffset - deg2rad(60)) < 1e-15);
        QVERIFY(std::abs(g.tiltLimit - d.tiltLimit) < 1e-15 && std::abs(g.rollLimit - d.rollLimit) < 1e-15);
        QCOMPARE(g.plateDistanceMin, d.plateDistanceMin);
        QCOMPARE(g.plateDistanceNominal, d.plateDistanceNominal);
        QCOMPARE(g.plateDistanceMax, d.plateDistanceMax);
        QCOMPARE(g.legMin, d.legMin);
        QCOMPARE(g.legMax, d.legMax);
        QCOMPARE(g.needleStroke, 0.080);
        QCOMPARE(g.needleLength, 0.080);
        for (std::size_t i = 0; i < 4; ++i) {
            QVERIFY((g.baseJoints[i] - d.baseJoints[i]).norm() < 1e-15);
            QVERIFY((g.topJoints[i] - d.topJoints[i]).norm() < 1e-15);
        }
        d.validate();
    }

    void jointPattern()
    {
        const SlaveGeometry g = SlaveGeometry::defaults();
        const double b[4] = {30, 150, 210, -30};
        const double t[4] = {60, 120, 240, -60};
        for (std::size_t i = 0; i < 4; ++i) {
            const Vec3 eb(0.060 * std::cos(deg2rad(b[i])), 0.060 * std::sin(deg2rad(b[i])), 0);
            const Vec3 et(0.040 * std::cos(deg2rad(t[i])), 0.040 * std::sin(deg2rad(t[i])), 0);
            QVERIFY2((g.baseJoints[i] - eb).norm() < 1e-15, qPrintable(QString("base joint %1").arg(i + 1)));
            QVERIFY2((g.topJoints[i] - et).norm() < 1e-15, qPrintable(QString("top joint %1").arg(i + 1)));
        }
    }

    void homeLegsClosedForm()
    {
        // At home every leg spans d along z plus the chord between joints 30 deg apart in angle.
        const SlaveGeometry g = SlaveGeometry::defaults();
        SlavePose home;
        home.d = 0.080;
        const SlaveInverseResult r = solveSlaveInverse(g, home);
        QCOMPARE(r.status, SlaveStatus::Ok);
        const double chord2 = 0.06 * 0.06 + 0.04 * 0.04 - 2 * 0.06 * 0.04 * std::cos(deg2rad(30));
        const double expected = std::sqrt(0.08 * 0.08 + chord2);
        for (int i = 0; i < 4; ++i)
            QVERIFY(std::abs(r.legs[i] - expected) < 1e-15);
        QCOMPARE(r.failedLeg, -1);
    }

    void roundTripOverWorkspace()
    {
        const SlaveGeometry g = SlaveGeometry::defaults();
        Rng rng(20240501);
        double worstError = 0, worstCondition = 0, shortest = 1, longest = 0;
        int worstIterations = 0;
        for (int n = 0; n < kSamples; ++n) {
            const SlavePose p = randomWorkspacePose(rng);
            const SlaveInverseResult ik = solveSlaveInverse(g, p);
            QVERIFY2(ik.status == SlaveStatus::Ok, toString(ik.status));
            SlaveFkState cold; // from the nominal home pose
            const SlaveForwardResult fk = solveSlaveForward(g, ik.legs, cold);
            QVERIFY2(fk.status == SlaveStatus::Ok, toString(fk.status));
            QVERIFY(fk.residual <= 1e-13);
            QVERIFY(cold.valid);
            worstError = std::max(worstError, poseError(fk.pose, p));
            worstIterations = std::max(worstIterations, fk.iterations);
            worstCondition = std::max(worstCondition, fk.conditionNumber);
            shortest = std::min(shortest, ik.legs.minCoeff());
            longest = std::max(longest, ik.legs.maxCoeff());
        }
        qInfo("%d poses: pose error %.3g, FK iterations from home <= %d, condition <= %.4f, legs %.2f..%.2f mm",
              kSamples, worstError, worstIterations, worstCondition, shortest * 1e3, longest * 1e3);
        QVERIFY(worstError < 1e-10);
        QVERIFY(worstIterations <= 6);
        QVERIFY(worstCondition <= 5.32); // see workspaceBoundaryWithinBounds for the exact extremes
        QVERIFY(shortest >= 0.04685 && longest <= 0.1247);
    }

    void workspaceBoundaryWithinBounds()
    {
        // The extremes lie on the workspace's boundary (tilt 25 deg, |roll| 30 deg, d at an end), which
        // random sampling rarely hits: a grid there. KINEMATICS.md rounds them to "condition <= 5.3,
        // legs 47-124 mm"; a fine search gives 5.312 (tilt 25, azimuth 171, roll -30, d 90),
        // 46.90 mm (azimuth -150, roll -28, d 70) and 124.63 mm (azimuth -147.5, roll 30, d 90).
        const SlaveGeometry g = SlaveGeometry::defaults();
        double worstCondition = 0, shortest = 1, longest = 0;
        int worstIterations = 0, count = 0;
        for (double az = -180; az < 180; az += 2.5) {
            for (double roll = -30; roll <= 30; roll += 2) {
                // A hair inside the limits, so that the FK round trip's 1e-12 does not cross them.
                const double r = std::clamp(roll, -30 + 1e-7, 30 - 1e-7);
                for (double d : {0.070 + 1e-10, 0.080, 0.090 - 1e-10}) {
                    const SlavePose p = poseFromAxis(deg2rad(25 - 1e-7), deg2rad(az), deg2rad(r), d);
                    const SlaveInverseResult ik = solveSlaveInverse(g, p);
                    QVERIFY2(ik.status == SlaveStatus::Ok, toString(ik.status));
                    worstCondition = std::max(worstCondition, slaveConditionNumber(g, slaveJacobian(g, p)));
                    shortest = std::min(shortest, ik.legs.minCoeff());
                    longest = std::max(longest, ik.legs.maxCoeff());
                    if (count++ % kGridFkStride != 0) continue;
                    SlaveFkState cold;
                    const SlaveForwardResult fk = solveSlaveForward(g, ik.legs, cold);
                    QVERIFY2(fk.status == SlaveStatus::Ok, toString(fk.status));
                    QVERIFY(poseError(fk.pose, p) < 1e-10);
                    worstIterations = std::max(worstIterations, fk.iterations);
                }
            }
        }
        qInfo("boundary grid: condition <= %.4f, legs %.2f..%.2f mm, FK iterations from home <= %d", worstCondition,
              shortest * 1e3, longest * 1e3, worstIterations);
        QVERIFY(worstIterations <= 6);
        QVERIFY(worstCondition <= 5.32);
        QVERIFY(shortest >= 0.04685 && longest <= 0.1247);
        // The grid does reach the extremes (so the bounds above are tight).
        QVERIFY(worstCondition > 5.30);
        QVERIFY(shortest < 0.0470 && longest > 0.1245);
        // And they stay well inside the configured stroke [40, 130] mm.
        QVERIFY(shortest > g.legMin && longest < g.legMax);
    }

    void warmStartTracksTrajectory()
    {
        // 1 kHz along a sweep of the workspace at 30 deg/s: one or two Newton steps per cycle.
        const SlaveGeometry g = SlaveGeometry::defaults();
        SlaveFkState state;
        int worst = 0;
        double worstError = 0;
        const int steps = kSamples;
        for (int k = 0; k < steps; ++k) {
            const double t = k * 1e-3;
            const SlavePose p = poseFromAxis(deg2rad(20) * std::sin(0.8 * t), deg2rad(30) * t,
                                             deg2rad(25) * std::sin(1.1 * t), 0.080 + 0.008 * std::sin(2.0 * t));
            const SlaveForwardResult fk = solveSlaveForward(g, solveSlaveInverse(g, p).legs, state);
            QVERIFY2(fk.status == SlaveStatus::Ok, toString(fk.status));
            if (k > 0) worst = std::max(worst, fk.iterations);
            worstError = std::max(worstError, poseError(fk.pose, p));
        }
        QVERIFY(worstError < 1e-10);
        QVERIFY2(worst <= 2, qPrintable(QString("iterations %1").arg(worst)));
    }

    void jacobianMatchesFiniteDifferences()
    {
        const SlaveGeometry g = SlaveGeometry::defaults();
        Rng rng(7);
        const double h = 1e-6;
        double worst = 0;
        for (int n = 0; n < kSamples / 5; ++n) {
            const SlavePose p = randomWorkspacePose(rng);
            const Mat4 j = slaveJacobian(g, p);
            for (int c = 0; c < 4; ++c) {
                SlavePose plus = p, minus = p;
                if (c < 3) {
                    plus.mu[c] += h;
                    minus.mu[c] -= h;
                } else {
                    plus.d += h;
                    minus.d -= h;
                }
                const Vec4 fd = (solveSlaveInverse(g, plus).legs - solveSlaveInverse(g, minus).legs) / (2 * h);
                worst = std::max(worst, (fd - j.col(c)).cwiseAbs().maxCoeff());
            }
        }
        qInfo("Jacobian vs central differences: worst |difference| %.3g (m/rad or m/m)", worst);
        QVERIFY(worst < 1e-8);
    }

    void conditionNumberScalesAngleColumns()
    {
        // A design twice as large has the same scaled condition at the scaled pose.
        SlaveGeometry g = SlaveGeometry::defaults();
        SlaveGeometry big = g;
        big.baseRadius *= 2;
        big.topRadius *= 2;
        big.finalize();
        const SlavePose p = poseFromAxis(deg2rad(18), deg2rad(40), deg2rad(12), 0.075);
        SlavePose p2 = p;
        p2.d *= 2;
        const double c1 = slaveConditionNumber(g, slaveJacobian(g, p));
        const double c2 = slaveConditionNumber(big, slaveJacobian(big, p2));
        QVERIFY(std::abs(c1 - c2) < 1e-9 * c1);
        // Unscaled, the angle columns are 40 times smaller: a different (worse) number.
        const Eigen::JacobiSVD<Mat4> raw(slaveJacobian(g, p));
        QVERIFY(raw.singularValues()[0] / raw.singularValues()[3] > 2 * c1);
    }

    void ikLimitStatuses()
    {
        const SlaveGeometry g = SlaveGeometry::defaults();
        const double eps = deg2rad(0.01);
        auto status = [&](SlavePose p) { return solveSlaveInverse(g, p).status; };
        for (double az = -180; az < 180; az += 15) {
            QCOMPARE(status(poseFromAxis(deg2rad(25) - eps, deg2rad(az), 0, 0.08)), SlaveStatus::Ok);
            QCOMPARE(status(poseFromAxis(deg2rad(25) + eps, deg2rad(az), 0, 0.08)), SlaveStatus::TiltLimit);
        }
        QCOMPARE(status(poseFromAxis(0.1, 0.3, deg2rad(30) - eps, 0.08)), SlaveStatus::Ok);
        QCOMPARE(status(poseFromAxis(0.1, 0.3, deg2rad(30) + eps, 0.08)), SlaveStatus::RollLimit);
        QCOMPARE(status(poseFromAxis(0.1, 0.3, -deg2rad(30) - eps, 0.08)), SlaveStatus::RollLimit);
        // A full turn of roll is no roll.
        QCOMPARE(status(poseFromAxis(0.1, 0.3, deg2rad(360 + 10), 0.08)), SlaveStatus::Ok);
        QCOMPARE(status(poseFromAxis(0.1, 0.3, 0, 0.0700001)), SlaveStatus::Ok);
        QCOMPARE(status(poseFromAxis(0.1, 0.3, 0, 0.0699999)), SlaveStatus::DistanceLimit);
        QCOMPARE(status(poseFromAxis(0.1, 0.3, 0, 0.0899999)), SlaveStatus::Ok);
        QCOMPARE(status(poseFromAxis(0.1, 0.3, 0, 0.0900001)), SlaveStatus::DistanceLimit);
        // Tilt is checked first.
        QCOMPARE(status(poseFromAxis(deg2rad(26), 0, deg2rad(40), 0.1)), SlaveStatus::TiltLimit);

        // Leg stroke: narrow the stroke around a pose and find which leg leaves it.
        const SlavePose p = poseFromAxis(deg2rad(20), deg2rad(10), 0, 0.08);
        const Vec4 legs = solveSlaveInverse(g, p).legs;
        Eigen::Index longest = 0, shortest = 0;
        legs.maxCoeff(&longest);
        legs.minCoeff(&shortest);
        SlaveGeometry narrow = g;
        narrow.legMax = legs[longest] - 1e-7;
        SlaveInverseResult r = solveSlaveInverse(narrow, p);
        QCOMPARE(r.status, SlaveStatus::LegStroke);
        QCOMPARE(r.failedLeg, static_cast<int>(longest));
        QVERIFY((r.legs - legs).norm() < 1e-15); // legs still filled
        narrow = g;
        narrow.legMin = legs[shortest] + 1e-7;
        r = solveSlaveInverse(narrow, p);
        QCOMPARE(r.status, SlaveStatus::LegStroke);
        QCOMPARE(r.failedLeg, static_cast<int>(shortest));

        // Refused poses still get their legs.
        const SlavePose far = poseFromAxis(deg2rad(40), 1.0, 0, 0.08);
        const SlaveInverseResult farResult = solveSlaveInverse(g, far);
        QCOMPARE(farResult.status, SlaveStatus::TiltLimit);
        for (int i = 0; i < 4; ++i) {
            QVERIFY(std::abs(farResult.legs[i] - (topJointWorld(g, far, i) - g.baseJoints[std::size_t(i)]).norm()) <
                    1e-15);
        }
        SlavePose bad;
        bad.mu[1] = std::numeric_limits<double>::quiet_NaN();
        bad.d = 0.08;
        QCOMPARE(solveSlaveInverse(g, bad).status, SlaveStatus::InvalidInput);
        bad.mu[1] = 0;
        bad.d = std::numeric_limits<double>::infinity();
        QCOMPARE(solveSlaveInverse(g, bad).status, SlaveStatus::InvalidInput);
    }

    void fkStatuses()
    {
        const SlaveGeometry g = SlaveGeometry::defaults();
        // Just outside each limit: FK solves the pose and reports the limit.
        struct Case {
            SlavePose pose;
            SlaveStatus expected;
        };
        const Case cases[] = {
            {poseFromAxis(deg2rad(25.05), 0.7, 0, 0.08), SlaveStatus::TiltLimit},
            {poseFromAxis(deg2rad(10), 0.7, deg2rad(30.05), 0.08), SlaveStatus::RollLimit},
            {poseFromAxis(deg2rad(10), 0.7, 0, 0.0699), SlaveStatus::DistanceLimit},
            {poseFromAxis(deg2rad(10), 0.7, 0, 0.0901), SlaveStatus::DistanceLimit},
        };
        for (const Case& c : cases) {
            SlaveFkState state;
            const SlaveForwardResult fk = solveSlaveForward(g, solveSlaveInverse(g, c.pose).legs, state);
            QCOMPARE(fk.status, c.expected);
            QVERIFY(poseError(fk.pose, c.pose) < 1e-10);
            QVERIFY(state.valid);
        }
        {
            SlaveGeometry narrow = g;
            const SlavePose p = poseFromAxis(deg2rad(15), 2.0, 0, 0.08);
            const Vec4 legs = solveSlaveInverse(g, p).legs;
            Eigen::Index longest = 0;
            legs.maxCoeff(&longest);
            narrow.legMax = legs[longest] - 1e-6;
            SlaveFkState state;
            const SlaveForwardResult fk = solveSlaveForward(narrow, legs, state);
            QCOMPARE(fk.status, SlaveStatus::LegStroke);
            QCOMPARE(fk.failedLeg, static_cast<int>(longest));
        }
        // Invalid and unreachable inputs: a status, no exception, the warm start kept.
        SlaveFkState state;
        SlavePose p = poseFromAxis(0.2, 0.3, 0.1, 0.08);
        QCOMPARE(solveSlaveForward(g, solveSlaveInverse(g, p).legs, state).status, SlaveStatus::Ok);
        const SlavePose kept = state.previous;
        QCOMPARE(solveSlaveForward(g, Vec4(0.08, std::nan(""), 0.08, 0.08), state).status, SlaveStatus::InvalidInput);
        QCOMPARE(solveSlaveForward(g, Vec4(0.08, -0.01, 0.08, 0.08), state).status, SlaveStatus::InvalidInput);
        const SlaveForwardResult impossible = solveSlaveForward(g, Vec4(0.010, 0.500, 0.010, 0.500), state);
        QVERIFY2(impossible.status == SlaveStatus::NotConverged || impossible.status == SlaveStatus::NearSingular,
                 toString(impossible.status));
        QVERIFY(impossible.residual > 1e-3);
        QVERIFY(poseError(state.previous, kept) == 0);
        QVERIFY(impossible.iterations > 20); // the warm start and the retry from home both ran

        // A roll-singular design (mu_b = mu_t, which validate() refuses) is near-singular at home.
        SlaveGeometry singular = g;
        singular.topOffset = singular.baseOffset;
        singular.finalize();
        SlavePose home;
        home.d = 0.08;
        SlaveFkState fresh;
        const SlaveForwardResult s = solveSlaveForward(singular, solveSlaveInverse(singular, home).legs, fresh);
        QCOMPARE(s.status, SlaveStatus::NearSingular);
        QVERIFY(slaveConditionNumber(singular, slaveJacobian(singular, home)) > 1e12);
    }

    void warmStartFailureRetriesFromHome()
    {
        // A stale warm start far outside the workspace (a mirrored pose) still yields the right answer.
        const SlaveGeometry g = SlaveGeometry::defaults();
        const SlavePose target = poseFromAxis(deg2rad(12), 1.0, deg2rad(-10), 0.085);
        SlaveFkState state;
        state.valid = true;
        state.previous.mu = Vec3(deg2rad(170), deg2rad(80), deg2rad(170));
        state.previous.d = -0.5;
        const SlaveForwardResult fk = solveSlaveForward(g, solveSlaveInverse(g, target).legs, state, 20);
        QCOMPARE(fk.status, SlaveStatus::Ok);
        QVERIFY(poseError(fk.pose, target) < 1e-10);
        QVERIFY(fk.iterations > 6); // both runs counted
    }

    void rcmProperty()
    {
        const SlaveGeometry g = SlaveGeometry::defaults();
        Rng rng(99);
        for (int n = 0; n < kSamples; ++n) {
            const SlavePose p = randomWorkspacePose(rng);
            const Vec3 axis = eulerXyz(p.mu).col(2);
            // The plate centre (mean of the top joints: they are symmetric about it) is on the axis at d.
            Vec3 centre = Vec3::Zero();
            for (int i = 0; i < 4; ++i)
                centre += topJointWorld(g, p, i) / 4;
            QVERIFY((centre - p.d * axis).norm() < 1e-15);
            for (double depth : {0.0, 0.001, 0.02, 0.05, 0.08}) {
                const Vec3 tip = needleTip(p, depth);
                // On the line through the origin along the axis, on the body side, at the depth.
                QVERIFY(tip.cross(axis).norm() < 1e-15);
                QVERIFY(std::abs(tip.dot(axis) + depth) < 1e-15);
                // The tip does not depend on d: the needle pivots about the RCM.
                SlavePose other = p;
                other.d = 0.07;
                QVERIFY((needleTip(other, depth) - tip).norm() == 0);
            }
            // The legs of IK are the distances between the joints.
            const Vec4 legs = solveSlaveInverse(g, p).legs;
            for (int i = 0; i < 4; ++i) {
                QVERIFY(std::abs(legs[i] - (topJointWorld(g, p, i) - g.baseJoints[std::size_t(i)]).norm()) < 1e-15);
            }
        }
        // Home: the needle goes straight down into the body.
        SlavePose home;
        home.d = 0.08;
        QVERIFY((needleTip(home, 0.04) - Vec3(0, 0, -0.04)).norm() < 1e-15);
    }

    void realTimeFunctionsDoNotAllocate()
    {
        const SlaveGeometry g = SlaveGeometry::defaults();
        SlaveFkState state;
        const SlavePose p = poseFromAxis(0.3, 0.4, 0.2, 0.08);
        volatile double sink = 0;
        const long before = static_cast<long>(tAllocations);
        for (int k = 0; k < 100; ++k) {
            SlavePose q = p;
            q.mu[0] += 1e-4 * k;
            const SlaveInverseResult ik = solveSlaveInverse(g, q);
            const SlaveForwardResult fk = solveSlaveForward(g, ik.legs, state);
            const Mat4 j = slaveJacobian(g, q);
            sink = sink + fk.pose.d + slaveConditionNumber(g, j) + needleTip(q, 0.01)[0] + topJointWorld(g, q, 1)[2];
        }
        QCOMPARE(static_cast<long>(tAllocations) - before, 0L);
        QVERIFY(sink != 0);
    }

    void configRefusalsNameTheField()
    {
        auto check = [](const std::string& msg, const char* field, const char* reason) {
            QVERIFY2(msg.find(field) != std::string::npos, msg.c_str());
            QVERIFY2(msg.find(reason) != std::string::npos, msg.c_str());
        };
        check(refusal([](Json& s) { s.erase("top_radius_mm"); }), "slave.top_radius_mm", "missing");
        check(refusal([](Json& s) {
                  s.erase("base_radius_mm");
                  s["base_radius_m"] = 0.06;
              }),
              "slave.base_radius_mm", "wrong unit");
        check(refusal([](Json& s) { s["tilt_limit_deg"] = "NaN"; }), "slave.tilt_limit_deg", "finite");
        check(refusal([](Json& s) { s["leg_min_mm"] = nullptr; }), "slave.leg_min_mm", "null");
        check(refusal([](Json& s) { s["top_offset_deg"] = 30; }), "slave.top_offset_deg", "singular");
        check(refusal([](Json& s) { s["top_offset_deg"] = 30.2; }), "slave.top_offset_deg", "singular");
        check(refusal([](Json& s) { s["base_offset_deg"] = 0; }), "slave.base_offset_deg", "strictly between");
        check(refusal([](Json& s) { s["plate_distance_nominal_mm"] = 70; }), "slave.plate_distance_nominal_mm",
              "greater than plate_distance_min_mm");
        check(refusal([](Json& s) { s["plate_distance_max_mm"] = 79; }), "slave.plate_distance_max_mm",
              "greater than plate_distance_nominal_mm");
        check(refusal([](Json& s) { s["leg_max_mm"] = 39; }), "slave.leg_max_mm", "greater than leg_min_mm");
        check(refusal([](Json& s) { s["leg_max_mm"] = 80; }), "slave.leg_max_mm", "home is unreachable");
        check(refusal([](Json& s) { s["leg_min_mm"] = 90; }), "slave.leg_min_mm", "home is unreachable");
        check(refusal([](Json& s) { s["top_radius_mm"] = 5000; }), "slave.top_radius_mm", "out of range");
        check(refusal([](Json& s) { s["needle_stroke_mm"] = 0; }), "slave.needle_stroke_mm", "positive");
        QVERIFY(refusal([](Json&) {}).empty());

        // validate() alone also names the field (for geometries built in code).
        SlaveGeometry g = SlaveGeometry::defaults();
        g.topOffset = g.baseOffset;
        check(errorOf([&] { g.validate(); }), "slave.top_offset_deg", "singular");
        g = SlaveGeometry::defaults();
        g.rollLimit = std::numeric_limits<double>::quiet_NaN();
        check(errorOf([&] { g.validate("rig.slave"); }), "rig.slave.roll_limit_deg", "out of range");
    }

    void statusNames()
    {
        QCOMPARE(QString(toString(SlaveStatus::Ok)), QString("ok"));
        QCOMPARE(QString(toString(SlaveStatus::TiltLimit)), QString("tilt-limit"));
        QCOMPARE(QString(toString(SlaveStatus::RollLimit)), QString("roll-limit"));
        QCOMPARE(QString(toString(SlaveStatus::DistanceLimit)), QString("distance-limit"));
        QCOMPARE(QString(toString(SlaveStatus::LegStroke)), QString("leg-stroke"));
        QCOMPARE(QString(toString(SlaveStatus::NotConverged)), QString("not-converged"));
        QCOMPARE(QString(toString(SlaveStatus::NearSingular)), QString("near-singular"));
        QCOMPARE(QString(toString(SlaveStatus::InvalidInput)), QString("invalid-input"));
    }
};

QTEST_GUILESS_MAIN(TestSlaveKinematics)
#include "tst_slave_kinematics.moc"
