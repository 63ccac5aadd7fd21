// Paired-point registration: a known rigid transform recovered exactly without noise and within
// the noise-predicted FRE with it (E[FRE^2] = (1 - 2/N) FLE^2), the TRE formula of Fitzpatrick,
// West & Maurer against a Monte Carlo simulation (2000 trials, within 10 %), refusals and warnings.
#include "core/imaging/registration.hpp"

#include <Eigen/Geometry>
#include <QtTest>
#include <cmath>
#include <random>
#include <vector>

using namespace ns;
using namespace ns::imaging;

namespace {

const RigidTransform kTruth{(Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.3, -0.5, 0.8).normalized())).toRotationMatrix(),
                            Eigen::Vector3d(0.120, -0.045, 0.310)};

// Six fiducials around a 60 mm phantom (m, image frame).
const std::vector<Eigen::Vector3d> kFiducials = {{0.030, 0.000, -0.010}, {-0.028, 0.010, -0.012},
                                                 {0.005, 0.032, -0.030}, {-0.004, -0.030, -0.035},
                                                 {0.020, 0.018, -0.055}, {-0.018, -0.015, -0.060}};

std::vector<Eigen::Vector3d> mapped(const std::vector<Eigen::Vector3d>& points, const RigidTransform& t)
{
    std::vector<Eigen::Vector3d> out;
    for (const auto& p : points)
        out.push_back(t.apply(p));
    return out;
}

// Isotropic noise whose 3-D RMS is fle (sigma fle / sqrt(3) per axis).
std::vector<Eigen::Vector3d> noisy(const std::vector<Eigen::Vector3d>& points, double fle, std::mt19937_64& rng)
{
    std::normal_distribution<double> n(0, fle / std::sqrt(3.0));
    std::vector<Eigen::Vector3d> out;
    for (const auto& p : points)
        out.push_back(p + Eigen::Vector3d(n(rng), n(rng), n(rng)));
    return out;
}

} // namespace

class TestImagingRegistration : public QObject {
    Q_OBJECT

private slots:
    void exactWithoutNoise()
    {
        auto r = registerPaired(kFiducials, mapped(kFiducials, kTruth));
        QVERIFY2(r.ok(), r.ok() ? "" : r.error().message().c_str());
        QVERIFY((r->imageToRobot.rotation - kTruth.rotation).norm() < 1e-12);
        QVERIFY((r->imageToRobot.translation - kTruth.translation).norm() < 1e-12);
        QVERIFY(r->fre < 1e-12);
        QCOMPARE(r->pointErrors.size(), kFiducials.size());
        QVERIFY(r->warnings.empty());
        const Eigen::Vector3d p(0.01, 0.02, -0.03);
        QVERIFY((r->imageToRobot.inverse().apply(kTruth.apply(p)) - p).norm() < 1e-12);
    }

    void noisyFiducialsWithinPredictedFre()
    {
        constexpr double kFle = 0.5e-3;
        constexpr int kTrials = 2000;
        std::mt19937_64 rng(12);
        const auto robot = mapped(kFiducials, kTruth);
        double sumFre2 = 0, sumCentroid2 = 0;
        Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
        for (const auto& p : kFiducials)
            centroid += p / static_cast<double>(kFiducials.size());
        for (int t = 0; t < kTrials; ++t) {
            auto r = registerPaired(noisy(kFiducials, kFle, rng), robot);
            QVERIFY(r.ok());
            double sum2 = 0;
            for (double e : r->pointErrors)
                sum2 += e * e;
            QVERIFY(std::abs(std::sqrt(sum2 / static_cast<double>(kFiducials.size())) - r->fre) < 1e-15);
            sumFre2 += r->fre * r->fre;
            sumCentroid2 += (r->imageToRobot.apply(centroid) - kTruth.apply(centroid)).squaredNorm();
        }
        const double fre = std::sqrt(sumFre2 / kTrials);
        const double predicted = expectedFre(kFiducials.size(), kFle);
        qInfo("RMS FRE over %d trials: %.4f mm, predicted sqrt(1 - 2/N) FLE = %.4f mm", kTrials, fre * 1e3,
              predicted * 1e3);
        QVERIFY2(std::abs(fre / predicted - 1) < 0.05,
                 qPrintable(QString("RMS FRE %1 mm, predicted %2 mm").arg(fre * 1e3).arg(predicted * 1e3)));
        // At the centroid the TRE is FLE / sqrt(N).
        const double centroidTre = std::sqrt(sumCentroid2 / kTrials);
        QVERIFY2(std::abs(centroidTre / (kFle / std::sqrt(6.0)) - 1) < 0.1, qPrintable(QString::number(centroidTre)));
        QCOMPARE(expectedTre(kFiducials, centroid, kFle), kFle / std::sqrt(6.0));
    }

