// Master kinematics: closed-form chain IK, FK by Newton / Gauss-Newton on the linear constraint g,
// branch safety, the Jacobian and the torque map, encoder-fault detection and config refusals.
// Property tests run over the whole workspace (tilt <= 50 deg, roll +-60 deg) with a fixed seed.
#include "core/kinematics/master_kinematics.hpp"
#include "support/test_support.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <QtTest>
#include <cstdint>
#include <functional>

using namespace ns;

namespace {

#ifdef NDEBUG
constexpr int kSamples = 3000;
#else
constexpr int kSamples = 400; // sanitizer / debug builds: still thousands of solves in total
#endif
// Poses for the tests whose solves mostly run the full cold-start fallback (faults, wrong branches).
constexpr int kFallbackSamples = kSamples >= 3000 ? 600 : 30;

/// Deterministic uniform numbers (splitmix64), identical on every platform.
class Rng {
public:
    explicit Rng(std::uint64_t seed) : s_(seed) {}
    double uniform(double lo = 0, double hi = 1)
    {
        std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ULL);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
        z ^= z >> 31;
        return lo + (hi - lo) * static_cast<double>(z >> 11) * 0x1.0p-53;
    }

private:
    std::uint64_t s_;
};

/// Euler angles of the pose whose axis R z has the given tilt and azimuth, with roll mu3.
Vec3 poseFrom(double tilt, double azimuth, double roll)
{
    const Vec3 a(std::sin(tilt) * std::cos(azimuth), std::sin(tilt) * std::sin(azimuth), std::cos(tilt));
    return {std::atan2(-a.y(), a.z()), std::asin(a.x()), roll};
}

/// Uniform over the spherical cap of tilt <= tiltMax, roll uniform in [-rollMax, rollMax].
Vec3 samplePose(Rng& rng, double tiltMax = deg2rad(50), double rollMax = deg2rad(60))
{
    const double tilt = std::acos(1 - rng.uniform() * (1 - std::cos(tiltMax)));
    return poseFrom(tilt, rng.uniform(0, 2 * kPi), rng.uniform(-rollMax, rollMax));
}

/// Rotation angle between two poses, accurate for small angles (sine from the skew part).
double rotationDistance(const Vec3& a, const Vec3& b)
{
    const Mat3 m = eulerXyz(a).transpose() * eulerXyz(b);
    const Vec3 axis(m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1));
    const double s = 0.5 * axis.norm();
    return m.trace() > 1 ? std::asin(std::min(1.0, s)) : kPi - std::asin(std::min(1.0, s));
}

double maxWrappedDiff(const Vec4& a, const Vec4& b)
{
    double d = 0;
    for (int i = 0; i < 4; ++i)
        d = std::max(d, std::abs(wrapAngle(a[i] - b[i])));
    return d;
}

/// sin(psi2) of chain m from the pose and phi, computed here from the printed chain equations (not
/// the library): q = (R0b Rz(psi1) Rx(a12))^T S3 = (s23 sin psi2, -s23 cos psi2, c23).
double sinPsi2(const MasterGeometry& g, int m, const Vec3& mu, double phi)
{
    const MasterChainGeometry& c = g.chains[static_cast<std::size_t>(m)];
    const Vec3 s3 = eulerXyz(mu) * rotZ(c.gamma34) * rotX(c.alpha34) * Vec3::UnitZ();
    const Vec3 q = (rotZ(c.gamma01) * rotX(c.alpha01) * rotZ(phi + kPi / 2) * rotX(c.alpha12)).transpose() * s3;
    return q.x() / std::sin(c.alpha23);
}

/// The four actuated angles on the other branch of chain m (flipped elbow).
Vec4 otherBranchPhi(const MasterGeometry& g, const Vec3& mu, int m)
{
    MasterGeometry flipped = g;
    flipped.chains[static_cast<std::size_t>(m)].elbow *= -1;
    Vec4 phi = solveMasterInverse(g, mu).phi;
    phi[m] = solveMasterInverse(flipped, mu).phi[m];
    return phi;
}

Json defaultMasterJson()
{
    const Json root =
        parseJsonText(test::readFile(test::resourcePath("config/default-rig.json")), "default-rig.json").value();
    return root.at("master");
}

std::string configError(const Json& master)
{
    try {
        MasterGeometry::fromJson(JsonReader(master, "master"));
    } catch (const ConfigError& e) {
        return e.what();
    }
    return {};
}

bool contains(const std::string& s, const std::string& part)
{
    return s.find(part) != std::string::npos;
}

} // namespace

class TestMasterKinematics : public QObject {
    Q_OBJECT
private:
    const MasterGeometry geometry_ = MasterGeometry::defaults();

