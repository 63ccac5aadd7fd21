// needlesteer rig-sim and rig-check: the simulated rig as its own process on the loopback
// transport, booted from another process as the console would; the in-process variant on
// virtual buses; a node that does not answer named by rig-check; usage errors.
#include "support/rig_sim_process.hpp"
#include "support/test_support.hpp"

#include <QProcess>
#include <QTemporaryDir>
#include <QtTest>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sys/stat.h>

using ns::test::RigSimProcess;
using ns::test::runCli;

namespace {

nlohmann::json lastJsonLine(const std::string& out)
{
    std::string last;
    std::size_t start = 0;
    while (start < out.size()) {
        auto end = out.find('\n', start);
        if (end == std::string::npos) end = out.size();
        if (end > start) last = out.substr(start, end - start);
        start = end + 1;
    }
    return nlohmann::json::parse(last);
}

/// The default configuration with edits, written to dir/name; returns the path.
std::string writeConfig(const QTemporaryDir& dir, const std::string& name,
                        const std::function<void(nlohmann::json&)>& edit)
{
    auto config = nlohmann::json::parse(ns::test::readFile(ns::test::resourcePath("config/default-rig.json")));
    edit(config);
    const std::string path = dir.path().toStdString() + "/" + name;
    std::ofstream f(path);
    f << config.dump(2);
    return path;
}

} // namespace

class TestCliRig : public QObject {
    Q_OBJECT
private slots:
    void rigSimTracesEveryFrameInCandumpFormat()
    {
        QTemporaryDir dir;
        QVERIFY(dir.isValid());
        const std::string config =
            writeConfig(dir, "rig.json", [](nlohmann::json& j) { j["can"]["heartbeat_timeout_factor"] = 10; });
        const QString trace = dir.filePath("rig.log");
        {
            RigSimProcess sim(dir.path(), {"--config", QString::fromStdString(config), "--trace", trace});
            QVERIFY(sim.ready());
            const auto r = runCli(
                {"rig-check", "--bus-dir", dir.path().toStdString(), "--hold", "0.2", "--config", config}, {}, 20000);
            QVERIFY2(r.exitCode == 0, (r.err + r.out).c_str());
            sim.stop();
        }
        // Bus 0 (master) in rig.log, bus 1 (slave) in rig.slave.log: the NMT commands the console
        // sent were received ("R"), the boot-up heartbeats of the nodes sent ("T").
        for (const QString& f : {trace, dir.filePath("rig.slave.log")}) {
            QFile file(f);
            QVERIFY2(file.open(QIODevice::ReadOnly), qPrintable(f));
            const QByteArray text = file.readAll();
            QVERIFY2(text.contains(" 000#"), qPrintable(f + ": no NMT frame"));
            QVERIFY2(text.contains("#00 T"), qPrintable(f + ": no boot-up heartbeat sent"));
            QVERIFY(text.count('\n') > 100);
        }
        const auto refused = runCli({"rig-sim", "--in-process", "--trace", "x.log"});
        QCOMPARE(refused.exitCode, 2);
        QVERIFY(refused.err.find("scenario NAME --trace") != std::string::npos);
    }

    void rigCheckBootsTheSimulatedRigInAnotherProcess()
    {
        QTemporaryDir dir;
        QVERIFY(dir.isValid());
        // Two processes on a shared, loaded machine: heartbeat timeouts of 10 periods instead of 3,
        // so that a scheduling hiccup of either process is not taken for a dead node or console.
        const std::string config =
            writeConfig(dir, "rig.json", [](nlohmann::json& j) { j["can"]["heartbeat_timeout_factor"] = 10; });
        RigSimProcess sim(dir.path(), {"--config", QString::fromStdString(config)});
        QVERIFY(sim.ready());
        const auto r = runCli({"rig-check", "--bus-dir", dir.path().toStdString(), "--hold", "0.3", "--config", config},
                              {}, 20000);
        QVERIFY2(r.exitCode == 0, (r.err + r.out).c_str());
        const auto j = lastJsonLine(r.out);
        QCOMPARE(j["event"].get<std::string>(), std::string("checked"));
        QVERIFY(j["ok"].get<bool>());
        QCOMPARE(j["nodes"].size(), std::size_t{11});
        for (const auto& n : j["nodes"]) {
            QCOMPARE(n["nmt"].get<std::string>(), std::string("operational"));
            QCOMPARE(n["drive"].get<std::string>(), std::string("operation-enabled"));
            QVERIFY(n["heartbeat_ok"].get<bool>());
        }
        // The home pose: four equal legs, the master's home encoder angles (10.04 and 169.96 deg).
        QVERIFY(std::abs(j["leg_lengths_mm"][0].get<double>() - j["leg_lengths_mm"][3].get<double>()) < 0.002);
        QVERIFY(std::abs(j["master_joints_deg"][0].get<double>() - 10.04) < 0.01);
        QVERIFY(std::abs(j["master_joints_deg"][1].get<double>() - 169.96) < 0.01);
        QCOMPARE(j["statistics"]["boot_attempts"].get<int>(), 1);
        // rig-sim saw the console leave: its drives are switched off again, the nodes pre-operational.
        const auto out = sim.stop();
        const auto summary = lastJsonLine(out);
        QCOMPARE(summary["event"].get<std::string>(), std::string("stopped"));
        for (const auto& n : summary["nodes"]) {
            QVERIFY2(n["nmt"].get<std::string>() == "pre-operational", n.dump().c_str());
            QVERIFY(n["sdo_requests"].get<int>() >= 3);
        }
    }

