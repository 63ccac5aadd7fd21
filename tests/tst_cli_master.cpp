// `needlesteer master-fk` / `master-ik`: JSON values, the IK -> FK round trip through the tool,
// input errors naming line and field, options and help.
#include "core/config/json_reader.hpp"
#include "support/test_support.hpp"

#include <QTemporaryDir>
#include <QtTest>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

using namespace ns;

namespace {

std::vector<Json> jsonLines(const std::string& out)
{
    std::vector<Json> lines;
    std::istringstream is(out);
    std::string line;
    while (std::getline(is, line)) {
        if (!line.empty()) lines.push_back(Json::parse(line));
    }
    return lines;
}

bool contains(const std::string& s, const std::string& part)
{
    return s.find(part) != std::string::npos;
}

std::string numbers(const Json& array)
{
    std::ostringstream os;
    os.precision(17);
    for (const auto& v : array)
        os << v.get<double>() << " ";
    return os.str();
}

} // namespace

class TestCliMaster : public QObject {
    Q_OBJECT
private slots:
    void ikOfHomeGivesTheHomeAngles()
    {
        const auto r = test::runCli({"master-ik"}, "0 0 0\n");
        QCOMPARE(r.exitCode, 0);
        const auto lines = jsonLines(r.out);
        QCOMPARE(lines.size(), std::size_t(1));
        QCOMPARE(lines[0]["status"].get<std::string>(), std::string("ok"));
        const double expected[4] = {10.04, 169.96, 10.04, 169.96};
        QCOMPARE(lines[0]["phi_deg"].size(), std::size_t(4));
        for (int m = 0; m < 4; ++m)
            QVERIFY(std::abs(lines[0]["phi_deg"][m].get<double>() - expected[m]) < 0.005);
    }

    void ikUnreachableNamesTheChain()
    {
        const auto r = test::runCli({"master-ik"}, "90 0 0\n# a comment\n\n10, 20, 30\n");
        QCOMPARE(r.exitCode, 1); // a case failed; the other lines are still answered
        const auto lines = jsonLines(r.out);
        QCOMPARE(lines.size(), std::size_t(2));
        QCOMPARE(lines[0]["status"].get<std::string>(), std::string("unreachable"));
        QCOMPARE(lines[0]["chain"].get<int>(), 1);
        QVERIFY(!lines[0].contains("phi_deg"));
        QCOMPARE(lines[1]["status"].get<std::string>(), std::string("ok"));
    }

    void roundTripThroughTheTool()
    {
        // A short path plus a few scattered poses inside the workspace (tilt <= 50, roll +-60 deg).
        const std::vector<std::array<double, 3>> poses = {
            {0, 0, 0},      {1, 2, 3},    {1.5, 2.5, 3.5},  {2, 3, 4},      {30, -20, 45},
            {-35, 10, -60}, {20, 25, 10}, {-40, -25, 59.9}, {0, 49.9, -30}, {12.5, -33.3, 0.7}};
        std::ostringstream ikIn;
        ikIn.precision(17);
        for (const auto& p : poses)
            ikIn << p[0] << " " << p[1] << " " << p[2] << "\n";
        const auto ik = test::runCli({"master-ik"}, ikIn.str());
        QCOMPARE(ik.exitCode, 0);
        const auto ikLines = jsonLines(ik.out);
        QCOMPARE(ikLines.size(), poses.size());
        std::string fkIn;
        for (const auto& l : ikLines)
            fkIn += numbers(l["phi_deg"]) + "\n";
        for (const char* chains : {"4", "3"}) {
            const auto fk = test::runCli({"master-fk", "--chains", chains}, fkIn);
            QVERIFY2(fk.exitCode == 0, fk.err.c_str());
            const auto fkLines = jsonLines(fk.out);
            QCOMPARE(fkLines.size(), poses.size());
            for (std::size_t i = 0; i < poses.size(); ++i) {
                const Json& l = fkLines[i];
                QCOMPARE(l["status"].get<std::string>(), std::string("converged"));
                QCOMPARE(l["encoder_inconsistent"].get<bool>(), false);
                for (int k = 0; k < 3; ++k) {
                    QVERIFY2(
                        std::abs(l["mu_deg"][k].get<double>() - poses[i][k]) < 1e-7,
                        qPrintable(QString("pose %1 mu%2: %3").arg(i).arg(k + 1).arg(l["mu_deg"][k].get<double>())));
                }
                QVERIFY(l["residual"].get<double>() < 1e-9); // phi printed to 12 digits
                QVERIFY(l["iterations"].get<int>() >= 1);
                QVERIFY(l["condition"].get<double>() >= 1 && l["condition"].get<double>() < 10);
                const double tilt = std::acos(std::cos(poses[i][0] * std::numbers::pi / 180) *
                                              std::cos(poses[i][1] * std::numbers::pi / 180));
                QVERIFY(std::abs(l["tilt_deg"].get<double>() - tilt * 180 / std::numbers::pi) < 1e-7);
            }
            // Lines 2-4 are a small step apart: warm-started from the previous line, few iterations.
            QVERIFY(fkLines[2]["iterations"].get<int>() <= 4);
            QVERIFY(fkLines[3]["iterations"].get<int>() <= 4);
        }
    }

