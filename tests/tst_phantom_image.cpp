// The phantom's imaging features and its synthetic CT: the beads and the vessel read from the
// shipped configuration (and equal to PhantomParams::defaults()), each refusal, the CT's
// Hounsfield values at known points, its frame (origin and direction from the stated transform),
// and the bead detector finding every bead within a fraction of a voxel in LPS.
#include "core/imaging/bead_detector.hpp"
#include "hardware/sim/phantom_image.hpp"
#include "support/test_support.hpp"

#include <QtTest>
#include <cmath>
#include <functional>

using namespace ns;
using namespace ns::sim;

namespace {

Json shippedConfig(const char* name)
{
    return parseJsonText(test::readFile(test::resourcePath(std::string("config/") + name)), name).value();
}

PhantomParams phantomOf(const Json& config)
{
    return PhantomParams::fromJson(JsonReader(config, "").object("phantom"));
}

std::string refusal(const std::function<void(Json&)>& edit)
{
    Json config = shippedConfig("default-rig.json");
    edit(config["phantom"]);
    try {
        phantomOf(config);
    } catch (const ConfigError& e) {
        return e.what();
    }
    return "accepted";
}

// The CT's value at a robot-frame point (nearest voxel).
int huAt(const imaging::Volume& v, const Vec3& robot)
{
    const Eigen::Vector3d ijk = v.lpsToIjk(phantomRobotToImage().apply(robot));
    const int i = static_cast<int>(std::lround(ijk.x())), j = static_cast<int>(std::lround(ijk.y())),
              k = static_cast<int>(std::lround(ijk.z()));
    return v.contains(i, j, k) ? v.at(i, j, k) : -9999;
}

} // namespace

class TestPhantomImage : public QObject {
    Q_OBJECT

private slots:
    void shippedFeaturesEqualDefaults()
    {
        const PhantomParams d = PhantomParams::defaults();
        d.validate();
        for (const char* name : {"default-rig.json", "classic-can-rig.json"}) {
            const PhantomParams p = phantomOf(shippedConfig(name));
            QCOMPARE(p.features.beadCount, d.features.beadCount);
            for (int n = 0; n < d.features.beadCount; ++n) {
                const auto& a = p.features.beads[static_cast<std::size_t>(n)];
                const auto& b = d.features.beads[static_cast<std::size_t>(n)];
                QVERIFY((a.centre - b.centre).norm() < 1e-12);
                QCOMPARE(a.radius, b.radius);
            }
            QVERIFY(p.features.hasVessel);
            QVERIFY((p.features.vessel.from - d.features.vessel.from).norm() < 1e-12);
            QVERIFY((p.features.vessel.to - d.features.vessel.to).norm() < 1e-12);
            QCOMPARE(p.features.vessel.radius, d.features.vessel.radius);
            QCOMPARE(p.features.sizeX, d.features.sizeX);
        }
        // Absent keys: no beads, no vessel (older configurations still load).
        const std::string without = refusal([](Json& ph) {
            ph.erase("beads");
            ph.erase("vessel");
            ph.erase("size_mm");
        });
        QCOMPARE(QString::fromStdString(without), QString("accepted"));
    }

    void featureRefusals()
    {
        const auto check = [](const std::string& message, const char* field, const char* why) {
            QVERIFY2(message.find(field) != std::string::npos && message.find(why) != std::string::npos,
                     message.c_str());
        };
        check(refusal([](Json& ph) {
                  ph["beads"].erase(0);
                  ph["beads"].erase(0);
                  ph["beads"].erase(0);
              }),
              "phantom.beads", "expected 4 to 6 fiducial beads, found 3");
        check(refusal([](Json& ph) {
                  ph["beads"][2]["centre_mm"] = {70, 0, -20};
              }),
              "phantom.beads[2].centre_mm", "not wholly inside the phantom");
        check(refusal([](Json& ph) {
                  ph["beads"][0]["centre_mm"] = {25, 20, -0.5};
              }),
              "phantom.beads[0].centre_mm", "not wholly inside");
        check(refusal([](Json& ph) {
                  ph["beads"][1]["centre_mm"] = {1, 1, -20};
              }),
              "phantom.beads[1].centre_mm", "from the target path");
        check(refusal([](Json& ph) { ph["beads"][1]["radius_mm"] = 0; }), "phantom.beads[1].radius_mm", "out of range");
        check(refusal([](Json& ph) {
                  ph["vessel"]["from_mm"] = {2, -30, -30};
                  ph["vessel"]["to_mm"] = {2, 30, -30};
              }),
              "phantom.vessel", "from the target path");
        check(refusal([](Json& ph) {
                  ph["vessel"]["to_mm"] = {16, 60, -48};
              }),
              "phantom.vessel.to_mm", "not inside the phantom");
        check(refusal([](Json& ph) { ph["vessel"]["colour"] = "red"; }), "phantom.vessel.colour", "unknown key");
        check(refusal([](Json& ph) { ph["size_mm"] = {5, 100}; }), "phantom.size_mm[0]", "lateral size");
    }