    void rigCheckNamesANodeThatDoesNotAnswer()
    {
        QTemporaryDir dir;
        RigSimProcess sim(dir.path(), {"--fault", "sdo-ignore:slave-leg-3:0x6060"});
        QVERIFY(sim.ready());
        const auto r = runCli({"rig-check", "--bus-dir", dir.path().toStdString()}, {}, 20000);
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(r.err.find("node 0x13 (slave-leg-3) did not answer SDO 0x6060:00 (modes of operation) within 50 ms") !=
                     std::string::npos,
                 r.err.c_str());
        QVERIFY2(r.err.find("after 4 attempts") != std::string::npos, r.err.c_str());
    }

    void rigCheckWithoutARig()
    {
        // Nobody on the buses: every node is missing; a short boot timeout, one retry.
        QTemporaryDir dir;
        const std::string path = writeConfig(dir, "rig.json", [](nlohmann::json& j) {
            j["can"]["boot_timeout_ms"] = 200;
            j["can"]["boot_retries"] = 1;
        });
        const auto r = runCli({"rig-check", "--bus-dir", dir.path().toStdString(), "--config", path}, {}, 30000);
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(r.err.find("boot failed after 2 attempts: node 0x01 (master-joint-1) did not send its boot-up "
                            "message within 200 ms") != std::string::npos,
                 r.err.c_str());
    }

    void inProcessRigSim()
    {
        const auto r = runCli(
            {"rig-sim", "--in-process", "--duration", "0.3", "--fault", "drive-fault:needle-drive@0.1"}, {}, 20000);
        QCOMPARE(r.exitCode, 1); // a drive ended in fault
        const auto j = lastJsonLine(r.out);
        QCOMPARE(j["mode"].get<std::string>(), std::string("in-process"));
        QVERIFY(r.out.find("\"event\":\"fault\"") != std::string::npos);
        bool sawFault = false;
        for (const auto& n : j["nodes"]) {
            if (n["node"] == "needle-drive") {
                sawFault = n["drive"] == "fault" && n["emcy_code"] == 0x2310;
            } else {
                QCOMPARE(n["drive"].get<std::string>(), std::string("operation-enabled"));
            }
        }
        QVERIFY(sawFault);
        const auto ok = runCli({"rig-sim", "--in-process", "--duration", "0.2"}, {}, 20000);
        QVERIFY2(ok.exitCode == 0, ok.err.c_str());
    }

    void operatorScriptMustBeARegularFile()
    {
        // Audit A4: a FIFO as --operator hung the run (the open waited for a writer); a directory
        // was accepted as an empty script.
        QTemporaryDir dir;
        const std::string fifo = dir.filePath("op.fifo").toStdString();
        QCOMPARE(::mkfifo(fifo.c_str(), 0600), 0);
        auto r = runCli({"rig-sim", "--in-process", "--duration", "0.1", "--operator", fifo}, {}, 20000);
        QVERIFY2(r.exitCode != 0 && r.err.find("named pipe (FIFO)") != std::string::npos, r.err.c_str());
        r = runCli({"rig-sim", "--in-process", "--duration", "0.1", "--operator", dir.path().toStdString()}, {}, 20000);
        QVERIFY2(r.exitCode != 0 && r.err.find("a directory") != std::string::npos, r.err.c_str());
        QVERIFY2(r.out.find("stopped") == std::string::npos, r.out.c_str());
    }

    void usageErrors()
    {
        auto r = runCli({"rig-sim", "--in-process", "--fault", "explode"});
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(r.err.find("unknown fault 'explode'") != std::string::npos, r.err.c_str());
        // Parsed when the run starts, not when its time comes: a fault due after the run ends is
        // refused all the same, and nothing ran (no "ready", no "stopped").
        r = runCli({"rig-sim", "--in-process", "--duration", "0.1", "--fault", "frame-loss:150@5"});
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(r.err.find("frame-loss:150") != std::string::npos && r.err.find("[0, 100]") != std::string::npos,
                 r.err.c_str());
        QVERIFY2(r.out.find("stopped") == std::string::npos, r.out.c_str());
        r = runCli({"rig-sim", "--duration", "-1"});
        QCOMPARE(r.exitCode, 2);
        r = runCli({"rig-check", "--bogus"});
        QCOMPARE(r.exitCode, 2);
        r = runCli({"rig-sim", "--help"});
        QCOMPARE(r.exitCode, 0);
        QVERIFY(r.out.find("--in-process") != std::string::npos);
    }
};

QTEST_GUILESS_MAIN(TestCliRig)
#include "tst_cli_rig.moc"
