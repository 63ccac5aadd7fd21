// The frozen-encoder check (issue 14.13) through the real master kinematics: a reading stuck
// bit-for-bit while the hand moves the master is found after a small motion (far below what the
// redundant chain's residual needs), and healthy quantised encoders - at rest, moving slowly
// (readings constant for hundreds of cycles), or with a static calibration error - never trip it.
#include "core/kinematics/master_kinematics.hpp"
#include "core/safety/encoder_probe.hpp"
#include "core/safety/frozen_encoder.hpp"

#include <QtTest>
#include <algorithm>
#include <cmath>

using namespace ns;

namespace {

constexpr double kCountsPerRad = 131072 / (2 * 3.14159265358979323846);

double quantise(double phi)
{
    return std::round(phi * kCountsPerRad) / kCountsPerRad;
}

struct Run {
    int detectedAtCycle = -1;
    int chain = -1;
    double motionDeg = 0;   ///< how far the pose had moved at detection (deg)
    double residualDeg = 0; ///< the redundant chain's RMS residual then (deg)
    double jointDeg = 0;    ///< how far the stuck joint really had turned then (or in the whole run)
};

/// Moves the master from `start` along `direction` at `degPerCycle`, the encoder of `stuck` frozen
/// (-1: none) from cycle 0, `offset` added to chain 0's reading (a static calibration error).
Run move(const Vec3& start, const Vec3& direction, double degPerCycle, int cycles, int stuck, double offsetDeg = 0)
{
    const MasterGeometry g = MasterGeometry::defaults();
    const MasterConstants k = MasterConstants::from(g);
    FrozenEncoderCheck check;
    MasterFkState fkState;
    std::array<double, 4> frozen{};
    Run r;
    for (int i = 0; i < cycles; ++i) {
        const Vec3 mu = start + direction.normalized() * deg2rad(degPerCycle * i);
        const Vec4 truePhi = solveMasterInverse(k, mu).phi;
        std::array<double, 4> raw{};
        for (int m = 0; m < 4; ++m)
            raw[static_cast<std::size_t>(m)] = quantise(truePhi[m] + (m == 0 ? deg2rad(offsetDeg) : 0.0));
        if (i == 0) frozen = raw;
        if (stuck >= 0)
            r.jointDeg = std::max(r.jointDeg, rad2deg(std::abs(raw[static_cast<std::size_t>(stuck)] -
                                                               frozen[static_cast<std::size_t>(stuck)])));
        if (stuck >= 0) raw[static_cast<std::size_t>(stuck)] = frozen[static_cast<std::size_t>(stuck)];
        const Vec4 phi(raw[0], raw[1], raw[2], raw[3]);
        const MasterForwardResult fk = solveMasterForward(g, phi, fkState);
        if (fk.status != MasterFkStatus::Converged) {
            check.reset();
            continue;
        }
        const MasterInverseResult ik = solveMasterInverse(k, fk.mu);
        const FrozenEncoderResult f = check.update(raw, phi, ik.phi);
        if (f.chain >= 0) {
            r.detectedAtCycle = i;
            r.chain = f.chain;
            r.motionDeg = degPerCycle * i;
            r.residualDeg = rad2deg(fk.residual);
            return r;
        }
    }
    return r;
}

} // namespace

