// `needlesteer session synth|info|export` and `needlesteer report` end to end through the CLI.
#include "core/session/sqlite_db.hpp"
#include "support/test_support.hpp"

#include <QProcess>
#include <QTemporaryDir>
#include <QtTest>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sqlite3.h>
#include <sstream>
#include <unistd.h>

using namespace ns;
using Json = nlohmann::json;

namespace {

std::vector<std::string> lines(const std::string& text)
{
    std::vector<std::string> out;
    std::istringstream in(text);
    for (std::string l; std::getline(in, l);)
        out.push_back(l);
    return out;
}

QString pdfText(const std::string& pdf)
{
    QProcess p;
    p.start("pdftotext", {QString::fromStdString(pdf), "-"});
    if (!p.waitForFinished(60000) || p.exitCode() != 0) return {};
    return QString::fromUtf8(p.readAllStandardOutput());
}

} // namespace

class TestCliSession : public QObject {
    Q_OBJECT
private:
    QTemporaryDir dir_;
    std::string session_;

private slots:
    void initTestCase()
    {
        session_ = dir_.filePath("synth.nss").toStdString();
        const auto r = test::runCli({"session", "synth", session_, "--seconds", "12", "--notes", "cli test"});
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        const Json j = Json::parse(r.out);
        QCOMPARE(j["samples"].get<int>(), 12000);
        QVERIFY(j["target_reached"].get<bool>());
    }

    void infoSummarises()
    {
        const auto r = test::runCli({"session", "info", session_, "--verify"});
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        const Json j = Json::parse(r.out);
        QCOMPARE(j["samples"].get<int>(), 12000);
        QVERIFY(std::fabs(j["duration_s"].get<double>() - 12.0) < 0.01);
        QCOMPARE(j["software_version"].get<std::string>(), std::string(NEEDLESTEER_VERSION));
        QCOMPARE(j["operator_notes"].get<std::string>(), std::string("cli test"));
        QVERIFY(j["rig_name"].get<std::string>().find("NeedleSteer bench rig") != std::string::npos);
        QVERIFY(j["result"]["target_reached"].get<bool>());
        QVERIFY(j["result"]["tip_to_target_mm"].get<double>() < 2.0);
        QCOMPARE(j["punctures"].get<int>(), 2);
        QCOMPARE(j["faults"].get<int>(), 1);
        QCOMPARE(j["steps"].size(), std::size_t(6));
        QCOMPARE(j["steps"][2]["step"].get<std::string>(), std::string("insert"));
        QVERIFY(std::fabs(j["steps"][2]["duration_s"].get<double>() - 0.35 * 12) < 0.01);
        QVERIFY(j["verified"].get<bool>());
        QVERIFY(j["events"].get<int>() >= 15);
    }

    void exportWritesCsvWithUnits()
    {
        const std::string out = dir_.filePath("csv").toStdString();
        const auto r = test::runCli({"session", "export", session_, "--csv", out});
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        const auto samples = lines(test::readFile(out + "/samples.csv"));
        QCOMPARE(samples.size(), std::size_t(12001));
        const std::string& header = samples[0];
        for (const char* col : {"time_s,", "master_joint1_deg,", "force_raw_n,", "needle_depth_mm,", "tip_z_mm,",
                                "period_error_us,", "master_torque_command1_nm,", "leg_length4_mm,", "mode_name,"}) {
            QVERIFY2(header.find(col) != std::string::npos, col);
        }
        // Columns line up, and depths come out in millimetres (the run ends ~40 mm deep).
        const auto count = [](const std::string& l) { return std::count(l.begin(), l.end(), ','); };
        QCOMPARE(count(samples[1]), count(header));
        QCOMPARE(count(samples.back()), count(header));
        std::vector<std::string> names, last;
        std::string cell;
        for (std::istringstream h(header); std::getline(h, cell, ',');)
            names.push_back(cell);
        for (std::istringstream v(samples.back()); std::getline(v, cell, ',');)
            last.push_back(cell);
        const auto at = [&](const char* n) {
            return std::stod(last[static_cast<std::size_t>(std::find(names.begin(), names.end(), n) - names.begin())]);
        };
        QVERIFY(at("needle_depth_mm") > 35 && at("needle_depth_mm") < 45);
        QVERIFY(std::fabs(at("time_s") - 12) < 0.01);
        QCOMPARE(last.back(), std::string("done"));

        const auto events = lines(test::readFile(out + "/events.csv"));
        QCOMPARE(events[0], std::string("time_s,kind,from,to,peak_force_n,depth_mm,value0_si,value1_si,reason"));
        QVERIFY(events.size() >= 16);
        QVERIFY(test::readFile(out + "/events.csv").find("puncture,0,1,1.") != std::string::npos);
        QVERIFY(test::readFile(out + "/events.csv").find("state,ready,align") != std::string::npos);
        const Json config = Json::parse(test::readFile(out + "/config.json"));
        QCOMPARE(config["slave"]["tilt_limit_deg"].get<double>(), 25.0);
        const std::string meta = test::readFile(out + "/meta.csv");
        QVERIFY(meta.rfind("key,value\n", 0) == 0);
        QVERIFY(meta.find("software_version,\"" NEEDLESTEER_VERSION "\"") != std::string::npos);
        QVERIFY(meta.find("operator_notes,\"cli test\"") != std::string::npos);
    }