    /// IK -> FK round trip over random workspace poses; every solve must be the exact pose on its branch.
    void roundTrip(MasterFkChains chains, bool warm)
    {
        Rng rng(warm ? 11 : 7);
        MasterFkOptions options;
        options.chains = chains;
        double worst = 0;
        int maxIterations = 0;
        for (int n = 0; n < kSamples; ++n) {
            const Vec3 mu = samplePose(rng);
            const MasterInverseResult ik = solveMasterInverse(geometry_, mu);
            QCOMPARE(ik.status, MasterIkStatus::Ok);
            MasterFkState state;
            if (warm) {
                // The previous two samples of a 1 kHz path at 30 deg/s, turning: the linear prediction
                // misses by a good fraction of a step.
                const Vec3 dir1 = Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)).normalized();
                const Vec3 dir2 =
                    (dir1 + 0.5 * Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1))).normalized();
                state.accept(mu - deg2rad(0.03) * (dir1 + dir2));
                state.accept(mu - deg2rad(0.03) * dir2);
            }
            const MasterForwardResult fk = solveMasterForward(geometry_, ik.phi, state, options);
            QVERIFY2(fk.status == MasterFkStatus::Converged, toString(fk.status));
            const double err = rotationDistance(fk.mu, mu);
            QVERIFY2(err < 1e-10, qPrintable(QString("sample %1: error %2 rad").arg(n).arg(err)));
            QVERIFY((fk.mu - mu).cwiseAbs().maxCoeff() < 1e-10); // canonical Euler angles, same as sampled
            QVERIFY2(fk.residual < 1e-13, qPrintable(QString::number(fk.residual)));
            QVERIFY(!fk.encoderInconsistent);
            // Branch kept: the solved pose's IK gives back phi, and sign(sin psi2) matches every elbow.
            const MasterInverseResult back = solveMasterInverse(geometry_, fk.mu);
            QCOMPARE(back.status, MasterIkStatus::Ok);
            QVERIFY(maxWrappedDiff(back.phi, ik.phi) < 1e-10);
            for (int m = 0; m < 4; ++m) {
                QCOMPARE(sinPsi2(geometry_, m, fk.mu, ik.phi[m]) > 0 ? 1 : -1, geometry_.chains[m].elbow);
            }
            // The reported condition is the 2-norm condition of the Jacobian of the chains solved on (at the
            // last full iteration, one step from the answer).
            Mat43 j;
            QVERIFY(masterJacobian(geometry_, fk.mu, ik.phi, j));
            Mat43 used = j;
            if (chains == MasterFkChains::Three) used.row(3).setZero(); // same singular values as rows 1-3
            const double expected = masterConditionNumber(used);
            QVERIFY2(std::abs(fk.conditionNumber - expected) < 1e-5 * expected,
                     qPrintable(QString("%1 vs %2").arg(fk.conditionNumber, 0, 'g', 15).arg(expected, 0, 'g', 15)));
            QCOMPARE(state.history, warm ? 2 : 1);
            QVERIFY((state.previous - fk.mu).norm() == 0);
            worst = std::max(worst, err);
            maxIterations = std::max(maxIterations, fk.iterations);
        }
        if (warm) QVERIFY2(maxIterations <= 3, qPrintable(QString::number(maxIterations)));
        qInfo("%s %s: %d poses, worst error %.3g rad, max iterations %d", warm ? "warm" : "cold",
              chains == MasterFkChains::Four ? "four chains" : "three chains", kSamples, worst, maxIterations);
    }