    void treFormulaAgainstMonteCarlo()
    {
        constexpr double kFle = 0.4e-3;
        constexpr int kTrials = 2000;
        const std::vector<Eigen::Vector3d> targets = {
            {0.0, 0.0, -0.040}, {0.030, -0.020, -0.080}, {-0.050, 0.060, 0.020}, {0.0, 0.0, -0.150}};
        const auto robot = mapped(kFiducials, kTruth);
        std::mt19937_64 rng(2026);
        std::vector<double> sum2(targets.size(), 0);
        for (int t = 0; t < kTrials; ++t) {
            auto r = registerPaired(noisy(kFiducials, kFle, rng), robot);
            QVERIFY(r.ok());
            for (std::size_t n = 0; n < targets.size(); ++n)
                sum2[n] += (r->imageToRobot.apply(targets[n]) - kTruth.apply(targets[n])).squaredNorm();
        }
        for (std::size_t n = 0; n < targets.size(); ++n) {
            const double simulated = std::sqrt(sum2[n] / kTrials);
            const double formula = expectedTre(kFiducials, targets[n], kFle);
            qInfo("TRE at target %zu: Monte Carlo %.4f mm, formula %.4f mm", n, simulated * 1e3, formula * 1e3);
            QVERIFY2(std::abs(simulated / formula - 1) < 0.10,
                     qPrintable(QString("target %1: simulated %2 mm, formula %3 mm")
                                    .arg(n)
                                    .arg(simulated * 1e3)
                                    .arg(formula * 1e3)));
        }
        // Farther from the fiducials, larger TRE.
        QVERIFY(expectedTre(kFiducials, targets[3], kFle) > expectedTre(kFiducials, targets[0], kFle));
    }

    void degenerateInputsRefused()
    {
        const auto robot = mapped(kFiducials, kTruth);
        const std::vector<Eigen::Vector3d> two(kFiducials.begin(), kFiducials.begin() + 2);
        auto r = registerPaired(two, mapped(two, kTruth));
        QVERIFY(!r.ok());
        QVERIFY(r.error().message().find("at least 3") != std::string::npos);
        r = registerPaired(kFiducials, std::vector<Eigen::Vector3d>(robot.begin(), robot.begin() + 5));
        QVERIFY(!r.ok());
        QVERIFY(r.error().message().find("6 image points but 5 robot points") != std::string::npos);
        const std::vector<Eigen::Vector3d> line = {{0, 0, 0}, {0.01, 0.01, 0}, {0.02, 0.02, 0}, {0.05, 0.05, 0}};
        r = registerPaired(line, mapped(line, kTruth));
        QVERIFY(!r.ok());
        QVERIFY(r.error().message().find("collinear") != std::string::npos);
        auto bad = kFiducials;
        bad[2].x() = std::nan("");
        r = registerPaired(bad, robot);
        QVERIFY(!r.ok());
        QVERIFY(r.error().message().find("point 3 is not finite") != std::string::npos);
        QVERIFY(std::isinf(expectedTre(two, Eigen::Vector3d::Zero(), 1e-3)));
    }

    void unorderedPairsFound()
    {
        std::mt19937_64 rng(7);
        const auto robot = mapped(kFiducials, kTruth);
        // The image points in another order (as the bead detector finds them), with noise.
        const std::vector<std::size_t> shuffle = {3, 0, 5, 1, 4, 2};
        std::vector<Eigen::Vector3d> image;
        const auto noisyImage = noisy(kFiducials, 0.3e-3, rng);
        for (std::size_t n : shuffle)
            image.push_back(noisyImage[n]);
        auto r = registerUnordered(image, robot);
        QVERIFY2(r.ok(), r.ok() ? "" : r.error().message().c_str());
        QCOMPARE(r->pairing, shuffle);
        QVERIFY(r->registration.fre < 1e-3);
        QVERIFY((r->registration.imageToRobot.rotation - kTruth.rotation).norm() < 0.05);
        const std::vector<Eigen::Vector3d> nine(9, Eigen::Vector3d::Zero());
        auto refused = registerUnordered(nine, nine);
        QVERIFY(!refused.ok());
        QVERIFY(refused.error().message().find("at most 8") != std::string::npos);
    }

    void weakConfigurationsWarned()
    {
        const std::vector<Eigen::Vector3d> three(kFiducials.begin(), kFiducials.begin() + 3);
        auto r = registerPaired(three, mapped(three, kTruth));
        QVERIFY(r.ok());
        QCOMPARE(r->warnings.size(), std::size_t{1});
        QVERIFY(r->warnings[0].find("only 3 fiducials") != std::string::npos);
        // 2 mm across a 100 mm line: nearly collinear (ratio ~0.02 < 0.05).
        const std::vector<Eigen::Vector3d> thin = {
            {0, 0, 0}, {0.03, 0.001, 0}, {0.06, -0.001, 0.0005}, {0.1, 0.0, -0.0005}};
        r = registerPaired(thin, mapped(thin, kTruth));
        QVERIFY(r.ok());
        QVERIFY(r->collinearity < kCollinearWarn);
        QCOMPARE(r->warnings.size(), std::size_t{1});
        QVERIFY(r->warnings[0].find("nearly collinear") != std::string::npos);
        QVERIFY((r->imageToRobot.rotation - kTruth.rotation).norm() < 1e-9);
    }
};

QTEST_GUILESS_MAIN(TestImagingRegistration)
#include "tst_imaging_registration.moc"
