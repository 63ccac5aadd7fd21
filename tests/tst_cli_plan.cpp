// needlesteer plan end to end: phantom-image -> image beads -> register --match --out -> plan: the
// robot-frame target within a voxel of the phantom's truth, the pose and legs, the clearance from
// the vessel segmented from the image, the TRE estimate; refused plans (tilt, clearance) exit 1
// with the reason on stderr and in the JSON; unreadable registration files and bad options.
#include "core/config/json_reader.hpp"
#include "core/imaging/registration.hpp"
#include "core/imaging/volume_io.hpp"
#include "support/test_support.hpp"

#include <QTemporaryDir>
#include <QtTest>
#include <fstream>

using namespace ns;
using test::lastJson;
using test::mmVec;
using test::runCli;

namespace {

std::vector<std::string> mmArgs(const Eigen::Vector3d& m)
{
    std::vector<std::string> a;
    for (int i = 0; i < 3; ++i)
        a.push_back(std::to_string(m[i] * 1e3));
    return a;
}

} // namespace

class TestCliPlan : public QObject {
    Q_OBJECT

    QTemporaryDir dir_;
    std::string image_, registration_;
    imaging::RigidTransform robotToImage_; ///< the phantom's truth

    Json plan(const std::vector<std::string>& extra, int expectedExit, std::string* err = nullptr)
    {
        std::vector<std::string> a{"plan", "--image", image_, "--registration", registration_, "--json"};
        a.insert(a.end(), extra.begin(), extra.end());
        const auto r = runCli(a, {}, 60000);
        if (r.exitCode != expectedExit) qWarning("exit %d, stderr: %s", r.exitCode, r.err.c_str());
        if (err) *err = r.err;
        return r.exitCode == expectedExit ? lastJson(r.out) : Json{};
    }
    Json planAtRobot(const Eigen::Vector3d& robot, int expectedExit, std::string* err = nullptr)
    {
        std::vector<std::string> a{"--target-lps"};
        for (const auto& s : mmArgs(robotToImage_.apply(robot)))
            a.push_back(s);
        return plan(a, expectedExit, err);
    }

private slots:
    void initTestCase()
    {
        QVERIFY(dir_.isValid());
        const std::string out = dir_.path().toStdString();
        auto r = runCli({"phantom-image", "--out", out}, {}, 120000);
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        image_ = lastJson(r.out)["image"];
        const Json written = lastJson(r.out);
        r = runCli({"image", "beads", image_});
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        const std::string beads = out + "/beads_image.txt";
        std::ofstream(beads) << r.out;
        registration_ = out + "/registration.json";
        r = runCli({"register", "--image-points", beads, "--robot-points", written["beads_robot"], "--match", "--out",
                    registration_});
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        std::ifstream truthFile(written["truth"].get<std::string>());
        const Json truth = Json::parse(truthFile);
        imaging::RigidTransform toRobot;
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
                toRobot.rotation(i, j) = truth["image_to_robot"]["rotation"][i][j].get<double>();
        toRobot.translation = mmVec(truth["image_to_robot"]["translation_mm"]);
        robotToImage_ = toRobot.inverse();
    }

    void registrationFileFormat()
    {
        std::ifstream f(registration_);
        const Json j = Json::parse(f);
        QCOMPARE(j["format"].get<std::string>(), std::string("needlesteer-registration"));
        QCOMPARE(j["version"].get<int>(), 1);
        QCOMPARE(j["fiducials"].size(), std::size_t{6});
        QVERIFY(j["fre_mm"].get<double>() < 0.5);
        for (const Json& fid : j["fiducials"]) {
            QVERIFY(fid["image_mm"].size() == 3 && fid["robot_mm"].size() == 3 && fid.contains("error_mm"));
            // Each fiducial's robot position is where the transform puts its image position.
            imaging::RigidTransform t;
            for (int r = 0; r < 3; ++r)
                for (int c = 0; c < 3; ++c)
                    t.rotation(r, c) = j["image_to_robot"]["rotation"][r][c].get<double>();
            t.translation = mmVec(j["image_to_robot"]["translation_mm"]);
            QVERIFY((t.apply(mmVec(fid["image_mm"])) - mmVec(fid["robot_mm"])).norm() < 0.5e-3);
        }
    }

    void targetOnTheAlmondIsReachableAndClear()
    {
        const Eigen::Vector3d almond(0, 0, -0.040);
        const Json j = planAtRobot(almond, 0);
        QVERIFY(!j.is_null());
        QVERIFY2(j["reachable"].get<bool>(), j.dump().c_str());
        QVERIFY2((mmVec(j["target"]["robot_mm"]) - almond).norm() < 0.5e-3, j.dump().c_str()); // a pixel
        QVERIFY(mmVec(j["entry"]["robot_mm"]).norm() < 0.5e-3); // default: the RCM's image
        QVERIFY(std::abs(j["depth_mm"].get<double>() - 40) < 0.5);
        QCOMPARE(j["legs_mm"].size(), std::size_t{4});
        QVERIFY(j["pose"]["tilt_deg"].get<double>() < 1);
        // The vessel (segmented from the image) at x = 16 mm, radius 1.5: 14.5 mm from the path.
        QVERIFY2(std::abs(j["clearance"]["distance_mm"].get<double>() - 14.5) < 0.5, j.dump().c_str());
        QCOMPARE(j["clearance"]["margin_mm"].get<double>(), 3.0);
        QVERIFY(j["tre_estimate_mm"].is_number() && j["tre_estimate_mm"].get<double>() < 0.5);
    }