    void ctValuesAndFrame()
    {
        const PhantomParams p = PhantomParams::defaults();
        PhantomImageOptions o;
        o.noiseHu = 0; // exact values first
        const imaging::Volume ct = makePhantomCt(p, o);
        QVERIFY(imaging::checkVolume(ct, "ct").ok());
        QCOMPARE(ct.modality, std::string("CT"));
        QVERIFY((ct.direction - phantomRobotToImage().rotation).norm() < 1e-12);
        QVERIFY((ct.spacing - Eigen::Vector3d(0.5e-3, 0.5e-3, 1e-3)).norm() < 1e-15);
        QCOMPARE(huAt(ct, Vec3(0, 0, 0.005)), -1000);         // air above the surface
        QCOMPARE(huAt(ct, Vec3(0.01, 0.01, -0.0005)), 40);    // skin (1.5 mm)
        QCOMPARE(huAt(ct, Vec3(0.01, 0.01, -0.020)), 30);     // gelatin
        QCOMPARE(huAt(ct, p.target.centre), 70);              // the almond
        QCOMPARE(huAt(ct, Vec3(0.016, 0.0, -0.040)), 250);    // on the vessel's axis
        QCOMPARE(huAt(ct, p.features.beads[3].centre), 2500); // a bead
        QCOMPARE(huAt(ct, Vec3(0.049, 0, -0.020)), 30);       // inside the block's edge
        QCOMPARE(huAt(ct, Vec3(0.053, 0, -0.020)), -1000);    // beyond it
        // Noise: RMS about the requested 12 HU in a uniform gelatin region.
        const imaging::Volume noisy = makePhantomCt(p);
        double sum2 = 0;
        int n = 0;
        for (double x = -0.010; x <= 0.010; x += 0.001)
            for (double z = -0.030; z >= -0.034; z -= 0.001) {
                const double d = huAt(noisy, Vec3(x, -0.035, z)) - 30;
                sum2 += d * d;
                ++n;
            }
        const double rms = std::sqrt(sum2 / n);
        QVERIFY2(rms > 9 && rms < 15, qPrintable(QString::number(rms)));
        // Seeded: the same seed gives the same image.
        QCOMPARE(makePhantomCt(p).voxels, noisy.voxels);
    }

    void beadsFoundWhereTheyAre()
    {
        const PhantomParams p = PhantomParams::defaults();
        const imaging::Volume ct = makePhantomCt(p);
        const auto beads = imaging::detectBeads(ct);
        QCOMPARE(static_cast<int>(beads.size()), p.features.beadCount);
        const imaging::RigidTransform toImage = phantomRobotToImage();
        for (int n = 0; n < p.features.beadCount; ++n) {
            const Eigen::Vector3d truth = toImage.apply(p.features.beads[static_cast<std::size_t>(n)].centre);
            double best = 1;
            for (const auto& b : beads)
                best = std::min(best, (b.centroidLps - truth).norm());
            qInfo("bead %d found %.4f mm from its true LPS position", n, best * 1e3);
            // Within 0.2 mm: under half the smallest voxel edge (0.5 mm; slices are 1 mm).
            QVERIFY2(best < 0.2e-3, qPrintable(QString("bead %1: %2 mm").arg(n).arg(best * 1e3)));
        }
    }

    void detectorOnAHandMadeVolume()
    {
        imaging::Volume v;
        v.dims = {12, 10, 8};
        v.spacing = Eigen::Vector3d(1e-3, 1e-3, 2e-3);
        v.voxels.assign(v.voxelCount(), 0);
        // A 2x2x1 bead of equal voxels: its centroid lies between them; a lone voxel is noise.
        for (int i : {3, 4})
            for (int j : {5, 6})
                v.voxels[v.index(i, j, 2)] = 3000;
        v.voxels[v.index(10, 1, 6)] = 3000;
        const auto beads = imaging::detectBeads(v);
        QCOMPARE(beads.size(), std::size_t{1});
        QVERIFY((beads[0].centroidIjk - Eigen::Vector3d(3.5, 5.5, 2)).norm() < 1e-12);
        QVERIFY((beads[0].centroidLps - Eigen::Vector3d(3.5e-3, 5.5e-3, 4e-3)).norm() < 1e-12);
        QCOMPARE(beads[0].voxels, 4);
        imaging::BeadDetectorOptions o;
        o.minVoxels = 1;
        QCOMPARE(imaging::detectBeads(v, o).size(), std::size_t{2});
    }
};

QTEST_GUILESS_MAIN(TestPhantomImage)
#include "tst_phantom_image.moc"
