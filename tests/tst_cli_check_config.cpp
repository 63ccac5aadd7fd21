// `needlesteer check-config`: exit codes, the refusal message naming bus and load, --period-us,
// --json, and configuration errors naming the field.
#include "core/config/json_reader.hpp"
#include "support/test_support.hpp"

#include <QTemporaryDir>
#include <QtTest>
#include <fstream>

using namespace ns;
using test::runCli;

class TestCliCheckConfig : public QObject {
    Q_OBJECT
    QTemporaryDir tmp_;
    static std::string cfg(const char* name) { return test::resourcePath(std::string("config/") + name); }

private slots:
    void defaultProfileAccepted()
    {
        const auto r = runCli({"check-config"});
        QCOMPARE(r.exitCode, 0);
        QVERIFY2(r.out.find("bus 'master' (CAN FD, 1 Mbit/s / 5 Mbit/s data), 5 nodes: load 60.4 %") !=
                     std::string::npos,
                 r.out.c_str());
        QVERIFY2(r.out.find("bus 'slave' (CAN FD, 1 Mbit/s / 5 Mbit/s data), 6 nodes: load 66.0 %") !=
                     std::string::npos,
                 r.out.c_str());
        QVERIFY(r.out.find("configuration accepted") != std::string::npos);
        QCOMPARE(r.err, std::string());
        const auto explicitPeriod =
            runCli({"check-config", "--config", cfg("default-rig.json"), "--period-us", "1000"});
        QCOMPARE(explicitPeriod.exitCode, 0);
    }
    void classicProfileAtTwoMillisecondsAccepted()
    {
        auto r = runCli({"check-config", "--config", cfg("classic-can-rig.json")});
        QCOMPARE(r.exitCode, 0);
        QVERIFY2(r.out.find("bus 'slave' (classic CAN, 1 Mbit/s), 6 nodes: load 68.6 %") != std::string::npos,
                 r.out.c_str());
        r = runCli({"check-config", "--config", cfg("classic-can-rig.json"), "--period-us", "2000"});
        QCOMPARE(r.exitCode, 0);
    }
    void classicProfileAtOneMillisecondRefused()
    {
        const auto r = runCli({"check-config", "--config", cfg("classic-can-rig.json"), "--period-us", "1000"});
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(
            r.err.find("needlesteer check-config: bus 'slave' load 134.6 % exceeds 80 % (by 54.6 points) at period "
                       "1000 us; it fits from a period of 1706 us") != std::string::npos,
            r.err.c_str());
        QVERIFY2(r.err.find("bus 'master' load 122.8 % exceeds 80 %") != std::string::npos, r.err.c_str());
        QVERIFY(r.out.find("configuration refused") != std::string::npos);
    }
    void defaultProfileTooFast()
    {
        // master fits from 748 µs (581 / (0.8 - 0.02275)), slave from 819 µs.
        auto r = runCli({"check-config", "--period-us", "800"});
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(r.err.find("bus 'slave' load") != std::string::npos, r.err.c_str());
        QVERIFY(r.err.find("bus 'master'") == std::string::npos);
        r = runCli({"check-config", "--period-us", "820"});
        QCOMPARE(r.exitCode, 0);
    }
    void jsonOutput()
    {
        const auto r =
            runCli({"check-config", "--config", cfg("classic-can-rig.json"), "--period-us", "1000", "--json"});
        QCOMPARE(r.exitCode, 1);
        const Json j = Json::parse(r.out);
        QCOMPARE(j["ok"].get<bool>(), false);
        QCOMPARE(j["period_us"].get<double>(), 1000.0);
        QCOMPARE(j["configured_period_us"].get<double>(), 2000.0);
        QCOMPARE(j["limit_percent"].get<double>(), 80.0);
        QCOMPARE(j["buses"].size(), std::size_t(2));
        const Json& slave = j["buses"][1];
        QCOMPARE(slave["name"].get<std::string>(), std::string("slave"));
        QCOMPARE(slave["load_percent"].get<double>(), 134.6);
        QCOMPARE(slave["busy_us_per_cycle"].get<double>(), 1346.0);
        QCOMPARE(slave["ok"].get<bool>(), false);
        QCOMPARE(slave["fd"].get<bool>(), false);
        QCOMPARE(slave["items"][1]["what"].get<std::string>(), std::string("RPDO"));
        QCOMPARE(slave["items"][1]["frame_time_us"].get<double>(), 115.0);

        const auto ok = runCli({"check-config", "--json"});
        QCOMPARE(ok.exitCode, 0);
        const Json k = Json::parse(ok.out);
        QVERIFY(k["ok"].get<bool>());
        QCOMPARE(k["buses"][0]["load_percent"].get<double>(), 60.375);
        QCOMPARE(k["buses"][1]["items"][1]["frame_time_us"].get<double>(), 52.6);
    }
    void invalidConfigurationNamesTheField()
    {
        Json root = parseJsonText(test::readFile(cfg("default-rig.json")), "default").value();
        root["can"]["nodes"][7]["id"] = "0x11";
        const std::string path = tmp_.filePath("dup.json").toStdString();
        std::ofstream(path) << root.dump(2);
        auto r = runCli({"check-config", "--config", path});
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(
            r.err.find("invalid configuration: can.nodes[7].id: node id 0x11 is already used by \"slave-leg-1\"") !=
                std::string::npos,
            r.err.c_str());
        r = runCli({"check-config", "--config", path, "--json"});
        QCOMPARE(r.exitCode, 1);
        const Json j = Json::parse(r.out);
        QCOMPARE(j["error"]["field"].get<std::string>(), std::string("can.nodes[7].id"));

        r = runCli({"check-config", "--config", tmp_.filePath("missing.json").toStdString()});
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(r.err.find("cannot open the configuration file") != std::string::npos, r.err.c_str());
    }
    void usageErrors()
    {
        auto r = runCli({"check-config", "--period-us", "fast"});
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(r.err.find("--period-us: 'fast' is not an integer number of microseconds in [100, 100000]") !=
                     std::string::npos,
                 r.err.c_str());
        r = runCli({"check-config", "--period-us", "50"});
        QCOMPARE(r.exitCode, 2);
        r = runCli({"check-config", "--bogus"});
        QCOMPARE(r.exitCode, 2);
        QVERIFY(r.err.find("unknown option '--bogus'") != std::string::npos);
        r = runCli({"check-config", "--help"});
        QCOMPARE(r.exitCode, 0);
        QVERIFY(r.out.find("--period-us") != std::string::npos);
    }
};

QTEST_GUILESS_MAIN(TestCliCheckConfig)
#include "tst_cli_check_config.moc"
