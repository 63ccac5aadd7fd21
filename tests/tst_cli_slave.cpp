// `needlesteer slave-ik` / `slave-fk`: round trip, statuses, malformed input, configuration, help.
#include "core/config/json_reader.hpp"
#include "support/test_support.hpp"

#include <QTemporaryDir>
#include <QtTest>
#include <cmath>
#include <fstream>
#include <sstream>

using namespace ns;

namespace {

std::vector<Json> jsonLines(const std::string& text)
{
    std::vector<Json> out;
    std::istringstream is(text);
    std::string line;
    while (std::getline(is, line)) {
        if (!line.empty()) out.push_back(Json::parse(line));
    }
    return out;
}

bool contains(const std::string& s, const std::string& what)
{
    return s.find(what) != std::string::npos;
}

} // namespace

class TestCliSlave : public QObject {
    Q_OBJECT
private:
    QTemporaryDir dir_;

    // The shipped configuration with the "slave" section edited, written to a temporary file.
    std::string configWith(const std::string& name, const std::function<void(Json&)>& edit)
    {
        Json root = parseJsonText(test::readFile(test::resourcePath("config/default-rig.json")), "rig").value();
        edit(root["slave"]);
        const std::string path = dir_.filePath(QString::fromStdString(name)).toStdString();
        std::ofstream(path) << root.dump(2);
        return path;
    }

private slots:
    void initTestCase() { QVERIFY(dir_.isValid()); }

    void roundTripIkThenFk()
    {
        // A deterministic walk over the workspace (tilt <= 25, |roll| <= 30, d in [70, 90]).
        std::ostringstream poses;
        poses.precision(17);
        std::vector<std::array<double, 4>> expected;
        for (int k = 0; k < 60; ++k) {
            const double mu1 = 17.0 * std::sin(0.37 * k), mu2 = 17.0 * std::cos(0.23 * k);
            const double mu3 = 29.0 * std::sin(0.51 * k + 0.3), d = 80.0 + 9.5 * std::sin(0.19 * k);
            expected.push_back({mu1, mu2, mu3, d});
            poses << mu1 << " " << mu2 << ", " << mu3 << "\t" << d << "\n";
            if (k == 10) poses << "# a comment line\n\n";
        }
        const auto ik = test::runCli({"slave-ik"}, poses.str());
        QVERIFY2(ik.exitCode == 0, ik.err.c_str());
        const auto ikLines = jsonLines(ik.out);
        QCOMPARE(ikLines.size(), expected.size());
        std::ostringstream legs;
        legs.precision(17);
        for (const Json& j : ikLines) {
            QCOMPARE(j.at("status").get<std::string>(), std::string("ok"));
            QCOMPARE(j.at("legs_mm").size(), std::size_t(4));
            QVERIFY(j.at("tilt_deg").get<double>() <= 25.0);
            for (const auto& l : j.at("legs_mm")) {
                QVERIFY(l.get<double>() > 46 && l.get<double>() < 125);
                legs << l.get<double>() << " ";
            }
            legs << "\n";
        }
        const auto fk = test::runCli({"slave-fk"}, legs.str());
        QVERIFY2(fk.exitCode == 0, fk.err.c_str());
        const auto fkLines = jsonLines(fk.out);
        QCOMPARE(fkLines.size(), expected.size());
        for (std::size_t k = 0; k < expected.size(); ++k) {
            const Json& j = fkLines[k];
            QCOMPARE(j.at("status").get<std::string>(), std::string("ok"));
            for (int i = 0; i < 3; ++i) {
                QVERIFY2(std::abs(j.at("mu_deg")[std::size_t(i)].get<double>() - expected[k][std::size_t(i)]) < 1e-7,
                         j.dump().c_str());
            }
            QVERIFY(std::abs(j.at("d_mm").get<double>() - expected[k][3]) < 1e-7);
            QVERIFY(j.at("residual_mm").get<double>() < 1e-6);
            QVERIFY(j.at("iterations").get<int>() <= 6);
            QVERIFY(j.at("condition").get<double>() < 5.32);
        }
    }

