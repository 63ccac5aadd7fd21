// The console's demo scenario and the master view's joint axes (no display needed): the script
// runs the procedure, the kinematics agree, the tissue model's punctures become events.
#include "core/kinematics/master_kinematics.hpp"
#include "core/kinematics/slave_kinematics.hpp"
#include "ui/demo_scenario.hpp"
#include "ui/master_scene.hpp"

#include <QtTest>

using namespace ns;
using namespace ns::ui;

class TestUiDemo : public QObject {
    Q_OBJECT
private slots:
    void chainAxesCloseEveryLoop()
    {
        // With phi from the inverse kinematics, S2 (from phi) and S3 (from the pose) must be
        // alpha23 apart and S1, S2 alpha12 apart: the drawn links then meet at their joints.
        const MasterGeometry g = MasterGeometry::defaults();
        for (const Vec3& mu : {Vec3(0, 0, 0), Vec3(deg2rad(20), deg2rad(-15), deg2rad(30)),
                               Vec3(deg2rad(-30), deg2rad(25), deg2rad(-50))}) {
            const MasterInverseResult ik = solveMasterInverse(g, mu);
            QCOMPARE(ik.status, MasterIkStatus::Ok);
            for (int m = 0; m < 4; ++m) {
                const auto& c = g.chains[m];
                const MasterChainAxes a = masterChainAxes(c, eulerXyz(mu), ik.phi[m]);
                QVERIFY(std::abs(a.s1.dot(a.s2) - std::cos(c.alpha12)) < 1e-9);
                QVERIFY2(std::abs(a.s2.dot(a.s3) - std::cos(c.alpha23)) < 1e-9, qPrintable(QString::number(m)));
                QVERIFY(std::abs(a.s3.dot(a.s4) - std::cos(c.alpha34)) < 1e-9);
                // the configured assembly branch: sign(det[S1, S2, S3]) = elbow
                Mat3 s;
                s << a.s1, a.s2, a.s3;
                QCOMPARE(s.determinant() > 0 ? 1 : -1, c.elbow);
            }
        }
        // At home the encoder angles of KINEMATICS.md.
        const MasterInverseResult home = solveMasterInverse(g, Vec3::Zero());
        QVERIFY(std::abs(rad2deg(home.phi[0]) - 10.04) < 0.01);
        QVERIFY(std::abs(rad2deg(home.phi[1]) - 169.96) < 0.01);
    }

    void scriptFollowsTheProcedure()
    {
        using S = DemoScenario;
        QCOMPARE(S::scriptAt(1.0).step, ProcedureStep::SetTargetAndEntry);
        QCOMPARE(S::scriptAt(4.0).step, ProcedureStep::Align);
        QCOMPARE(S::scriptAt(10.0).step, ProcedureStep::Insert);
        QCOMPARE(S::scriptAt(15.0).step, ProcedureStep::Check);
        QCOMPARE(S::scriptAt(18.0).step, ProcedureStep::Steer);
        QCOMPARE(S::scriptAt(30.0).step, ProcedureStep::Retract);
        QCOMPARE(S::scriptAt(35.0).step, ProcedureStep::Done);
        // steering pivots about the entry point: depth held, orientation changes
        QCOMPARE(S::scriptAt(17.0).depth, S::scriptAt(19.5).depth);
        QVERIFY((S::scriptAt(17.0).mu - S::scriptAt(19.5).mu).norm() > deg2rad(0.5));
        QCOMPARE(S::scriptAt(28.0).depth, 0.040);
    }

    void demoRunsAtOneKilohertzWithPunctures()
    {
        const SlaveGeometry slave = SlaveGeometry::defaults();
        DemoScenario demo(MasterGeometry::defaults(), slave, sim::PhantomParams::defaults());
        std::vector<ControlSample> samples;
        std::vector<SessionEvent> events;
        demo.advanceTo(28.0, &samples, &events);
        QCOMPARE(samples.size(), std::size_t(28000));
        QCOMPARE(samples.back().time, 28.0);
        std::vector<std::string> punctures;
        for (const auto& e : events) {
            if (e.kind == SessionEventKind::Puncture) punctures.push_back(e.reason);
        }
        QCOMPARE(punctures.size(), std::size_t(2));
        QCOMPARE(punctures[0], std::string("skin punctured"));
        QCOMPARE(punctures[1], std::string("almond punctured"));

        // The tip reached the target centre along the planned (home) axis.
        const ConsoleViewState& st = demo.state();
        const Vec3 tip = needleTip(SlavePose{st.slave.mu, st.slave.plateDistance}, st.slave.needleDepth);
        QVERIFY((tip - Vec3(0, 0, -0.040)).norm() < 1e-6);
        QCOMPARE(st.procedure.current, ProcedureStep::Check);
        QCOMPARE(st.procedure.insertionPass, 2);
        QVERIFY(!st.procedure.measurement.empty());

        // Each sample's legs are the slave's inverse kinematics of its pose; the master is 2:1.
        for (std::size_t i = 0; i < samples.size(); i += 997) {
            const ControlSample& c = samples[i];
            const SlavePose pose{Vec3(c.slaveMu[0], c.slaveMu[1], c.slaveMu[2]), c.slavePlateDistance};
            const SlaveInverseResult ik = solveSlaveInverse(slave, pose);
            for (int k = 0; k < 4; ++k)
                QVERIFY(std::abs(ik.legs[k] - c.legLength[k]) < 1e-12);
            QVERIFY(ik.status == SlaveStatus::Ok);
            const Vec3 tipSample(c.tipPosition[0], c.tipPosition[1], c.tipPosition[2]);
            QVERIFY((tipSample - needleTip(pose, c.needleDepth)).norm() < 1e-12);
        }
        // the force before the skin ruptures is above what follows it (TISSUE_MODEL.md)
        double peakBefore = 0, afterMax = 0;
        bool ruptured = false;
        for (const auto& c : samples) {
            if (c.needleDepth > 0 && c.needleDepth < 0.012) {
                if (!ruptured && c.forceFiltered > peakBefore) peakBefore = c.forceFiltered;
                if (peakBefore > 1.0 && c.forceFiltered < 0.6 * peakBefore) ruptured = true;
                if (ruptured) afterMax = std::max(afterMax, c.forceFiltered);
            }
        }
        QVERIFY2(ruptured && peakBefore > 1.2 && afterMax < peakBefore,
                 qPrintable(QStringLiteral("%1 %2").arg(peakBefore).arg(afterMax)));
    }

    void demoRepeatsAndResetsTheTrajectory()
    {
        DemoScenario demo(MasterGeometry::defaults(), SlaveGeometry::defaults(), sim::PhantomParams::defaults());
        demo.advanceTo(10.0);
        const std::uint32_t first = demo.state().slave.trajectoryEpoch;
        demo.advanceTo(DemoScenario::kCycle + 1.0);
        QCOMPARE(demo.state().slave.trajectoryEpoch, first + 1);
        QCOMPARE(demo.state().procedure.current, ProcedureStep::SetTargetAndEntry);
        QCOMPARE(demo.state().slave.needleDepth, 0.0);
    }
};

QTEST_GUILESS_MAIN(TestUiDemo)
#include "tst_ui_demo.moc"