    void fkWithGuessAndInconsistentEncoder()
    {
        const auto ik = test::runCli({"master-ik"}, "20 -10 30\n");
        QCOMPARE(ik.exitCode, 0);
        const Json phi = jsonLines(ik.out).at(0)["phi_deg"];
        std::string good = numbers(phi);
        Json bad = phi;
        bad[2] = bad[2].get<double>() + 3.0; // chain 3's encoder off by 3 deg
        const auto fk = test::runCli({"master-fk"}, good + "19 -9 31\n" + numbers(bad) + "\n");
        QVERIFY2(fk.exitCode == 0, fk.err.c_str());
        const auto lines = jsonLines(fk.out);
        QCOMPARE(lines.size(), std::size_t(2));
        QCOMPARE(lines[0]["status"].get<std::string>(), std::string("converged"));
        QVERIFY(std::abs(lines[0]["mu_deg"][2].get<double>() - 30) < 1e-7);
        QVERIFY(lines[0]["iterations"].get<int>() <= 4); // from the guess, 1 deg away
        QCOMPARE(lines[1]["encoder_inconsistent"].get<bool>(), true);
        QVERIFY(lines[1]["residual"].get<double>() > 1e-3);
    }

    void malformedLineNamesLineAndField()
    {
        const auto r = test::runCli({"master-fk"}, "10.04 169.96 10.04 169.96\n10 abc 10 169\n0 0 0 0\n");
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(contains(r.err, "line 2") && contains(r.err, "phi2_deg") && contains(r.err, "abc"), r.err.c_str());
        QCOMPARE(jsonLines(r.out).size(), std::size_t(1)); // line 1 answered, nothing after the error
    }

    void outOfRangeAngleIsAnInputError()
    {
        const auto ik = test::runCli({"master-ik"}, "0 0 0\n0 0 400\n");
        QCOMPARE(ik.exitCode, 2);
        QVERIFY2(contains(ik.err, "line 2") && contains(ik.err, "mu3_deg") && contains(ik.err, "[-360, 360]"),
                 ik.err.c_str());
        const auto fk = test::runCli({"master-fk"}, "10 170 10 -361\n");
        QCOMPARE(fk.exitCode, 2);
        QVERIFY2(contains(fk.err, "line 1") && contains(fk.err, "phi4_deg"), fk.err.c_str());
        const auto guess = test::runCli({"master-fk"}, "10 170 10 170 0 999 0\n");
        QCOMPARE(guess.exitCode, 2);
        QVERIFY2(contains(guess.err, "mu2_deg"), guess.err.c_str());
    }

    void wrongNumberOfFields()
    {
        const auto five = test::runCli({"master-fk"}, "10 170 10 170 5\n");
        QCOMPARE(five.exitCode, 2);
        QVERIFY2(contains(five.err, "line 1") && contains(five.err, "found 5"), five.err.c_str());
        const auto two = test::runCli({"master-ik"}, "1 2\n");
        QCOMPARE(two.exitCode, 2);
        QVERIFY2(contains(two.err, "line 1"), two.err.c_str());
    }

    void optionErrors()
    {
        const auto unknown = test::runCli({"master-fk", "--frobnicate"}, "");
        QCOMPARE(unknown.exitCode, 2);
        QVERIFY2(contains(unknown.err, "--frobnicate"), unknown.err.c_str());
        const auto chains = test::runCli({"master-fk", "--chains", "5"}, "");
        QCOMPARE(chains.exitCode, 2);
        QVERIFY2(contains(chains.err, "--chains"), chains.err.c_str());
        const auto positional = test::runCli({"master-ik", "extra"}, "");
        QCOMPARE(positional.exitCode, 2);
        QVERIFY2(contains(positional.err, "extra"), positional.err.c_str());
        const auto missing = test::runCli({"master-ik", "--config", "/nonexistent/rig.json"}, "0 0 0\n");
        QCOMPARE(missing.exitCode, 2);
        QVERIFY2(contains(missing.err, "/nonexistent/rig.json"), missing.err.c_str());
    }

    void configThatCannotReachHomeIsRefused()
    {
        Json config = parseJsonText(test::readFile(test::resourcePath("config/default-rig.json")), "rig").value();
        config["master"]["chains"][1]["alpha23_deg"] = 3;
        QTemporaryDir dir;
        QVERIFY(dir.isValid());
        const std::string path = dir.filePath("rig.json").toStdString();
        std::ofstream(path) << config.dump(2);
        const auto r = test::runCli({"master-ik", "--config", path}, "0 0 0\n");
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(contains(r.err, "master.chains[1].alpha23_deg") && contains(r.err, "home pose unreachable"),
                 r.err.c_str());
        QVERIFY(r.out.empty());
    }

    void helpTexts()
    {
        const auto fk = test::runCli({"master-fk", "--help"});
        QCOMPARE(fk.exitCode, 0);
        QVERIFY(contains(fk.out, "usage: needlesteer master-fk") && contains(fk.out, "--chains 3|4") &&
                contains(fk.out, "encoder_inconsistent") && contains(fk.out, "Exit status"));
        const auto ik = test::runCli({"master-ik", "--help"});
        QCOMPARE(ik.exitCode, 0);
        QVERIFY(contains(ik.out, "usage: needlesteer master-ik") && contains(ik.out, "unreachable"));
        const auto top = test::runCli({"--help"});
        QCOMPARE(top.exitCode, 0);
        QVERIFY(contains(top.out, "master-fk") && contains(top.out, "master-ik"));
    }
};

QTEST_GUILESS_MAIN(TestCliMaster)
#include "tst_cli_master.moc"