    void targetByVoxelIndex()
    {
        const auto v = imaging::readVolume(image_);
        QVERIFY(v.ok());
        const Eigen::Vector3d robot(0.008, -0.004, -0.045);
        const Eigen::Vector3d ijk = v->lpsToIjk(robotToImage_.apply(robot));
        const Json j =
            plan({"--target-ijk", std::to_string(ijk.x()), std::to_string(ijk.y()), std::to_string(ijk.z())}, 0);
        QVERIFY(!j.is_null());
        QVERIFY2((mmVec(j["target"]["robot_mm"]) - robot).norm() < 0.5e-3, j.dump().c_str());
        QVERIFY((Eigen::Vector3d(j["target"]["ijk"][0], j["target"]["ijk"][1], j["target"]["ijk"][2]) - ijk).norm() <
                1e-3);
        // The text form says the same.
        const auto r = runCli({"plan", "--image", image_, "--registration", registration_, "--target-ijk",
                               std::to_string(ijk.x()), std::to_string(ijk.y()), std::to_string(ijk.z())});
        QVERIFY2(r.exitCode == 0 && r.out.find("plan: reachable") != std::string::npos, r.out.c_str());
    }

    void refusedPlansExitOneWithTheReason()
    {
        // 45 deg off the axis: beyond the 25 deg tilt limit by 20 deg.
        std::string err;
        Json j = planAtRobot(Eigen::Vector3d(0.040, 0, -0.040), 1, &err);
        QVERIFY(!j.is_null());
        QVERIFY(!j["reachable"].get<bool>());
        QCOMPARE(j["limit"].get<std::string>(), std::string("tilt-limit"));
        QVERIFY2(std::abs(j["excess_deg"].get<double>() - 20) < 0.1, j.dump().c_str());
        QVERIFY2(err.find("tilt-limit") != std::string::npos, err.c_str());
        // Beside the vessel (x = 16 mm, its wall at 14.5): the path ends 0.5 mm from its wall.
        j = planAtRobot(Eigen::Vector3d(0.014, 0, -0.040), 1, &err);
        QVERIFY(!j.is_null());
        QCOMPARE(j["limit"].get<std::string>(), std::string("clearance"));
        QVERIFY2(j["clearance"]["distance_mm"].get<double>() < 1.2, j.dump().c_str());
        QVERIFY2(err.find("clearance") != std::string::npos && err.find("vessel") != std::string::npos, err.c_str());
        // The entry point moved: the target is the entry point.
        const auto entry = mmArgs(robotToImage_.apply(Eigen::Vector3d(0, 0, -0.040)));
        std::vector<std::string> a{"--entry-lps", entry[0], entry[1], entry[2], "--target-lps"};
        a.insert(a.end(), entry.begin(), entry.end());
        j = plan(a, 1, &err);
        QVERIFY(!j.is_null());
        QCOMPARE(j["limit"].get<std::string>(), std::string("at-entry-point"));
    }

    void badFilesAndOptions()
    {
        const std::string bad = dir_.path().toStdString() + "/bad.json";
        std::ofstream(bad) << R"({"format": "needlesteer-registration", "version": 1, "fre_mm": 0,
            "image_to_robot": {"rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 2]], "translation_mm": [0, 0, 0]}})";
        auto r = runCli({"plan", "--image", image_, "--registration", bad, "--target-lps", "0", "0", "0"});
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(r.err.find(bad) != std::string::npos && r.err.find("not a rotation") != std::string::npos,
                 r.err.c_str());
        r = runCli({"plan", "--image", image_, "--registration", dir_.path().toStdString() + "/none.json",
                    "--target-lps", "0", "0", "0"});
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(r.err.find("none.json") != std::string::npos, r.err.c_str());
        r = runCli({"plan", "--image", image_, "--registration", registration_, "--target-lps", "0", "0"});
        QCOMPARE(r.exitCode, 2);
        r = runCli({"plan", "--image", image_, "--registration", registration_, "--target-lps", "0", "x", "0"});
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(r.err.find("--target-lps") != std::string::npos, r.err.c_str());
        r = runCli({"plan", "--image", image_, "--registration", registration_, "--target-lps", "0", "0", "0",
                    "--target-ijk", "1", "2", "3"});
        QCOMPARE(r.exitCode, 2);
    }
};

QTEST_GUILESS_MAIN(TestCliPlan)
#include "tst_cli_plan.moc"
