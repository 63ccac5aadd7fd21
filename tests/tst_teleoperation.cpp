// Teleoperation: relative 2:1 scaling of orientation and insertion, re-indexing after clutch,
// engage refusal when misaligned, limits clamped and flagged, rate limits, modes.
#include "core/control/teleoperation.hpp"

#include <Eigen/Geometry>
#include <QtTest>

using namespace ns;

#define QCOMPARE_E(actual, expected) QCOMPARE(QByteArray(toString(actual)), QByteArray(toString(expected)))

namespace {

constexpr double kT = 1e-3;

double angleBetween(const Mat3& a, const Mat3& b)
{
    const Mat3 r = a.transpose() * b;
    const Vec3 skew(r(2, 1) - r(1, 2), r(0, 2) - r(2, 0), r(1, 0) - r(0, 1));
    return std::atan2(0.5 * skew.norm(), 0.5 * (r.trace() - 1.0));
}

Vec3 muOf(const Mat3& r)
{
    return eulerXyzFromMatrix(r);
}
Mat3 rot(double deg, const Vec3& axis)
{
    return Eigen::AngleAxisd(deg2rad(deg), axis.normalized()).toRotationMatrix();
}

struct Rig {
    SlaveGeometry geometry = SlaveGeometry::defaults();
    Teleoperation tele;
    TeleopInput in;
    TeleopOutput out;
    explicit Rig(const TeleopConfig& c = {}, SlaveGeometry g = SlaveGeometry::defaults()) : geometry(g), tele(c, g, kT)
    {
    }
    SlavePose home() const
    {
        SlavePose p;
        p.d = geometry.plateDistanceNominal;
        return p;
    }
    void engageAtHome(TeleopMode mode = TeleopMode::Align, double depth = 0)
    {
        in.masterMu = Vec3::Zero();
        const EngageResult r = tele.engage(mode, in, home(), depth);
        QVERIFY(r.accepted);
    }
    const TeleopOutput& run(double seconds)
    {
        const int n = static_cast<int>(std::lround(seconds / kT));
        for (int i = 0; i < n; ++i)
            out = tele.update(in);
        return out;
    }
    Mat3 slaveR() const { return eulerXyz(out.slaveTarget.mu); }
};

} // namespace