private slots:
    void defaultGeometryIsTheTable()
    {
        const MasterGeometry& g = geometry_;
        for (int m = 0; m < 4; ++m) {
            const auto& c = g.chains[static_cast<std::size_t>(m)];
            QCOMPARE(c.alpha01, deg2rad(60));
            QCOMPARE(c.alpha12, deg2rad(90));
            QCOMPARE(c.alpha23, deg2rad(80));
            QCOMPARE(c.alpha34, deg2rad(25));
            QCOMPARE(c.gamma01, deg2rad(90.0 * m));
            QVERIFY(std::abs(wrapAngle(c.gamma34 - c.gamma01 - kPi)) < 1e-15);
            QCOMPARE(c.elbow, m % 2 == 0 ? 1 : -1);
        }
        QCOMPARE(g.workspaceTiltLimit, deg2rad(50));
        QCOMPARE(g.workspaceRollLimit, deg2rad(60));
        QCOMPARE(g.handleStroke, 0.130);
        g.validate();
    }

    void shippedConfigIsTheDefault()
    {
        const MasterGeometry g = MasterGeometry::fromJson(JsonReader(defaultMasterJson(), "master"));
        for (std::size_t m = 0; m < 4; ++m) {
            const auto &a = g.chains[m], &b = geometry_.chains[m];
            const std::initializer_list<std::pair<double, double>> pairs = {{a.alpha01, b.alpha01},
                                                                            {a.alpha12, b.alpha12},
                                                                            {a.alpha23, b.alpha23},
                                                                            {a.alpha34, b.alpha34},
                                                                            {a.gamma01, b.gamma01},
                                                                            {a.gamma34, b.gamma34},
                                                                            {a.encoderOffset, b.encoderOffset}};
            for (auto [x, y] : pairs) {
                QVERIFY(std::abs(wrapAngle(x - y)) < 1e-14);
            }
            QCOMPARE(a.elbow, b.elbow);
            QCOMPARE(a.encoderDirection, b.encoderDirection);
        }
        QCOMPARE(g.handleStroke, geometry_.handleStroke);
    }

    void homePose()
    {
        const MasterInverseResult ik = solveMasterInverse(geometry_, Vec3::Zero());
        QCOMPARE(ik.status, MasterIkStatus::Ok);
        QCOMPARE(ik.failedChain, -1);
        const double expected[4] = {10.04, 169.96, 10.04, 169.96};
        for (int m = 0; m < 4; ++m) {
            QVERIFY2(std::abs(rad2deg(ik.phi[m]) - expected[m]) < 0.005,
                     qPrintable(QString::number(rad2deg(ik.phi[m]))));
        }
        // Closed form at home: r = (0, sin(a01 + a34), cos(a01 + a34)), delta = asin(cos a23 / sin 85 deg).
        QVERIFY(std::abs(ik.phi[0] - std::asin(std::cos(deg2rad(80)) / std::sin(deg2rad(85)))) < 1e-14);
        for (auto chains : {MasterFkChains::Four, MasterFkChains::Three}) {
            MasterFkState state;
            MasterFkOptions o;
            o.chains = chains;
            const MasterForwardResult fk = solveMasterForward(geometry_, ik.phi, state, o);
            QCOMPARE(fk.status, MasterFkStatus::Converged);
            QVERIFY(fk.mu.norm() < 1e-14);
            QVERIFY(fk.residual < 1e-14);
            QVERIFY(fk.iterations <= 2);
            QVERIFY(fk.conditionNumber >= 1 && fk.conditionNumber < 3);
        }
    }

    void roundTripColdFourChains() { roundTrip(MasterFkChains::Four, false); }
    void roundTripColdThreeChains() { roundTrip(MasterFkChains::Three, false); }
    void roundTripWarmFourChains() { roundTrip(MasterFkChains::Four, true); }
    void roundTripWarmThreeChains() { roundTrip(MasterFkChains::Three, true); }

    void workspaceBoundaryPoses()
    {
        // Tilt exactly 50 deg in every direction with roll at +-60 deg and between; also at the roll
        // limits with no tilt. All solve cold and stay well conditioned (KINEMATICS.md: condition <= 7).
        double worstCondition = 0;
        int count = 0;
        for (double roll : {-60.0, -30.0, 0.0, 30.0, 60.0}) {
            for (double az = 0; az < 360; az += 5) {
                for (double tilt : {0.0, 50.0}) {
                    const Vec3 mu = poseFrom(deg2rad(tilt), deg2rad(az), deg2rad(roll));
                    const MasterInverseResult ik = solveMasterInverse(geometry_, mu);
                    QCOMPARE(ik.status, MasterIkStatus::Ok);
                    for (auto chains : {MasterFkChains::Four, MasterFkChains::Three}) {
                        MasterFkState state;
                        MasterFkOptions o;
                        o.chains = chains;
                        const MasterForwardResult fk = solveMasterForward(geometry_, ik.phi, state, o);
                        QCOMPARE(fk.status, MasterFkStatus::Converged);
                        QVERIFY(rotationDistance(fk.mu, mu) < 1e-10);
                        QVERIFY(std::abs(rad2deg(tiltOf(fk.mu)) - tilt) < 1e-8);
                    }
                    Mat43 j;
                    QVERIFY(masterJacobian(geometry_, mu, ik.phi, j));
                    worstCondition = std::max(worstCondition, masterConditionNumber(j));
                    ++count;
                }
            }
        }
        QVERIFY2(worstCondition <= 7.0, qPrintable(QString::number(worstCondition)));
        qInfo("%d boundary poses, worst 4-chain condition %.3f", count, worstCondition);
    }

    void trajectoryAt1kHzConvergesInThreeIterations()
    {
        // A Lissajous path in tilt / roll: 4 s at 1 kHz (2 s in debug builds), peak speed ~30 deg/s.
#ifdef NDEBUG
        constexpr int kSteps = 4000;
#else
        constexpr int kSteps = 2000;
#endif
        constexpr double dt = 1e-3;
        const auto path = [](double t) {
            const double tilt = deg2rad(25) + deg2rad(20) * std::sin(2 * kPi * 0.11 * t);
            const double azimuth = 2 * kPi * 0.07 * t + 0.6 * std::sin(2 * kPi * 0.13 * t);
            const double roll = deg2rad(55) * std::sin(2 * kPi * 0.061 * t + 0.4);
            return poseFrom(tilt, azimuth, roll);
        };
        for (auto chains : {MasterFkChains::Four, MasterFkChains::Three}) {
            MasterFkOptions o;
            o.chains = chains;
            MasterFkState state;
            state.accept(path(0)); // tracking: the start pose is known
            int maxIterations = 0;
            double maxSpeed = 0, maxTilt = 0;
            Vec3 last = path(0);
            for (int i = 1; i <= kSteps; ++i) {
                const Vec3 mu = path(i * dt);
                maxSpeed = std::max(maxSpeed, rotationDistance(last, mu) / dt);
                maxTilt = std::max(maxTilt, tiltOf(mu));
                last = mu;
                const MasterInverseResult ik = solveMasterInverse(geometry_, mu);
                QCOMPARE(ik.status, MasterIkStatus::Ok);
                const MasterForwardResult fk = solveMasterForward(geometry_, ik.phi, state, o);
                QCOMPARE(fk.status, MasterFkStatus::Converged);
                QVERIFY(rotationDistance(fk.mu, mu) < 1e-10);
                QVERIFY2(fk.iterations <= 3, qPrintable(QString("step %1: %2 iterations").arg(i).arg(fk.iterations)));
                maxIterations = std::max(maxIterations, fk.iterations);
            }
            QVERIFY2(rad2deg(maxSpeed) > 25 && rad2deg(maxSpeed) < 40, qPrintable(QString::number(rad2deg(maxSpeed))));
            QVERIFY(rad2deg(maxTilt) > 40 && rad2deg(maxTilt) <= 50);
            qInfo("trajectory (%s): %d samples, peak %.1f deg/s, max iterations %d",
                  chains == MasterFkChains::Four ? "four" : "three", kSteps, rad2deg(maxSpeed), maxIterations);
        }
    }

    void constraintJacobianMatchesFiniteDifferences()
    {
        Rng rng(21);
        const double h = 1e-6;
        for (int n = 0; n < kSamples / 10; ++n) {
            const Vec3 mu = samplePose(rng);
            // Off the solution set too: phi perturbed, so g != 0.
            Vec4 phi = solveMasterInverse(geometry_, mu).phi;
            for (int m = 0; m < 4; ++m)
                phi[m] += rng.uniform(-0.2, 0.2);
            const Mat43 j = masterConstraintJacobian(geometry_, mu, phi);
            for (int k = 0; k < 3; ++k) {
                Vec3 d = Vec3::Zero();
                d[k] = h;
                const Vec4 fd =
                    (masterConstraints(geometry_, mu + d, phi) - masterConstraints(geometry_, mu - d, phi)) / (2 * h);
                QVERIFY2((fd - j.col(k)).cwiseAbs().maxCoeff() < 1e-8,
                         qPrintable(QString("column %1: %2").arg(k).arg((fd - j.col(k)).cwiseAbs().maxCoeff())));
            }
        }
    }

    void velocityJacobianMatchesFiniteDifferencesOfIk()
    {
        Rng rng(23);
        const double h = 1e-6;
        double worst = 0;
        for (int n = 0; n < kSamples / 5; ++n) {
            const Vec3 mu = samplePose(rng);
            const MasterInverseResult ik = solveMasterInverse(geometry_, mu);
            Mat43 j;
            QVERIFY(masterJacobian(geometry_, mu, ik.phi, j));
            const Vec3 w = Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)).normalized();
            // Rotate the platform by +-h about w (base frame): R' = exp(+-h [w]x) R.
            const Mat3 r = eulerXyz(mu);
            const Vec3 muPlus = eulerXyzFromMatrix(Eigen::AngleAxisd(h, w).toRotationMatrix() * r);
            const Vec3 muMinus = eulerXyzFromMatrix(Eigen::AngleAxisd(-h, w).toRotationMatrix() * r);
            const Vec4 a = solveMasterInverse(geometry_, muPlus).phi, b = solveMasterInverse(geometry_, muMinus).phi;
            Vec4 fd;
            for (int m = 0; m < 4; ++m)
                fd[m] = wrapAngle(a[m] - b[m]) / (2 * h);
            const double err = (fd - j * w).cwiseAbs().maxCoeff();
            worst = std::max(worst, err);
            QVERIFY2(err < 1e-7 * std::max(1.0, (j * w).norm()), qPrintable(QString::number(err)));
            // The rows are also -(dg/domega) / (dg/dphi1): check with the Euler-rate matrix.
            const Mat43 dgdmu = masterConstraintJacobian(geometry_, mu, ik.phi);
            const Mat43 dgdw = dgdmu * eulerXyzRateMatrix(mu).inverse();
            for (int m = 0; m < 4; ++m) {
                Vec4 dp = Vec4::Zero();
                dp[m] = h;
                const double dgdphi = (masterConstraints(geometry_, mu, ik.phi + dp)[m] -
                                       masterConstraints(geometry_, mu, ik.phi - dp)[m]) /
                                      (2 * h);
                QVERIFY((j.row(m) + dgdw.row(m) / dgdphi).cwiseAbs().maxCoeff() < 1e-6);
            }
        }
        qInfo("Jacobian vs finite differences of IK: worst %.2g", worst);
    }

    void conditionNumber()
    {
        Rng rng(29);
        double worst = 0;
        for (int n = 0; n < kSamples / 5; ++n) {
            const Vec3 mu = samplePose(rng);
            Mat43 j;
            QVERIFY(masterJacobian(geometry_, mu, solveMasterInverse(geometry_, mu).phi, j));
            const double c = masterConditionNumber(j);
            Eigen::SelfAdjointEigenSolver<Mat3> eig(j.transpose() * j);
            const double expected = std::sqrt(eig.eigenvalues()[2] / eig.eigenvalues()[0]);
            QVERIFY(std::abs(c - expected) < 1e-9 * expected);
            worst = std::max(worst, c);
        }
        QVERIFY2(worst <= 7.0, qPrintable(QString::number(worst)));
        Mat43 singular = Mat43::Random();
        singular.col(2).setZero();
        QVERIFY(std::isinf(masterConditionNumber(singular)));
        QCOMPARE(masterConditionNumber(Mat43::Identity()), 1.0);
    }

    void torqueDistribution()
    {
        Rng rng(31);
        for (int n = 0; n < kSamples / 5; ++n) {
            const Vec3 mu = samplePose(rng);
            Mat43 j;
            QVERIFY(masterJacobian(geometry_, mu, solveMasterInverse(geometry_, mu).phi, j));
            const Vec3 torque(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
            const Vec4 tau = distributePlatformTorque(j, torque);
            // Reproduces the torque: J^T tau = torque.
            QVERIFY((j.transpose() * tau - torque).cwiseAbs().maxCoeff() < 1e-12);
            // Minimum norm: orthogonal to the null space of J^T (the left null vector of J).
            const Eigen::JacobiSVD<Mat43> svd(j, Eigen::ComputeFullU);
            const Vec4 nullVector = svd.matrixU().col(3);
            QVERIFY((j.transpose() * nullVector).norm() < 1e-12);
            QVERIFY(std::abs(tau.dot(nullVector)) < 1e-12 * std::max(1.0, tau.norm()));
            for (double c : {-0.1, 0.1})
                QVERIFY((tau + c * nullVector).norm() > tau.norm());
            // Virtual work: tau . phiDot = torque . omega for every omega.
            const Vec3 w(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
            QVERIFY(std::abs(tau.dot(j * w) - torque.dot(w)) < 1e-12);
        }
    }

    void perturbedEncoderIsDetected()
    {
        Rng rng(37);
        const MasterFkOptions options;
        double smallestFault = 1e9, largestConsistent = 0;
        for (int n = 0; n < kFallbackSamples; ++n) {
            const Vec3 mu = samplePose(rng);
            const Vec4 phi = solveMasterInverse(geometry_, mu).phi;
            Mat43 j;
            QVERIFY(masterJacobian(geometry_, mu, phi, j));
            const double sigmaMin = Eigen::JacobiSVD<Mat43>(j).singularValues()[2];
            MasterFkState consistentState;
            const MasterForwardResult ok = solveMasterForward(geometry_, phi, consistentState, options);
            QVERIFY(!ok.encoderInconsistent);
            largestConsistent = std::max(largestConsistent, ok.residual);
            for (int m = 0; m < 4; ++m) {
                for (double sign : {-1.0, 1.0}) {
                    Vec4 bad = phi;
                    bad[m] += sign * deg2rad(3);
                    for (bool warm : {true, false}) {
                        MasterFkState state;
                        if (warm) state.accept(mu);
                        const MasterForwardResult fk = solveMasterForward(geometry_, bad, state, options);
                        QVERIFY2(fk.status == MasterFkStatus::Converged, toString(fk.status));
                        QVERIFY2(fk.encoderInconsistent,
                                 qPrintable(QString("chain %1: residual %2 deg").arg(m).arg(rad2deg(fk.residual))));
                        // The least-squares pose moves by at most |J^+ e| <= 3 deg / sigma_min (+ 2nd order).
                        QVERIFY2(rotationDistance(fk.mu, mu) < 1.1 * deg2rad(3) / sigmaMin,
                                 qPrintable(QString("moved %1 deg, bound %2 deg")
                                                .arg(rad2deg(rotationDistance(fk.mu, mu)))
                                                .arg(3 / sigmaMin)));
                        smallestFault = std::min(smallestFault, fk.residual);
                    }
                }
            }
        }
        QVERIFY2(largestConsistent < 1e-13, qPrintable(QString::number(largestConsistent)));
        QVERIFY(smallestFault > 1e8 * std::max(largestConsistent, 1e-16));
        qInfo("residual: consistent <= %.2g rad, 3 deg fault >= %.3f deg (threshold %.3f deg)", largestConsistent,
              rad2deg(smallestFault), rad2deg(options.residualFaultThreshold));
        // With three chains the fourth is a pure check: a fault on it shows in full.
        MasterFkOptions three;
        three.chains = MasterFkChains::Three;
        const Vec3 mu = poseFrom(deg2rad(30), deg2rad(40), deg2rad(20));
        Vec4 bad = solveMasterInverse(geometry_, mu).phi;
        bad[3] += deg2rad(3);
        const MasterForwardResult fk = solveMasterForwardFrom(geometry_, bad, mu, three);
        QCOMPARE(fk.status, MasterFkStatus::Converged);
        QVERIFY(rotationDistance(fk.mu, mu) < 1e-10);              // chains 1-3 are exact
        QVERIFY(std::abs(rad2deg(fk.residual) - 3.0 / 2.0) < 0.1); // RMS of (0, 0, 0, ~3 deg)
        QVERIFY(fk.encoderInconsistent);
    }

    void unreachablePosesAreRefused()
    {
        // Independent test of reach: chain m closes iff the angle between S1 and S3 lies in
        // [|a12 - a23|, a12 + a23] (spherical triangle S1 S2 S3).
        Rng rng(41);
        int unreachable = 0, reachable = 0;
        for (int n = 0; n < 2 * kSamples; ++n) {
            Vec3 mu = poseFrom(rng.uniform(0, kPi), rng.uniform(0, 2 * kPi), rng.uniform(-kPi, kPi));
            if (n % 2 == 1) {
                // Half the poses put one chain's S3 near the edges of its reach: at 0-25 deg from S1 or -S1.
                const auto& c = geometry_.chains[static_cast<std::size_t>(rng.uniform(0, 4))];
                const Vec3 s1 = rotZ(c.gamma01) * rotX(c.alpha01) * Vec3::UnitZ();
                const Vec3 v = rotZ(c.gamma34) * rotX(c.alpha34) * Vec3::UnitZ();
                const Vec3 side =
                    s1.cross(Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1))).normalized();
                const double off = deg2rad(rng.uniform(0, 25));
                const Vec3 target = Eigen::AngleAxisd(n % 4 == 1 ? off : kPi - off, side) * s1;
                const Mat3 r = Eigen::AngleAxisd(rng.uniform(-kPi, kPi), target).toRotationMatrix() *
                               Eigen::Quaterniond::FromTwoVectors(v, target).toRotationMatrix();
                mu = eulerXyzFromMatrix(r);
            }
            int firstOut = -1;
            bool ambiguous = false;
            for (int m = 0; m < 4 && firstOut < 0; ++m) {
                const auto& c = geometry_.chains[static_cast<std::size_t>(m)];
                const Vec3 s1 = rotZ(c.gamma01) * rotX(c.alpha01) * Vec3::UnitZ();
                const Vec3 s3 = eulerXyz(mu) * rotZ(c.gamma34) * rotX(c.alpha34) * Vec3::UnitZ();
                const double angle = std::acos(std::clamp(s1.dot(s3), -1.0, 1.0));
                const double lo = std::abs(c.alpha12 - c.alpha23), hi = c.alpha12 + c.alpha23;
                if (std::abs(angle - lo) < 1e-9 || std::abs(angle - hi) < 1e-9) ambiguous = true;
                if (angle < lo || angle > hi) firstOut = m;
            }
            if (ambiguous) continue;
            const MasterInverseResult ik = solveMasterInverse(geometry_, mu);
            if (firstOut >= 0) {
                QCOMPARE(ik.status, MasterIkStatus::Unreachable);
                QCOMPARE(ik.failedChain, firstOut);
                ++unreachable;
            } else {
                QCOMPARE(ik.status, MasterIkStatus::Ok);
                QCOMPARE(ik.failedChain, -1);
                QVERIFY(masterConstraints(geometry_, mu, ik.phi).cwiseAbs().maxCoeff() < 1e-14);
                ++reachable;
            }
        }
        QVERIFY2(unreachable > kSamples / 4 && reachable > kSamples / 4,
                 qPrintable(QString("%1 unreachable, %2 reachable").arg(unreachable).arg(reachable)));
        // A concrete one: tilted 90 deg about x, beyond chain 1's reach.
        const MasterInverseResult flat = solveMasterInverse(geometry_, Vec3(deg2rad(90), 0, 0));
        QCOMPARE(flat.status, MasterIkStatus::Unreachable);
        QCOMPARE(flat.failedChain, 0);
        // Non-finite input.
        QCOMPARE(solveMasterInverse(geometry_, Vec3(std::nan(""), 0, 0)).status, MasterIkStatus::InvalidInput);
        MasterFkState state;
        QCOMPARE(solveMasterForward(geometry_, Vec4(0, std::nan(""), 0, 0), state).status,
                 MasterFkStatus::InvalidInput);
        QCOMPARE(state.history, 0);
    }

    void paperEq8VanishesAtSolutionsButHasSpuriousRoots()
    {
        Rng rng(43);
        for (int n = 0; n < kSamples / 10; ++n) {
            const Vec3 mu = samplePose(rng);
            const Vec4 phi = solveMasterInverse(geometry_, mu).phi;
            QVERIFY(masterConstraints(geometry_, mu, phi).cwiseAbs().maxCoeff() < 1e-14);
            QVERIFY(masterConstraintsPaperEq8(geometry_, mu, phi).cwiseAbs().maxCoeff() < 1e-14);
            // f = g(psi1) g(psi1 + pi) everywhere, not only at solutions.
            Vec4 any = phi;
            for (int m = 0; m < 4; ++m)
                any[m] += rng.uniform(-1, 1);
            const Vec4 f = masterConstraintsPaperEq8(geometry_, mu, any);
            const Vec4 product = masterConstraints(geometry_, mu, any)
                                     .cwiseProduct(masterConstraints(geometry_, mu, any + Vec4::Constant(kPi)));
            QVERIFY((f - product).cwiseAbs().maxCoeff() < 1e-14);
            // The spurious root: chain m's base joint turned by 180 deg still satisfies eq. (8) ...
            const int m = n % 4;
            Vec4 spurious = phi;
            spurious[m] = wrapAngle(spurious[m] + kPi);
            QVERIFY(std::abs(masterConstraintsPaperEq8(geometry_, mu, spurious)[m]) < 1e-14);
            // ... but not the chain (g), and the solver does not accept mu for it.
            QVERIFY(std::abs(masterConstraints(geometry_, mu, spurious)[m]) > 0.05);
            const MasterForwardResult fk = solveMasterForwardFrom(geometry_, spurious, mu);
            QVERIFY(!(fk.status == MasterFkStatus::Converged && !fk.encoderInconsistent &&
                      rotationDistance(fk.mu, mu) < 1e-6));
        }
    }

    void otherBranchIsNeverConverged()
    {
        Rng rng(47);
        int mismatches = 0;
        for (int n = 0; n < kFallbackSamples; ++n) {
            const Vec3 mu = samplePose(rng);
            const int m = n % 4;
            const Vec4 phi = otherBranchPhi(geometry_, mu, m); // closes at mu, chain m on the wrong branch
            QVERIFY(masterConstraints(geometry_, mu, phi).cwiseAbs().maxCoeff() < 1e-14);
            QVERIFY(sinPsi2(geometry_, m, mu, phi[m]) * geometry_.chains[m].elbow < 0);
            for (auto chains : {MasterFkChains::Four, MasterFkChains::Three}) {
                MasterFkOptions o;
                o.chains = chains;
                // Started on the wrong-branch solution itself: the branch check refuses it.
                QCOMPARE(solveMasterForwardFrom(geometry_, phi, mu, o).status, MasterFkStatus::BranchMismatch);
                // Tracking into it and starting cold: whatever comes back as Converged must be a genuine
                // solution on every configured branch (another assembly of the platform), never mu.
                for (bool warm : {true, false}) {
                    MasterFkState state;
                    if (warm) state.accept(mu);
                    const MasterForwardResult fk = solveMasterForward(geometry_, phi, state, o);
                    if (fk.status != MasterFkStatus::Converged) {
                        ++mismatches;
                        QCOMPARE(state.history, warm ? 1 : 0);
                        QVERIFY(!warm || state.previous == mu);
                        continue;
                    }
                    QVERIFY(rotationDistance(fk.mu, mu) > 1e-3);
                    for (int c = 0; c < 4; ++c) {
                        QCOMPARE(sinPsi2(geometry_, c, fk.mu, phi[c]) > 0 ? 1 : -1, geometry_.chains[c].elbow);
                    }
                    if (!fk.encoderInconsistent) {
                        const MasterInverseResult back = solveMasterInverse(geometry_, fk.mu);
                        QVERIFY(maxWrappedDiff(back.phi, phi) < 1e-9);
                    }
                }
            }
        }
        QVERIFY(mismatches > 0);
    }

    void jumpsAreSolvedNotTrackedIntoOtherRoots()
    {
        // The input jumps (a CLI batch, a restart after a fault): the stale prediction must not lead to
        // another root of the equations. Every jump between workspace poses ends on the true pose.
        Rng rng(59);
        for (auto chains : {MasterFkChains::Four, MasterFkChains::Three}) {
            MasterFkOptions o;
            o.chains = chains;
            for (int n = 0; n < kSamples / 5; ++n) {
                const Vec3 a = samplePose(rng), b = samplePose(rng);
                MasterFkState state;
                state.accept(a);
                state.accept(a + Vec3::Constant(deg2rad(0.03)));
                const MasterForwardResult fk =
                    solveMasterForward(geometry_, solveMasterInverse(geometry_, b).phi, state, o);
                QCOMPARE(fk.status, MasterFkStatus::Converged);
                QVERIFY2(rotationDistance(fk.mu, b) < 1e-10, qPrintable(QString("jump %1").arg(n)));
                QVERIFY(!fk.encoderInconsistent);
                QVERIFY(state.history >= 1 && state.previous == fk.mu);
            }
        }
    }

    void stateUpdatesOnlyOnConvergedAndPredicts()
    {
        const Vec3 a = poseFrom(deg2rad(10), 0.3, 0.1), b = poseFrom(deg2rad(10.03), 0.3, 0.1005);
        MasterFkState state;
        const MasterForwardResult ra = solveMasterForward(geometry_, solveMasterInverse(geometry_, a).phi, state);
        QCOMPARE(ra.status, MasterFkStatus::Converged);
        QCOMPARE(state.history, 1);
        const MasterForwardResult rb = solveMasterForward(geometry_, solveMasterInverse(geometry_, b).phi, state);
        QCOMPARE(rb.status, MasterFkStatus::Converged);
        QCOMPARE(state.history, 2);
        QVERIFY((state.previous2 - a).norm() < 1e-12 && (state.previous - b).norm() < 1e-12);
        // A geometry change rebuilds the cached constants: solving with another geometry is correct.
        MasterGeometry other = geometry_;
        other.chains[2].alpha23 = deg2rad(75);
        const Vec3 c = poseFrom(deg2rad(20), 1.0, -0.2);
        MasterFkState s2;
        QCOMPARE(solveMasterForward(geometry_, solveMasterInverse(geometry_, c).phi, s2).status,
                 MasterFkStatus::Converged);
        const MasterForwardResult rc = solveMasterForward(other, solveMasterInverse(other, c).phi, s2);
        QCOMPARE(rc.status, MasterFkStatus::Converged);
        QVERIFY(rotationDistance(rc.mu, c) < 1e-10);
        QVERIFY(s2.cachedGeometry == other);
        // One iteration from far away does not converge, and says so.
        MasterFkOptions tight;
        tight.maxIterations = 1;
        const MasterForwardResult rn = solveMasterForwardFrom(
            geometry_, solveMasterInverse(geometry_, poseFrom(deg2rad(45), 2, 0.5)).phi, Vec3::Zero(), tight);
        QCOMPARE(rn.status, MasterFkStatus::NotConverged);
        QCOMPARE(rn.iterations, 1);
    }

    void encoderMapping()
    {
        MasterGeometry g = geometry_;
        g.chains[1].encoderDirection = -1;
        g.chains[1].encoderOffset = deg2rad(33);
        Rng rng(53);
        for (int n = 0; n < 100; ++n) {
            const double joint = rng.uniform(-kPi, kPi);
            for (int m = 0; m < 4; ++m) {
                QVERIFY(std::abs(wrapAngle(g.jointFromEncoder(m, g.encoderFromJoint(m, joint)) - joint)) < 1e-14);
            }
            const double enc = rng.uniform(-kPi, kPi);
            QVERIFY(std::abs(wrapAngle(g.jointFromEncoder(1, enc) - (deg2rad(33) - enc))) < 1e-14);
            QVERIFY(std::abs(wrapAngle(g.jointFromEncoder(0, enc) - enc)) < 1e-14);
        }
        const double j = g.jointFromEncoder(1, deg2rad(250));
        QVERIFY(j >= -kPi && j < kPi);
    }

    void statusStrings()
    {
        QCOMPARE(std::string(toString(MasterFkStatus::Converged)), std::string("converged"));
        QCOMPARE(std::string(toString(MasterFkStatus::NotConverged)), std::string("not-converged"));
        QCOMPARE(std::string(toString(MasterFkStatus::NearSingular)), std::string("near-singular"));
        QCOMPARE(std::string(toString(MasterFkStatus::BranchMismatch)), std::string("branch-mismatch"));
        QCOMPARE(std::string(toString(MasterFkStatus::InvalidInput)), std::string("invalid-input"));
        QCOMPARE(std::string(toString(MasterIkStatus::Ok)), std::string("ok"));
        QCOMPARE(std::string(toString(MasterIkStatus::Unreachable)), std::string("unreachable"));
    }

    void nearSingularIsReported()
    {
        // A condition limit below the mechanism's own (>= 1) turns every solve into NearSingular,
        // with the pose still computed; the state is not advanced.
        MasterFkOptions o;
        o.singularConditionLimit = 1.0;
        const Vec3 mu = poseFrom(deg2rad(30), 1, 0.3);
        MasterFkState state;
        const MasterForwardResult fk = solveMasterForward(geometry_, solveMasterInverse(geometry_, mu).phi, state, o);
        QCOMPARE(fk.status, MasterFkStatus::NearSingular);
        QVERIFY(fk.conditionNumber > 1);
        QVERIFY(rotationDistance(fk.mu, mu) < 1e-10);
        QCOMPARE(state.history, 0);
    }

    void configRefusals()
    {
        const Json good = defaultMasterJson();
        QVERIFY(configError(good).empty());
        {
            Json j = good;
            j["chains"][2].erase("alpha12_deg");
            const auto msg = configError(j);
            QVERIFY2(contains(msg, "master.chains[2].alpha12_deg") && contains(msg, "missing"), msg.c_str());
        }
        {
            Json j = good;
            j["chains"][0].erase("alpha12_deg");
            j["chains"][0]["alpha12_rad"] = 1.5708;
            const auto msg = configError(j);
            QVERIFY2(contains(msg, "master.chains[0].alpha12_deg") && contains(msg, "alpha12_rad") &&
                         contains(msg, "wrong unit"),
                     msg.c_str());
        }
        {
            Json j = good;
            j["chains"][3]["alpha34_deg"] = "NaN";
            const auto msg = configError(j);
            QVERIFY2(contains(msg, "master.chains[3].alpha34_deg") && contains(msg, "NaN"), msg.c_str());
            j["chains"][3]["alpha34_deg"] = nullptr; // what a NaN becomes when JSON is written by some tools
            const auto msg2 = configError(j);
            QVERIFY2(contains(msg2, "master.chains[3].alpha34_deg") && contains(msg2, "null"), msg2.c_str());
        }
        {
            Json j = good;
            j["chains"][1]["alpha23_deg"] = 3; // S2-S3 almost parallel: the chain cannot reach S3 at home
            const auto msg = configError(j);
            QVERIFY2(contains(msg, "master.chains[1].alpha23_deg: home pose unreachable on this chain (|C| > s12*rho"),
                     msg.c_str());
        }
        {
            Json j = good;
            j["chains"][2]["alpha34_deg"] = 115; // S3 at home 5 deg from -S1: beyond a12 + a23 = 170 deg
            const auto msg = configError(j);
            QVERIFY2(contains(msg, "master.chains[2].") && contains(msg, "home pose unreachable"), msg.c_str());
        }
        {
            Json j = good;
            j["chains"][0]["alpha12_deg"] = 0;
            const auto msg = configError(j);
            QVERIFY2(contains(msg, "master.chains[0].alpha12_deg") && contains(msg, "(0, 180)"), msg.c_str());
            j["chains"][0]["alpha12_deg"] = 200;
            QVERIFY(contains(configError(j), "master.chains[0].alpha12_deg"));
        }
        {
            Json j = good;
            j["chains"][3]["gamma34_deg"] = 400;
            QVERIFY(contains(configError(j), "master.chains[3].gamma34_deg"));
        }
        {
            Json j = good;
            j["chains"][1]["elbow"] = 0;
            QVERIFY(contains(configError(j), "master.chains[1].elbow"));
            j["chains"][1]["elbow"] = 2;
            QVERIFY(contains(configError(j), "master.chains[1].elbow"));
        }
        {
            Json j = good;
            j["chains"][2]["encoder_direction"] = 0;
            QVERIFY(contains(configError(j), "master.chains[2].encoder_direction"));
        }
        {
            Json j = good;
            j["chains"].erase(3);
            const auto msg = configError(j);
            QVERIFY2(contains(msg, "master.chains") && contains(msg, "expected 4 entries"), msg.c_str());
        }
        {
            Json j = good;
            j.erase("workspace_tilt_deg");
            QVERIFY(contains(configError(j), "master.workspace_tilt_deg"));
        }
        // validate() on a geometry built in code names the path it is given.
        MasterGeometry g = geometry_;
        g.chains[2].alpha23 = deg2rad(3);
        try {
            g.validate("rig.master");
            QFAIL("validate accepted an unreachable home pose");
        } catch (const ConfigError& e) {
            QCOMPARE(e.field(), std::string("rig.master.chains[2].alpha23_deg"));
        }
    }
};

QTEST_GUILESS_MAIN(TestMasterKinematics)
#include "tst_master_kinematics.moc"
