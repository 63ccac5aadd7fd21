// The master's haptics: the joint-space hold pushes back against a displacement, the virtual wall
// at the slave's workspace limit pushes the master in the direction that brings the slave back
// inside, the torque is distributed over the four redundant joints (J^T tau = platform torque),
// saturation keeps the direction.
#include "core/control/master_haptics.hpp"
#include "core/control/teleoperation.hpp"

#include <Eigen/Geometry>
#include <QtTest>

using namespace ns;

namespace {

constexpr double kT = 1e-3;

Vec4 ik(const MasterGeometry& g, const Vec3& mu)
{
    const MasterInverseResult r = solveMasterInverse(g, mu);
    return r.phi;
}

Vec3 muOf(const Mat3& r)
{
    return eulerXyzFromMatrix(r);
}

} // namespace

class TestMasterHaptics : public QObject {
    Q_OBJECT
private slots:
    void holdTorqueOpposesTheDisplacement()
    {
        const MasterGeometry g = MasterGeometry::defaults();
        MasterHapticsConfig c;
        for (const Vec3& dir : {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1), Vec3(0.5, -0.3, 0.8)}) {
            MasterHaptics h(c, g, kT);
            const Vec3 mu0(deg2rad(10), deg2rad(-5), deg2rad(20));
            const Vec4 phi0 = ik(g, mu0);
            MasterHapticsInput in;
            in.mode = HapticsMode::Hold;
            in.phi = phi0;
            in.mu = mu0;
            QCOMPARE(h.update(in).torque.norm(), 0.0); // captures the hold: no torque at the hold pose
            QVERIFY(h.holding());
            // The operator rotates the platform by 1 deg about dir: consistent joint angles.
            const Mat3 r1 = Eigen::AngleAxisd(deg2rad(1), dir.normalized()) * eulerXyz(mu0);
            in.mu = muOf(r1);
            in.phi = ik(g, in.mu);
            MasterHaptics fresh(c, g, kT); // no velocity history: the pure spring
            fresh.captureHold(phi0);
            const MasterHapticsOutput o = fresh.update(in);
            for (int i = 0; i < 4; ++i)
                QVERIFY(std::abs(o.torque[i] - c.holdStiffness * wrapAngle(phi0[i] - in.phi[i])) < 1e-12);
            // In task space the platform feels a torque against the rotation.
            Mat43 j;
            QVERIFY(masterJacobian(g, in.mu, in.phi, j));
            const Vec3 platform = j.transpose() * o.torque;
            QVERIFY2(platform.dot(dir.normalized()) < 0,
                     qPrintable(QString("platform torque along the displacement: %1").arg(platform.dot(dir))));
            // To first order it is the joint stiffness seen through the Jacobian: -Kp J^T J dtheta
            // (positive definite: always against the displacement, not always exactly along it).
            const Vec3 dtheta = deg2rad(1) * dir.normalized();
            const Vec3 expected = -c.holdStiffness * (j.transpose() * j) * dtheta;
            QVERIFY2((platform - expected).norm() < 0.03 * expected.norm(),
                     qPrintable(QString("%1 vs %2").arg(platform.norm()).arg(expected.norm())));
        }
    }
    void holdDampingOpposesMotionAndSaturationKeepsDirection()
    {
        const MasterGeometry g = MasterGeometry::defaults();
        MasterHapticsConfig c;
        c.holdStiffness = 0; // damping only
        MasterHapticsInput in;
        in.mode = HapticsMode::Hold;
        MasterHaptics moving(c, g, kT);
        MasterHapticsOutput o;
        for (int k = 0; k <= 200; ++k) {
            in.mu = Vec3(deg2rad(20) * k * kT, 0, 0);
            in.phi = ik(g, in.mu);
            o = moving.update(in);
        }
        Mat43 j;
        QVERIFY(masterJacobian(g, in.mu, in.phi, j));
        QVERIFY((j.transpose() * o.torque).x() < 0); // resists the rotation about x

        MasterHapticsConfig s;
        s.maxJointTorque = 0.2;
        MasterHaptics sat(s, g, kT);
        sat.captureHold(ik(g, Vec3::Zero()));
        in.mu = Vec3(deg2rad(15), deg2rad(10), 0);
        in.phi = ik(g, in.mu);
        const MasterHapticsOutput big = sat.update(in);
        QVERIFY(big.saturated);
        QVERIFY(std::abs(big.torque.cwiseAbs().maxCoeff() - 0.2) < 1e-12);
        Vec4 unsat;
        const Vec4 hold = ik(g, Vec3::Zero());
        for (int i = 0; i < 4; ++i)
            unsat[i] = s.holdStiffness * wrapAngle(hold[i] - in.phi[i]);
        QVERIFY(std::abs(big.torque.normalized().dot(unsat.normalized()) - 1.0) < 1e-12); // same direction
    }
    void wallPushesTheMasterBackTowardTheSlavesWorkspace()
    {
        const MasterGeometry mg = MasterGeometry::defaults();
        SlaveGeometry sg = SlaveGeometry::defaults();
        sg.tiltLimit = deg2rad(15); // a tighter cone so that the wall lies well inside the master's workspace
        for (const Vec3& dir : {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, -1, 0)}) {
            Teleoperation tele(TeleopConfig{}, sg, kT);
            TeleopInput in;
            SlavePose home;
            home.d = sg.plateDistanceNominal;
            QVERIFY(tele.engage(TeleopMode::Align, in, home, 0).accepted);
            in.masterMu = muOf(Eigen::AngleAxisd(deg2rad(40), dir.normalized()).toRotationMatrix()); // slave 20 > 15
            TeleopOutput out;
            for (int k = 0; k < 2000; ++k)
                out = tele.update(in);
            QVERIFY(out.clamps & kClampTilt);
            QVERIFY(std::abs(rad2deg(out.tiltExcess) - 5.0) < 1e-6);

            MasterHaptics h(MasterHapticsConfig{}, mg, kT);
            MasterHapticsInput hi;
            hi.mode = HapticsMode::Wall;
            hi.mu = in.masterMu;
            hi.phi = ik(mg, hi.mu);
            hi.tiltExcess = out.tiltExcess;
            hi.tiltRestoreAxis = out.tiltRestoreAxis;
            hi.rollAxis = out.rollAxis;
            hi.orientationScale = 2.0;
            const MasterHapticsOutput o = h.update(hi);
            QVERIFY(o.wallActive && o.jacobianOk);
            // Magnitude: K_w * (2 * 5 deg) along the restore axis; distributed exactly (J^T tau).
            const double expected = MasterHapticsConfig{}.wallStiffness * 2 * deg2rad(5);
            QVERIFY(std::abs(o.platformTorque.norm() - expected) < 1e-9);
            Mat43 j;
            QVERIFY(masterJacobian(mg, hi.mu, hi.phi, j));
            QVERIFY((j.transpose() * o.torque - o.platformTorque).norm() < 1e-9);
            // Direction: turning the master a little along the torque reduces the slave's excess.
            const Vec3 n = o.platformTorque.normalized();
            TeleopInput pushed = in;
            pushed.masterMu = muOf(Eigen::AngleAxisd(deg2rad(0.5), n) * eulerXyz(in.masterMu));
            Teleoperation probe(TeleopConfig{}, sg, kT);
            TeleopInput at0;
            QVERIFY(probe.engage(TeleopMode::Align, at0, home, 0).accepted);
            TeleopOutput before, after;
            for (int k = 0; k < 2000; ++k)
                before = probe.update(in);
            for (int k = 0; k < 200; ++k)
                after = probe.update(pushed);
            QVERIFY2(
                after.tiltExcess < before.tiltExcess - deg2rad(0.2),
                qPrintable(QString("%1 -> %2 deg").arg(rad2deg(before.tiltExcess)).arg(rad2deg(after.tiltExcess))));
            // Inside the cone there is no wall.
            hi.tiltExcess = 0;
            QCOMPARE(h.update(hi).torque.norm(), 0.0);
        }
    }
    void rollWallRestoresRoll()
    {
        const MasterGeometry mg = MasterGeometry::defaults();
        const SlaveGeometry sg = SlaveGeometry::defaults();
        Teleoperation tele(TeleopConfig{}, sg, kT);
        TeleopInput in;
        SlavePose home;
        home.d = sg.plateDistanceNominal;
        QVERIFY(tele.engage(TeleopMode::Align, in, home, 0).accepted);
        in.masterMu = Vec3(0, 0, deg2rad(66)); // slave roll 33 > 30
        TeleopOutput out;
        for (int k = 0; k < 3000; ++k)
            out = tele.update(in);
        QVERIFY(out.clamps & kClampRoll);
        MasterHaptics h(MasterHapticsConfig{}, mg, kT);
        MasterHapticsInput hi;
        hi.mode = HapticsMode::Wall;
        hi.mu = in.masterMu;
        hi.phi = ik(mg, hi.mu);
        hi.rollExcess = out.rollExcess;
        hi.rollAxis = out.rollAxis;
        const MasterHapticsOutput o = h.update(hi);
        QVERIFY(o.wallActive);
        QVERIFY(o.platformTorque.dot(out.rollAxis) < 0); // back toward smaller roll
        QVERIFY(std::abs(o.platformTorque.norm() - MasterHapticsConfig{}.wallStiffness * 2 * deg2rad(3)) < 1e-6);
    }
    void freeModeAndBadInputGiveNoTorque()
    {
        const MasterGeometry g = MasterGeometry::defaults();
        MasterHaptics h(MasterHapticsConfig{}, g, kT);
        MasterHapticsInput in;
        in.phi = ik(g, Vec3(0.1, 0.1, 0.1));
        in.mode = HapticsMode::Free;
        QCOMPARE(h.update(in).torque.norm(), 0.0);
        QVERIFY(!h.holding());
        in.mode = HapticsMode::Hold;
        in.phi[2] = std::nan("");
        QCOMPARE(h.update(in).torque.norm(), 0.0);
    }
};

QTEST_GUILESS_MAIN(TestMasterHaptics)
#include "tst_master_haptics.moc"