class TestFrozenEncoder : public QObject {
    Q_OBJECT
private slots:
    void stuckAtRestIsFoundOnTheFirstSmallMotion_data()
    {
        QTest::addColumn<int>("chain");
        QTest::addColumn<double>("tiltDeg");
        QTest::addColumn<QString>("axis");
        for (int c = 0; c < 4; ++c)
            for (double tilt : {0.0, 20.0})
                for (const char* axis : {"x", "y", "z"})
                    QTest::addRow("chain %d tilt %g about %s", c + 1, tilt, axis) << c << tilt << QString(axis);
    }
    void stuckAtRestIsFoundOnTheFirstSmallMotion()
    {
        QFETCH(int, chain);
        QFETCH(double, tiltDeg);
        QFETCH(QString, axis);
        const Vec3 dir = axis == "x" ? Vec3::UnitX() : axis == "y" ? Vec3::UnitY() : Vec3::UnitZ();
        // The hand moves at 10 deg/s (0.01 deg per 1 kHz cycle) from rest, the encoder stuck before.
        const Run r = move(Vec3(deg2rad(tiltDeg), 0, 0), dir, 0.01, 2000, chain);
        // Some directions barely turn a given joint (the pose moves along that joint's level set):
        // there a frozen reading is still the truth. What counts is the stuck joint's own motion.
        if (r.detectedAtCycle < 0) {
            QVERIFY2(r.jointDeg < 1.5, qPrintable(QString("never detected; the joint turned %1 deg").arg(r.jointDeg)));
            qInfo("chain %d tilt %g about %s: the joint turned only %.3f deg in 20 deg of motion", chain + 1, tiltDeg,
                  qPrintable(axis), r.jointDeg);
            return;
        }
        QCOMPARE(r.chain, chain);
        // Found once the joint itself turned about a degree at most (measured: 0.29-1.07 deg; the
        // four-chain FK absorbs part of the error); the residual is then still below 0.5 deg.
        QVERIFY2(r.jointDeg <= 1.5, qPrintable(QString("after the joint turned %1 deg").arg(r.jointDeg)));
        QVERIFY2(r.residualDeg < 0.5, qPrintable(QString("residual %1 deg").arg(r.residualDeg)));
        qInfo("chain %d tilt %g about %s: found after %.2f deg of pose motion (%d ms at 10 deg/s), the joint turned "
              "%.3f deg, residual %.3f deg",
              chain + 1, tiltDeg, qPrintable(axis), r.motionDeg, r.detectedAtCycle, r.jointDeg, r.residualDeg);
    }
    void healthyEncodersNeverTripIt_data()
    {
        QTest::addColumn<double>("degPerCycle");
        QTest::addColumn<double>("offsetDeg");
        QTest::newRow("at rest") << 0.0 << 0.0;
        QTest::newRow("slow: a count every ~30 cycles") << 0.0001 << 0.0;
        QTest::newRow("fast") << 0.02 << 0.0;
        QTest::newRow("calibration error 0.5 deg, slow") << 0.0001 << 0.5;
        QTest::newRow("calibration error 0.5 deg, fast") << 0.02 << 0.5;
    }
    void healthyEncodersNeverTripIt()
    {
        QFETCH(double, degPerCycle);
        QFETCH(double, offsetDeg);
        for (const Vec3& dir : {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1), Vec3(1, 1, 0.5)}) {
            const Run r = move(Vec3(deg2rad(10), 0, 0), dir, degPerCycle, 3000, -1, offsetDeg);
            QVERIFY2(
                r.detectedAtCycle < 0,
                qPrintable(QString("false positive on chain %1 at cycle %2").arg(r.chain + 1).arg(r.detectedAtCycle)));
        }
    }
    // The engage probe (encoder_probe.hpp) on synthetic readings, 1 kHz, the default doublet.
    void engageProbeDrivesEachChainInTurnWithADoublet()
    {
        EncoderProbe probe(EncoderProbeConfig{}, 1e-3);
        probe.start();
        std::array<double, 4> torque{};
        std::array<double, 4> raw{};
        for (int chain = 0; chain < 4; ++chain)
            for (int i = 0; i < 30; ++i) {
                QVERIFY(probe.active());
                for (auto& r : raw)
                    r += 1e-4; // everything moves: healthy
                QCOMPARE(probe.update(raw, torque).chain, -1);
                const double expected = i < 10 ? 0.05 : i < 20 ? -0.05 : 0.0;
                for (int m = 0; m < 4; ++m)
                    QCOMPARE(torque[static_cast<std::size_t>(m)], m == chain ? expected : 0.0);
            }
        QVERIFY(!probe.active());
        QCOMPARE(probe.completed(), 1u);
        QCOMPARE(probe.inconclusive(), 0u);
        QCOMPARE(probe.update(raw, torque).chain, -1);
        QCOMPARE(torque, (std::array<double, 4>{}));
    }

    void engageProbeNamesTheChainThatStoodStillWhileTheOthersMoved()
    {
        for (int stuck = 0; stuck < 4; ++stuck) {
            EncoderProbe probe(EncoderProbeConfig{}, 1e-3);
            probe.start();
            std::array<double, 4> torque{}, raw{};
            int foundAt = -1;
            EncoderProbeResult found;
            for (int i = 0; i < 120 && probe.active(); ++i) {
                for (int m = 0; m < 4; ++m)
                    if (m != stuck) raw[static_cast<std::size_t>(m)] += 2e-5; // 0.07 deg in a window
                const EncoderProbeResult r = probe.update(raw, torque);
                if (r.chain >= 0 && foundAt < 0) {
                    foundAt = i;
                    found = r;
                }
            }
            QCOMPARE(found.chain, stuck);
            QCOMPARE(foundAt, 30 * stuck + 29); // at the end of its own window
            QVERIFY(std::abs(found.othersMotion - 29 * 2e-5) < 1e-9);
        }
    }

    void engageProbeWithNothingMovingIsInconclusiveNotAFault()
    {
        // A hand that clamps the handle (or a blocked mechanism): no chain moves, nothing is told.
        EncoderProbe probe(EncoderProbeConfig{}, 1e-3);
        probe.start();
        std::array<double, 4> torque{}, raw{0.1, 0.2, 0.3, 0.4};
        for (int i = 0; i < 120; ++i)
            QCOMPARE(probe.update(raw, torque).chain, -1);
        QCOMPARE(probe.inconclusive(), 4u);
        // Motion below minMotion (0.01 deg) in the other chains is no proof either.
        probe.start();
        for (int i = 0; i < 120; ++i) {
            raw[1] += 1e-6; // 0.0017 deg over a window
            QCOMPARE(probe.update(raw, torque).chain, -1);
        }
        QCOMPARE(probe.inconclusive(), 8u);
    }

    void engageProbeOffWithZeroTorque()
    {
        EncoderProbeConfig c;
        c.torque = 0;
        EncoderProbe probe(c, 1e-3);
        probe.start();
        QVERIFY(!probe.active());
    }
};

QTEST_GUILESS_MAIN(TestFrozenEncoder)
#include "tst_frozen_encoder.moc"
