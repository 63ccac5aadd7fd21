// The image commands end to end: phantom-image (NRRD and DICOM) -> image info; image beads ->
// register --match against the beads' robot positions: FRE and the recovered transform within the
// voxel size of the truth; register's paired mode, text output, refusals; image info's refusal.
#include "core/imaging/registration.hpp"
#include "hardware/sim/phantom_image.hpp"
#include "support/test_support.hpp"

#include <QTemporaryDir>
#include <QtTest>
#include <fstream>

using namespace ns;
using test::lastJson;
using test::mmVec;
using test::runCli;

namespace {

void writeFile(const std::string& path, const std::string& text)
{
    std::ofstream f(path);
    f << text;
}

} // namespace

class TestCliImage : public QObject {
    Q_OBJECT

private slots:
    void phantomImageRoundTripAndRegistration_data()
    {
        QTest::addColumn<QString>("format");
        QTest::newRow("nrrd") << "nrrd";
        QTest::newRow("dicom") << "dicom";
    }

    void phantomImageRoundTripAndRegistration()
    {
        QFETCH(QString, format);
        QTemporaryDir dir;
        const std::string out = dir.path().toStdString();
        auto r = runCli({"phantom-image", "--out", out, "--format", format.toStdString()}, {}, 120000);
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        const Json written = lastJson(r.out);
        const std::string image = written["image"];

        r = runCli({"image", "info", image, "--json"});
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        const Json info = lastJson(r.out);
        QCOMPARE(info["dimensions"], written["dimensions"]);
        QCOMPARE(info["modality"].get<std::string>(), std::string("CT"));
        QVERIFY((mmVec(info["spacing_mm"]) - Eigen::Vector3d(0.5e-3, 0.5e-3, 1e-3)).norm() < 1e-9);
        const imaging::RigidTransform toImage = sim::phantomRobotToImage();
        for (int a = 0; a < 3; ++a) {
            const Json& axis = info["direction"][std::string(1, "ijk"[a])];
            QVERIFY((Eigen::Vector3d(axis[0], axis[1], axis[2]) - toImage.rotation.col(a)).norm() < 1e-6);
        }
        QVERIFY(info["value_range"][0].get<int>() < -900);
        QVERIFY(info["value_range"][1].get<int>() > 2000);
        const std::string text = runCli({"image", "info", image}).out;
        QVERIFY2(text.find("patient orientation: ") != std::string::npos, text.c_str());

        // The beads found in the image, registered against their robot positions.
        r = runCli({"image", "beads", image});
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        const std::string beads = out + "/beads_image.txt";
        writeFile(beads, r.out);
        r = runCli(
            {"register", "--image-points", beads, "--robot-points", written["beads_robot"], "--match", "--json"});
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        const Json reg = lastJson(r.out);
        QCOMPARE(reg["points"].size(), std::size_t{6});
        const double voxel = 0.5; // mm, the smallest voxel edge
        QVERIFY2(reg["fre_mm"].get<double>() < voxel, r.out.c_str());
        // The recovered transform against the stated one, at the beads and at the target.
        const imaging::RigidTransform truth = toImage.inverse();
        Eigen::Matrix3d rotation;
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
                rotation(i, j) = reg["rotation"][i][j];
        const imaging::RigidTransform found{rotation, mmVec(reg["translation_mm"])};
        const Json truthFile = Json::parse(test::readFile(written["truth"]));
        std::vector<Eigen::Vector3d> check;
        for (const auto& b : truthFile["beads"])
            check.push_back(mmVec(b["lps_mm"]));
        check.push_back(mmVec(truthFile["target"]["lps_mm"]));
        for (const auto& p : check) {
            const double e = (found.apply(p) - truth.apply(p)).norm() * 1e3;
            QVERIFY2(e < voxel, qPrintable(QString("%1 mm").arg(e)));
        }
        QVERIFY((mmVec(truthFile["target"]["robot_mm"]) - Eigen::Vector3d(0, 0, -0.040)).norm() < 1e-9);
    }

    void registerPairedTextAndRefusals()
    {
        QTemporaryDir dir;
        const std::string image = dir.filePath("image.csv").toStdString();
        const std::string robot = dir.filePath("robot.txt").toStdString();
        // A 90 deg turn about z and a 10 mm shift: (x, y, z) -> (-y + 10, x, z).
        writeFile(image, "# image points\na,0,0,0\nb,20,0,0\nc,0,30,0\nd,5,5,40\n");
        writeFile(robot, "a 10 0 0\nb 10 20 0\nc -20 0 0\nd 5 5 40\n");
        auto r = runCli({"register", "--image-points", image, "--robot-points", robot, "--json"});
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        const Json j = lastJson(r.out);
        QVERIFY(j["fre_mm"].get<double>() < 1e-9);
        QVERIFY((mmVec(j["translation_mm"]) - Eigen::Vector3d(0.010, 0, 0)).norm() < 1e-12);
        QCOMPARE(j["rotation"][0][1].get<double>(), -1.0);
        QCOMPARE(j["points"][3]["robot"].get<std::string>(), std::string("d"));
        r = runCli({"register", "--image-points", image, "--robot-points", robot});
        QVERIFY(r.exitCode == 0);
        QVERIFY2(r.out.find("FRE (mm, RMS): 0.000\n") != std::string::npos &&
                     r.out.find("translation (mm): 10.000 0.000 0.000\n") != std::string::npos,
                 r.out.c_str());

        writeFile(robot, "10 0 0\n10 20 0\n");
        r = runCli({"register", "--image-points", image, "--robot-points", robot});
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(r.err.find("4 image points but 2 robot points") != std::string::npos, r.err.c_str());
        writeFile(robot, "10 0 0\n10 20,5 0\n");
        r = runCli({"register", "--image-points", image, "--robot-points", robot});
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(r.err.find("robot.txt: line 2: 4 numbers, expected [LABEL] X Y Z (mm)") != std::string::npos,
                 r.err.c_str());
        writeFile(robot, "a 10 0 0\nb 10 20 0\nc -20 0 0\nd 5 5 40\n");
        const std::string unwritable = dir.filePath("no-such-folder/r.json").toStdString();
        r = runCli({"register", "--image-points", image, "--robot-points", robot, "--out", unwritable});
        QCOMPARE(r.exitCode, 2); // refused as an input, named with the command
        QCOMPARE(r.err, "needlesteer register: cannot write " + unwritable + "\n");
        writeFile(image, "0 0 0\n1 1 1\n2 2 2\n");
        writeFile(robot, "0 0 0\n1 1 1\n2 2 2\n");
        r = runCli({"register", "--image-points", image, "--robot-points", robot});
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(r.err.find("collinear") != std::string::npos, r.err.c_str());
    }

    void imageRefusals()
    {
        QTemporaryDir dir;
        const std::string bad = dir.filePath("bad.nrrd").toStdString();
        writeFile(bad, "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 4 4\nendian: "
                       "little\nencoding: raw\n\nab");
        auto r = runCli({"image", "info", bad});
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(r.err.find("bad.nrrd: truncated data") != std::string::npos, r.err.c_str());
        r = runCli({"image", "look", bad});
        QCOMPARE(r.exitCode, 2);
        r = runCli({"phantom-image", "--out", dir.path().toStdString(), "--format", "png"});
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(r.err.find("--format: 'png'") != std::string::npos, r.err.c_str());
    }
};

QTEST_GUILESS_MAIN(TestCliImage)
#include "tst_cli_image.moc"