class TestTeleoperation : public QObject {
    Q_OBJECT
private slots:
    void orientationIsHalvedAboutTheSameAxis()
    {
        for (const Vec3& axis : {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 1), Vec3(0.3, -0.5, 0.8)}) {
            Rig rig;
            rig.engageAtHome();
            rig.in.masterMu = muOf(rot(24, axis));
            rig.run(2.0);
            QVERIFY(!(rig.out.clamps & kClampAngularRate)); // settled
            QVERIFY2(angleBetween(rig.slaveR(), rot(12, axis)) < 1e-9,
                     qPrintable(QString::number(rad2deg(angleBetween(rig.slaveR(), rot(12, axis))))));
            // And relative to the engage pose, not to home: engage with the slave already tilted.
            Rig tilted;
            SlavePose s = tilted.home();
            s.mu = muOf(rot(8, Vec3::UnitX()));
            tilted.in.masterMu = muOf(rot(16, Vec3::UnitX())); // the master image of the slave
            QVERIFY(tilted.tele.engage(TeleopMode::Align, tilted.in, s, 0).accepted);
            tilted.in.masterMu = muOf(rot(20, axis) * rot(16, Vec3::UnitX()));
            tilted.run(2.0);
            QVERIFY(angleBetween(tilted.slaveR(), rot(10, axis) * rot(8, Vec3::UnitX())) < 1e-9);
        }
    }
    void insertionIsHalvedAndRelative()
    {
        Rig rig;
        rig.in.handlePosition = 0.030; // wherever the handle is at engage
        rig.in.masterMu = Vec3::Zero();
        QVERIFY(rig.tele.engage(TeleopMode::Insert, rig.in, rig.home(), 0.004).accepted);
        rig.run(0.1);
        QCOMPARE(rig.out.needleDepthTarget, 0.004); // no jump at engage
        rig.in.handlePosition = 0.050;              // +20 mm handle
        rig.run(2.0);
        QVERIFY(std::abs(rig.out.needleDepthTarget - 0.014) < 1e-12); // +10 mm needle
        // Orientation is locked in Insert, whatever the master does.
        rig.in.masterMu = muOf(rot(10, Vec3::UnitY()));
        rig.run(0.5);
        QVERIFY(angleBetween(rig.slaveR(), Mat3::Identity()) < 1e-12);
    }
    void clutchReindexesWithoutAJump()
    {
        Rig rig;
        rig.engageAtHome();
        rig.in.masterMu = muOf(rot(20, Vec3::UnitX()));
        rig.run(1.0);
        QVERIFY(angleBetween(rig.slaveR(), rot(10, Vec3::UnitX())) < 1e-9);
        rig.in.clutch = true;
        rig.run(0.01);
        QCOMPARE_E(rig.out.mode, TeleopMode::Clutch);
        rig.in.masterMu = Vec3::Zero(); // the operator recentres the master; the slave holds
        rig.run(0.5);
        QVERIFY(angleBetween(rig.slaveR(), rot(10, Vec3::UnitX())) < 1e-9);
        rig.in.clutch = false;
        rig.out = rig.tele.update(rig.in);
        QCOMPARE_E(rig.out.mode, TeleopMode::Align);
        QVERIFY(angleBetween(rig.slaveR(), rot(10, Vec3::UnitX())) < 1e-9); // no jump at release
        rig.in.masterMu = muOf(rot(10, Vec3::UnitX()));
        rig.run(1.0);
        QVERIFY(angleBetween(rig.slaveR(), rot(15, Vec3::UnitX())) < 1e-9); // 10 + 10/2
        // Handle: clutch also re-indexes the insertion.
        QVERIFY(rig.tele.setMode(TeleopMode::Insert, rig.in));
        rig.in.handlePosition = 0.040;
        rig.run(3.0);
        const double depth = rig.out.needleDepthTarget;
        QVERIFY(std::abs(depth - 0.020) < 1e-12);
        rig.in.clutch = true;
        rig.in.handlePosition = 0.0;
        rig.run(0.5);
        QCOMPARE(rig.out.needleDepthTarget, depth);
        rig.in.clutch = false; // released with the handle recentred at 0
        rig.run(0.1);
        QCOMPARE(rig.out.needleDepthTarget, depth);
        rig.in.handlePosition = 0.010;
        rig.run(1.0);
        QVERIFY(std::abs(rig.out.needleDepthTarget - (depth + 0.005)) < 1e-12);
    }
    void engageRefusedWhenMisalignedAndReportsTheError()
    {
        Rig rig;
        SlavePose s = rig.home();
        s.mu = muOf(rot(10, Vec3::UnitY()));
        rig.in.masterMu = Vec3::Zero();
        EngageResult r = rig.tele.engage(TeleopMode::Align, rig.in, s, 0);
        QVERIFY(!r.accepted);
        QCOMPARE_E(r.refusal, EngageRefusal::Misaligned);
        QVERIFY(std::abs(rad2deg(r.alignmentError) - 20.0) < 1e-9); // the master must go to 20 deg
        QCOMPARE_E(rig.tele.mode(), TeleopMode::Disengaged);
        rig.in.masterMu = muOf(rot(16, Vec3::UnitY())); // 4 deg short: within 5
        r = rig.tele.engage(TeleopMode::Align, rig.in, s, 0);
        QVERIFY(r.accepted);
        QVERIFY(std::abs(rad2deg(r.alignmentError) - 4.0) < 1e-9);
        // Steer/Clutch are not engage modes; an invalid master refuses.
        Rig other;
        other.in.masterValid = false;
        QCOMPARE_E(other.tele.engage(TeleopMode::Align, other.in, other.home(), 0).refusal,
                   EngageRefusal::MasterInvalid);
        other.in.masterValid = true;
        QCOMPARE_E(other.tele.engage(TeleopMode::Steer, other.in, other.home(), 0).refusal, EngageRefusal::BadMode);
    }
    void workspaceLimitsAreClampedAndFlagged()
    {
        Rig rig;
        rig.engageAtHome();
        rig.in.masterMu = muOf(rot(60, Vec3(1, 1, 0))); // slave would tilt 30 deg
        rig.run(3.0);
        QVERIFY(rig.out.clamps & kClampTilt);
        QVERIFY(std::abs(rad2deg(tiltOf(rig.out.slaveTarget.mu)) - 25.0) < 1e-6);
        QVERIFY(std::abs(rad2deg(rig.out.tiltExcess) - 5.0) < 1e-6);
        // The restore axis turns the needle back toward z.
        const Vec3 a = rig.slaveR().col(2);
        const Vec3 back = Eigen::AngleAxisd(0.01, rig.out.tiltRestoreAxis) * a;
        QVERIFY(back.z() > a.z());
        QCOMPARE_E(rig.out.ikStatus, SlaveStatus::Ok);

        Rig roll;
        roll.engageAtHome();
        roll.in.masterMu = Vec3(0, 0, deg2rad(70)); // slave roll 35 deg
        roll.run(3.0);
        QVERIFY(roll.out.clamps & kClampRoll);
        QVERIFY(std::abs(rad2deg(roll.out.slaveTarget.mu[2]) - 30.0) < 1e-6);
        QVERIFY(std::abs(rad2deg(roll.out.rollExcess) - 5.0) < 1e-6);

        Rig stroke;
        stroke.in.masterMu = Vec3::Zero();
        QVERIFY(stroke.tele.engage(TeleopMode::Insert, stroke.in, stroke.home(), 0.070).accepted);
        stroke.in.handlePosition = 0.100; // +50 mm needle
        stroke.run(3.0);
        QVERIFY(stroke.out.clamps & kClampStroke);
        QCOMPARE(stroke.out.needleDepthTarget, 0.080);
        stroke.in.handlePosition = -0.300;
        stroke.run(10.0);
        QCOMPARE(stroke.out.needleDepthTarget, 0.0);
        QVERIFY(stroke.out.clamps & kClampStroke);

        // Inside the workspace nothing is flagged.
        Rig inside;
        inside.engageAtHome();
        inside.in.masterMu = muOf(rot(30, Vec3(1, -1, 0)));
        inside.run(2.0);
        QCOMPARE(inside.out.clamps, std::uint16_t{0});
        QCOMPARE(int(inside.out.legLimitMask), 0);
        QCOMPARE(inside.out.tiltExcess, 0.0);
    }
    void legStrokeFromTheSlaveIkHoldsBack()
    {
        SlaveGeometry g = SlaveGeometry::defaults();
        g.legMax = 0.090; // shorter legs than the default: the tilt cone is no longer all reachable
        Rig rig({}, g);
        rig.engageAtHome();
        rig.in.masterMu = muOf(rot(48, Vec3::UnitX()));
        rig.run(3.0);
        QVERIFY(rig.out.clamps & kClampLegStroke);
        QCOMPARE_E(rig.out.ikStatus, SlaveStatus::LegStroke);
        QVERIFY(rig.out.failedLeg >= 0);
        // Which legs: the ones held at their stroke limit, not all four.
        const std::uint8_t mask = rig.out.legLimitMask;
        QVERIFY2(mask != 0 && mask != 0x0f, qPrintable(QString::number(mask)));
        QVERIFY(mask & (1u << rig.out.failedLeg));
        for (int i = 0; i < 4; ++i) {
            const double leg = rig.out.legTargets[i];
            const bool atLimit = leg > g.legMax - 0.0005 || leg < g.legMin + 0.0005;
            if (mask & (1u << i)) QVERIFY2(atLimit, qPrintable(QStringLiteral("leg %1 %2 m").arg(i).arg(leg)));
        }
        for (int i = 0; i < 4; ++i)
            QVERIFY(rig.out.legTargets[i] <= g.legMax && rig.out.legTargets[i] >= g.legMin);
        const double reached = rad2deg(tiltOf(rig.out.slaveTarget.mu));
        QVERIFY2(reached > 5 && reached < 24, qPrintable(QString::number(reached))); // held at the boundary
        const SlaveInverseResult ik = solveSlaveInverse(g, rig.out.slaveTarget);
        QCOMPARE_E(ik.status, SlaveStatus::Ok);
        QVERIFY(ik.legs.maxCoeff() > g.legMax - 0.0005); // as far as the legs allow
    }
    void rateLimitsPerMode()
    {
        TeleopConfig c;
        Rig rig(c);
        rig.engageAtHome();
        rig.in.masterMu = muOf(rot(30, Vec3::UnitY()));
        Mat3 last = Mat3::Identity();
        bool limited = false;
        for (int i = 0; i < 200; ++i) {
            rig.out = rig.tele.update(rig.in);
            QVERIFY(angleBetween(last, rig.slaveR()) <= c.alignAngularRate * kT * (1 + 1e-7));
            limited |= (rig.out.clamps & kClampAngularRate) != 0;
            last = rig.slaveR();
        }
        QVERIFY(limited);
        // Steer: tighter.
        QVERIFY(rig.tele.setMode(TeleopMode::Steer, rig.in));
        rig.in.masterMu = muOf(rot(30, Vec3::UnitY()) * rot(20, Vec3::UnitX()));
        for (int i = 0; i < 200; ++i) {
            rig.out = rig.tele.update(rig.in);
            QVERIFY(angleBetween(last, rig.slaveR()) <= c.steerAngularRate * kT * (1 + 1e-7));
            last = rig.slaveR();
        }
        QVERIFY(rig.out.clamps & kClampAngularRate);
        // Insertion rate.
        QVERIFY(rig.tele.setMode(TeleopMode::Insert, rig.in));
        rig.in.handlePosition += 0.040;
        double depth = rig.out.needleDepthTarget;
        for (int i = 0; i < 100; ++i) {
            rig.out = rig.tele.update(rig.in);
            QVERIFY(rig.out.needleDepthTarget - depth <= c.insertionRate * kT * (1 + 1e-7));
            QVERIFY(rig.out.clamps & kClampInsertionRate);
            depth = rig.out.needleDepthTarget;
        }
    }
    void modeSwitchesDoNotJumpAndRetractWithdraws()
    {
        Rig rig;
        rig.engageAtHome(TeleopMode::Insert, 0.0);
        rig.in.handlePosition = 0.040;
        rig.run(3.0);
        QVERIFY(std::abs(rig.out.needleDepthTarget - 0.020) < 1e-12);
        // The master drifted while held (Insert): entering Steer re-indexes, so no jump.
        rig.in.masterMu = muOf(rot(3, Vec3::UnitX()));
        rig.run(0.2);
        QVERIFY(rig.tele.setMode(TeleopMode::Steer, rig.in));
        rig.out = rig.tele.update(rig.in);
        QVERIFY(angleBetween(rig.slaveR(), Mat3::Identity()) < 1e-12);
        QCOMPARE(rig.out.needleDepthTarget, 0.020); // Steer holds depth
        rig.in.handlePosition = 0.0;
        rig.run(0.3);
        QCOMPARE(rig.out.needleDepthTarget, 0.020);
        QVERIFY(rig.tele.setMode(TeleopMode::Retract, rig.in));
        double last = rig.out.needleDepthTarget;
        for (int i = 0; i < 5000; ++i) {
            rig.out = rig.tele.update(rig.in);
            QVERIFY(rig.out.needleDepthTarget <= last);
            QVERIFY(last - rig.out.needleDepthTarget <= 0.005 * kT + 1e-15);
            last = rig.out.needleDepthTarget;
        }
        QCOMPARE(rig.out.needleDepthTarget, 0.0); // 20 mm at 5 mm/s: out after 4 s
        // An invalid master pose holds the slave and says so.
        rig.tele.setMode(TeleopMode::Align, rig.in);
        const SlavePose before = rig.out.slaveTarget;
        rig.in.masterValid = false;
        rig.in.masterMu = Vec3(std::nan(""), 0, 0);
        rig.run(0.1);
        QVERIFY(rig.out.clamps & kClampMasterInvalid);
        QVERIFY((rig.out.slaveTarget.mu - before.mu).norm() < 1e-15);
        QVERIFY(rig.out.legTargets.allFinite());
    }
};

QTEST_GUILESS_MAIN(TestTeleoperation)
#include "tst_teleoperation.moc"