    void fkWarmStartsFromThePreviousLine()
    {
        // The same pose twice: the second line is already converged from the first.
        const auto ik = test::runCli({"slave-ik"}, "12 -7 15 84\n12.01 -7 15 84\n");
        QCOMPARE(ik.exitCode, 0);
        std::ostringstream legs;
        legs.precision(17);
        for (const Json& j : jsonLines(ik.out)) {
            for (const auto& l : j.at("legs_mm"))
                legs << l.get<double>() << " ";
            legs << "\n";
        }
        const std::string twice = legs.str() + legs.str().substr(legs.str().find('\n') + 1);
        const auto fk = test::runCli({"slave-fk"}, twice);
        QVERIFY2(fk.exitCode == 0, fk.err.c_str());
        const auto lines = jsonLines(fk.out);
        QCOMPARE(lines.size(), std::size_t(3));
        QVERIFY(lines[0].at("iterations").get<int>() >= 3); // from home
        QVERIFY(lines[1].at("iterations").get<int>() <= 2); // 0.01 deg away
        QVERIFY(lines[2].at("iterations").get<int>() <= 1); // the same legs again
    }

    void refusedPosesAreAnsweredWithExit1()
    {
        const auto r = test::runCli({"slave-ik"}, "0 0 0 80\n30 0 0 80\n0 0 35 80\n0 0 0 95\n0 0 -30.5 80\n");
        QCOMPARE(r.exitCode, 1);
        const auto lines = jsonLines(r.out);
        QCOMPARE(lines.size(), std::size_t(5));
        const char* expected[] = {"ok", "tilt-limit", "roll-limit", "distance-limit", "roll-limit"};
        for (std::size_t i = 0; i < 5; ++i) {
            QCOMPARE(lines[i].at("status").get<std::string>(), std::string(expected[i]));
            QCOMPARE(lines[i].at("legs_mm").size(), std::size_t(4)); // filled even when refused
        }
        QVERIFY(std::abs(lines[1].at("tilt_deg").get<double>() - 30.0) < 1e-9);

        // Leg stroke, with the leg named 1-based: at home all legs are 86.27 mm; mu1 = +20 deg tilts
        // the axis toward -y and lengthens legs 1 and 2 (joints at +y) to 95.97 mm, mu1 = -20 deg
        // legs 3 and 4: with a 95 mm stroke the first failing leg is named.
        const std::string cfg = configWith("short-legs.json", [](Json& s) { s["leg_max_mm"] = 95; });
        const auto s = test::runCli({"slave-ik", "--config", cfg}, "0 0 0 80\n20 0 0 80\n-20 0 0 80\n");
        QCOMPARE(s.exitCode, 1);
        const auto sl = jsonLines(s.out);
        QCOMPARE(sl.size(), std::size_t(3));
        QCOMPARE(sl[0].at("status").get<std::string>(), std::string("ok"));
        QVERIFY(!sl[0].contains("leg"));
        for (std::size_t i : {1, 2}) {
            QVERIFY2(sl[i].at("status").get<std::string>() == "leg-stroke", sl[i].dump().c_str());
            QCOMPARE(sl[i].at("leg").get<int>(), i == 1 ? 1 : 3);
            QVERIFY(sl[i].at("legs_mm")[std::size_t(sl[i].at("leg").get<int>() - 1)].get<double>() > 95);
        }

        // FK of the legs of a refused pose: solved, and the same status.
        std::ostringstream legs;
        legs.precision(17);
        for (const auto& l : lines[1].at("legs_mm"))
            legs << l.get<double>() << " ";
        const auto fk = test::runCli({"slave-fk"}, legs.str() + "\n");
        QCOMPARE(fk.exitCode, 1);
        const auto fl = jsonLines(fk.out);
        QCOMPARE(fl.at(0).at("status").get<std::string>(), std::string("tilt-limit"));
        QVERIFY(std::abs(fl.at(0).at("mu_deg")[0].get<double>() - 30.0) < 1e-7);
    }