    // The CLI links ui/report without VTK (test cli_links_no_vtk): the PDF has every page, and the
    // pass says the 3D view is not drawn by the command-line tool (no display needed).
    void reportCommandWritesAPdf()
    {
        const std::string pdf = dir_.filePath("r.pdf").toStdString();
        const auto r = test::runCli({"report", session_, "--pdf", pdf});
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        const Json j = Json::parse(r.out);
        const int pages = j["pages"].get<int>();
        QVERIFY(pages >= 5);
        QVERIFY(j["snapshot"]["source"].is_null());
        QVERIFY(j["snapshot"]["unavailable"].get<std::string>().find("not drawn by the command-line tool") !=
                std::string::npos);
        QVERIFY(test::readFile(pdf).rfind("%PDF-", 0) == 0);
        QProcess p;
        p.start("pdftotext", {QString::fromStdString(pdf), "-"});
        QVERIFY(p.waitForFinished(60000) && p.exitCode() == 0);
        const QStringList text = QString::fromUtf8(p.readAllStandardOutput()).split(QChar('\f'));
        QVERIFY(text.size() >= pages);
        // Cover, timeline, force, the pass, events and loop, configuration: each on its page.
        const auto pageOf = [&](const QString& heading) {
            for (int i = 0; i < pages; ++i)
                if (text[i].simplified().contains(heading)) return i + 1;
            return 0;
        };
        QCOMPARE(pageOf("NeedleSteer procedure report"), 1);
        QVERIFY(pageOf("Procedure timeline") >= 1);
        const int force = pageOf("Needle force"), pass = pageOf("Insertion pass 1 of 1"),
                  events = pageOf("Events and faults"), config = pageOf("Configuration used");
        QVERIFY2(force >= 2 && pass > force && events > pass && config > events,
                 qPrintable(QString("%1 %2 %3 %4").arg(force).arg(pass).arg(events).arg(config)));
        const QString passText = text[pass - 1].simplified() + " " + text[std::min(pass, pages - 1)].simplified();
        QVERIFY2(passText.contains("The 3D snapshot is not available: not drawn by the command-line tool"),
                 qPrintable(passText));
        QVERIFY(text[pages - 1].contains(QString("page %1").arg(pages)));

        // A given image is the last pass's 3D view.
        const QString png = QString::fromStdString(std::string(NEEDLESTEER_SOURCE_DIR) + "/packaging/needlesteer.png");
        const auto withShot = test::runCli({"report", session_, "--pdf", pdf, "--snapshot", png.toStdString()});
        QVERIFY2(withShot.exitCode == 0, withShot.err.c_str());
        QCOMPARE(Json::parse(withShot.out)["snapshot"]["source"].get<std::string>(), png.toStdString());
        p.start("pdftotext", {QString::fromStdString(pdf), "-"});
        QVERIFY(p.waitForFinished(60000) && p.exitCode() == 0);
        const QString shotText = QString::fromUtf8(p.readAllStandardOutput()).simplified();
        QVERIFY(shotText.contains("3D snapshot: the 3D view given with --snapshot."));
        QVERIFY(!shotText.contains("not drawn by the command-line tool"));
    }

