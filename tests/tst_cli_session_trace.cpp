// `needlesteer session from-trace` end to end: a scenario with an injected drive fault writes its
// traces and session; the rebuild's JSON report, `session info` on the rebuilt file, its events
// (the decoded EMCY), and the refusal of a damaged trace line and of bad usage.
#include "support/test_support.hpp"

#include <QTemporaryDir>
#include <QtTest>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

using namespace ns;
using Json = nlohmann::json;

class TestCliSessionTrace : public QObject {
    Q_OBJECT
private:
    QTemporaryDir dir_;
    std::string trace_, slaveTrace_, session_, rebuilt_, config_;
    Json scenario_;

    std::string path(const char* name) const { return dir_.filePath(name).toStdString(); }

private slots:
    void initTestCase()
    {
        QVERIFY(dir_.isValid());
        trace_ = path("T.log");
        slaveTrace_ = path("T.slave.log");
        session_ = path("S.db");
        rebuilt_ = path("R.db");
        config_ = test::resourcePath("config/default-rig.json");
        const auto r = test::runCli({"scenario", "insertion", "--inject", "drive-fault:slave-leg-2@1.0", "--trace",
                                     trace_, "--session", session_, "--config", config_, "--json"});
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        scenario_ = Json::parse(r.out);
        QCOMPARE(scenario_["trace"].size(), std::size_t(2));
        QCOMPARE(scenario_["trace"][1]["path"].get<std::string>(), slaveTrace_);
        QCOMPARE(scenario_["trace"][0]["lost"].get<int>(), 0);
        QCOMPARE(scenario_["trace"][1]["lost"].get<int>(), 0);
    }

    void rebuildsTheSessionFromBothTraces()
    {
        const auto r =
            test::runCli({"session", "from-trace", trace_, slaveTrace_, "--config", config_, "--out", rebuilt_});
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        const Json j = Json::parse(r.out);
        const auto recorded = scenario_["session"]["samples_written"].get<long long>();
        QVERIFY2(std::llabs(j["samples"].get<long long>() - recorded) <= 1, r.out.c_str());
        QCOMPARE(j["malformed_total"].get<int>(), 0);
        QCOMPARE(j["undecodable_console_frames"].get<int>(), 0);
        QCOMPARE(j["sync_mismatches"].get<int>(), 0);
        QVERIFY(j["emcy_frames"].get<int>() >= 1);
        QVERIFY(j["boot_ups"].get<int>() >= 11);
        QCOMPARE(j["records"].get<long long>(),
                 scenario_["trace"][0]["lines"].get<long long>() + scenario_["trace"][1]["lines"].get<long long>());
        QVERIFY(j["not_rebuilt"].dump().find("force_filtered") != std::string::npos);

        // The file is a session like any other: info and export read it.
        const auto info = test::runCli({"session", "info", rebuilt_, "--verify"});
        QVERIFY2(info.exitCode == 0, info.err.c_str());
        const Json ij = Json::parse(info.out);
        QCOMPARE(ij["samples"].get<long long>(), j["samples"].get<long long>());
        QVERIFY(ij["verified"].get<bool>());
        QVERIFY(ij["faults"].get<int>() >= 1); // the EMCY
        QVERIFY(ij["operator_notes"].get<std::string>().find("rebuilt from the CAN trace") != std::string::npos);
        const Json recInfo = Json::parse(test::runCli({"session", "info", session_}).out);
        QVERIFY(std::abs(ij["duration_s"].get<double>() - recInfo["duration_s"].get<double>()) <= 0.0015);
        QVERIFY(std::abs(ij["max_depth_mm"].get<double>() - recInfo["max_depth_mm"].get<double>()) <= 0.001);

        const std::string dir = path("export");
        const auto ex = test::runCli({"session", "export", rebuilt_, "--csv", dir});
        QVERIFY2(ex.exitCode == 0, ex.err.c_str());
        const std::string events = test::readFile(dir + "/events.csv");
        QVERIFY2(events.find("EMCY from node 0x12 (slave-leg-2): 0x") != std::string::npos, events.c_str());
        QVERIFY(events.find("(slave-leg-2): CiA 402 operation-enabled -> fault") != std::string::npos);
        QVERIFY(events.find("NMT pre-operational -> operational (console NMT command start)") != std::string::npos);
    }

    void refusesAnExistingOutputWithoutOverwrite()
    {
        const auto r = test::runCli({"session", "from-trace", trace_, "--config", config_, "--out", rebuilt_});
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(!r.err.empty(), r.out.c_str());
        const auto o =
            test::runCli({"session", "from-trace", trace_, "--config", config_, "--out", rebuilt_, "--overwrite"});
        QVERIFY2(o.exitCode == 0, o.err.c_str());
    }

    void damagedLineIsRefusedNamingFileAndLine()
    {
        const std::string damaged = path("damaged.log");
        {
            std::ifstream in(trace_);
            std::ofstream out(damaged);
            std::string line;
            for (int n = 1; std::getline(in, line); ++n)
                out << (n == 777 ? std::string("(1797109296.6) vcan-master 181#00112233445566778899") : line) << '\n';
        }
        const std::string out = path("damaged.db");
        const auto r = test::runCli({"session", "from-trace", damaged, "--config", config_, "--out", out});
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(r.err.find(damaged + ": line 777: ") != std::string::npos, r.err.c_str());
        QVERIFY(!std::filesystem::exists(out));
    }

    // --overwrite with a trace that fails half-way: the old session is still there, byte for
    // byte, and nothing of the failed rebuild is left beside it.
    void failedRebuildKeepsTheOldSession()
    {
        const std::string damaged = path("late-damage.log");
        {
            std::ifstream in(trace_);
            std::ofstream out(damaged);
            std::string line;
            for (int n = 1; std::getline(in, line); ++n)
                out << (n == 5000 ? std::string("(1797109296.6) vcan-master 181#00112233445566778899") : line) << '\n';
        }
        const std::string keep = path("keep.db");
        const auto first = test::runCli({"session", "from-trace", trace_, "--config", config_, "--out", keep});
        QVERIFY2(first.exitCode == 0, first.err.c_str());
        const std::string before = test::readFile(keep);
        const auto r = test::runCli({"session", "from-trace", damaged, "--config", config_, "--out", keep, "--overwrite"});
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(r.err.find(damaged + ": line 5000: ") != std::string::npos, r.err.c_str());
        QVERIFY(test::readFile(keep) == before);
        QVERIFY2(test::runCli({"session", "info", keep, "--verify"}).exitCode == 0, keep.c_str());
        for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(keep).parent_path()))
            QVERIFY2(e.path().filename().string().find(".rebuilding-") == std::string::npos, e.path().c_str());
    }

    void usageErrors()
    {
        QCOMPARE(test::runCli({"session", "from-trace", trace_, "--config", config_}).exitCode, 2); // no --out
        QCOMPARE(test::runCli({"session", "from-trace", "--out", path("x.db")}).exitCode, 2);       // no trace
        const auto help = test::runCli({"session", "--help"});
        QVERIFY(help.out.find("from-trace") != std::string::npos);
    }
};

QTEST_GUILESS_MAIN(TestCliSessionTrace)
#include "tst_cli_session_trace.moc"