    void malformedInputNamesLineAndField()
    {
        struct Case {
            const char* command;
            const char* input;
            const char* line;
            const char* field;
        };
        const Case cases[] = {
            {"slave-ik", "0 0 0 80\n1 2 x 80\n", "line 2", "mu3_deg"},
            {"slave-ik", "400 0 0 80\n", "line 1", "mu1_deg"},
            {"slave-ik", "0 -361 0 80\n", "line 1", "mu2_deg"},
            {"slave-ik", "0 0 0 0\n", "line 1", "d_mm"},
            {"slave-ik", "# header\n0 0 0 1200\n", "line 2", "d_mm"},
            {"slave-ik", "0 0 80\n", "line 1", "expected 4 numbers"},
            {"slave-ik", "0 0 0 80 5\n", "line 1", "expected 4 numbers"},
            {"slave-fk", "86 86 86 86\n86 0 86 86\n", "line 2", "L2_mm"},
            {"slave-fk", "86 86 86 1000.5\n", "line 1", "L4_mm"},
            {"slave-fk", "86 86 -3 86\n", "line 1", "L3_mm"},
            {"slave-fk", "86 86 86 nan\n", "line 1", "L4_mm"},
        };
        for (const Case& c : cases) {
            const auto r = test::runCli({c.command}, c.input);
            const std::string what = std::string(c.command) + " <<< " + c.input + " -> " + r.err;
            QVERIFY2(r.exitCode == 2, what.c_str());
            QVERIFY2(contains(r.err, std::string("needlesteer ") + c.command), what.c_str());
            QVERIFY2(contains(r.err, c.line), what.c_str());
            QVERIFY2(contains(r.err, c.field), what.c_str());
        }
        // Lines before the bad one are answered.
        const auto r = test::runCli({"slave-ik"}, "0 0 0 80\n1 2 x 80\n");
        QCOMPARE(jsonLines(r.out).size(), std::size_t(1));
    }

    void badOptionsAndConfiguration()
    {
        const auto unknown = test::runCli({"slave-ik", "--frobnicate"}, "");
        QCOMPARE(unknown.exitCode, 2);
        QVERIFY2(contains(unknown.err, "--frobnicate"), unknown.err.c_str());

        const std::string singular = configWith("singular.json", [](Json& s) { s["top_offset_deg"] = 30; });
        const auto r = test::runCli({"slave-fk", "--config", singular}, "86 86 86 86\n");
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(contains(r.err, "slave.top_offset_deg") && contains(r.err, "singular"), r.err.c_str());

        const std::string missing = configWith("missing.json", [](Json& s) { s.erase("leg_min_mm"); });
        const auto m = test::runCli({"slave-ik", "--config", missing}, "0 0 0 80\n");
        QCOMPARE(m.exitCode, 2);
        QVERIFY2(contains(m.err, "slave.leg_min_mm") && contains(m.err, "missing"), m.err.c_str());

        const auto none = test::runCli({"slave-ik", "--config", dir_.filePath("absent.json").toStdString()}, "");
        QCOMPARE(none.exitCode, 2);
        QVERIFY2(contains(none.err, "absent.json"), none.err.c_str());
    }

    void help()
    {
        for (const char* cmd : {"slave-ik", "slave-fk"}) {
            const auto h = test::runCli({cmd, "--help"});
            QCOMPARE(h.exitCode, 0);
            QVERIFY2(contains(h.out, std::string("usage: needlesteer ") + cmd + " [--config FILE]"), h.out.c_str());
            for (const char* word : {"--config", "Exit status", "tilt-limit", "leg-stroke", "degrees", "mm"}) {
                if (std::string(word) == "degrees" && std::string(cmd) == "slave-fk") continue;
                QVERIFY2(contains(h.out, word), (std::string(cmd) + " help lacks " + word).c_str());
            }
        }
        const auto all = test::runCli({"--help"});
        QCOMPARE(all.exitCode, 0);
        QVERIFY(contains(all.out, "slave-ik") && contains(all.out, "slave-fk"));
    }
};

QTEST_GUILESS_MAIN(TestCliSlave)
#include "tst_cli_slave.moc"