    void outputsNeverDestroyInputs()
    {
        // Audit A3 (issues 14, 16): `report S --pdf S` replaced the session with its PDF.
        const std::string before = test::readFile(session_);
        const std::string link = dir_.filePath("link.nss").toStdString();
        QVERIFY(::symlink(session_.c_str(), link.c_str()) == 0);
        const std::string hard = dir_.filePath("hard.nss").toStdString();
        QVERIFY(::link(session_.c_str(), hard.c_str()) == 0);
        for (const std::string& pdf : {session_, link, hard}) {
            const auto r = test::runCli({"report", session_, "--pdf", pdf, "--no-snapshot"});
            QCOMPARE(r.exitCode, 1);
            QVERIFY2(r.err.find("--pdf names the session") != std::string::npos, r.err.c_str());
            QCOMPARE(test::readFile(session_), before);
        }
        auto r = test::runCli({"report", session_, "--pdf", dir_.path().toStdString(), "--no-snapshot"});
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(r.err.find("a directory") != std::string::npos, r.err.c_str());
        // session synth onto its own --config.
        const std::string cfg = dir_.filePath("synth-cfg.json").toStdString();
        const std::string text = test::readFile(test::resourcePath("config/default-rig.json"));
        std::ofstream(cfg) << text;
        r = test::runCli({"session", "synth", cfg, "--config", cfg, "--seconds", "1", "--overwrite"});
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(r.err.find("names the input") != std::string::npos, r.err.c_str());
        QCOMPARE(test::readFile(cfg), text);
    }

    void refusedStoredConfigurationIsSaid()
    {
        // Issue 16 residual: a stored configuration the reader refused showed in the PDF as "(no
        // configuration stored)", and `session export` wrote an empty config.json without a word.
        const std::string path = dir_.filePath("refused.nss").toStdString();
        QCOMPARE(test::runCli({"session", "synth", path, "--seconds", "1"}).exitCode, 0);
        {
            sql::Db db;
            QCOMPARE(db.open(path, SQLITE_OPEN_READWRITE), SQLITE_OK);
            QVERIFY2(db.exec("UPDATE config SET json='{\"safety\": [not json' WHERE name='rig'") == SQLITE_OK,
                     db.errorMessage().c_str());
        }
        const std::string out = dir_.filePath("refused-export").toStdString();
        auto r = test::runCli({"session", "export", path, "--csv", out});
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        QVERIFY2(r.err.find("stores a configuration, refused") != std::string::npos, r.err.c_str());
        QVERIFY(!std::filesystem::exists(out + "/config.json"));
        const Json j = Json::parse(r.out);
        QVERIFY(!j["config_problem"].get<std::string>().empty());
        QCOMPARE(j["files"].size(), std::size_t{3});
        const std::string pdf = dir_.filePath("refused.pdf").toStdString();
        r = test::runCli({"report", path, "--pdf", pdf, "--no-snapshot"});
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        const QString text = pdfText(pdf);
        QVERIFY2(text.contains("stores a configuration, but it was refused"), qPrintable(text.right(600)));
        QVERIFY(!text.contains("no configuration stored"));
    }

    void configurationPageIsATableWithUnits()
    {
        // Issue 14.11b: the "Configuration used" page printed the raw JSON.
        const std::string pdf = dir_.filePath("tables.pdf").toStdString();
        const auto r = test::runCli({"report", session_, "--pdf", pdf, "--no-snapshot"});
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        const QString text = pdfText(pdf);
        const qsizetype at = text.indexOf("Configuration used");
        QVERIFY(at >= 0);
        const QString page = text.mid(at).simplified();
        QVERIFY2(page.contains("force_limit") && page.contains("safety"), qPrintable(page.left(800)));
        QVERIFY2(!page.contains("\"safety\": {") && !page.contains("\"can\": {"), qPrintable(page.left(800)));
        QVERIFY2(!page.contains("force_limit_n"), qPrintable(page.left(800))); // the unit is its own column
        QVERIFY(!page.contains("pin_pbkdf2") && !page.contains("salt_hex"));
    }

    void refusalsAndUsage()
    {
        const std::string garbage = dir_.filePath("garbage.nss").toStdString();
        std::ofstream(garbage) << std::string(3000, 'x');
        auto r = test::runCli({"session", "info", garbage});
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(r.err.find("not a NeedleSteer session file") != std::string::npos, r.err.c_str());
        r = test::runCli({"report", garbage, "--pdf", dir_.filePath("g.pdf").toStdString()});
        QCOMPARE(r.exitCode, 1); // refused session, with its reason
        QVERIFY2(r.err.find("not a NeedleSteer session file") != std::string::npos, r.err.c_str());
        r = test::runCli({"session", "synth", session_, "--seconds", "2"});
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(r.err.find("refusing to overwrite") != std::string::npos, r.err.c_str());
        r = test::runCli({"session", "synth", dir_.filePath("x.nss").toStdString(), "--seconds", "abc"});
        QCOMPARE(r.exitCode, 2);
        r = test::runCli({"session", "frobnicate"});
        QCOMPARE(r.exitCode, 2);
        r = test::runCli({"session", "export", session_});
        QCOMPARE(r.exitCode, 2);
    }
};

QTEST_GUILESS_MAIN(TestCliSession)
#include "tst_cli_session.moc"
