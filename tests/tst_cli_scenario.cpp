// needlesteer scenario: the paper's three experiments through the whole stack, their summaries'
// keys and figures, and every injectable fault reaching its documented safe state.
#include "support/sanitizer.hpp"
#include "support/test_support.hpp"

#include <QTemporaryDir>
#include <QtTest>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sys/stat.h>
#include <unistd.h>

using Json = nlohmann::json;

class TestCliScenario : public QObject {
    Q_OBJECT
private:
    static Json run(const std::vector<std::string>& args)
    {
        std::vector<std::string> a{"scenario"};
        a.insert(a.end(), args.begin(), args.end());
        a.push_back("--json");
        const auto r = ns::test::runCli(a);
        if (r.exitCode != 0) qWarning("stderr: %s", r.err.c_str());
        return r.exitCode == 0 ? Json::parse(r.out) : Json{};
    }
    static void checkLoopKeys(const Json& s)
    {
        for (const char* k : {"p50", "p99", "p999", "max"})
            QVERIFY(s["loop"]["period_error_us"].contains(k));
        QVERIFY(s["loop"].contains("deadline_misses"));
        QVERIFY(s["loop"]["compute_us"].contains("p99"));
        QVERIFY(s["faults"].is_array());
        QCOMPARE(s["loop"]["samples_dropped"].get<int>(), 0);
    }

private slots:
    void insertionReproducesFig14()
    {
        const Json s = run({"insertion"});
        QVERIFY(!s.is_null());
        checkLoopKeys(s);
        // Skin: a peak near its 1.6 N puncture force, then a much lower force in the gelatin.
        const double peak = s["peak_force_n"].get<double>();
        const double after = s["post_puncture_force_n"].get<double>();
        QVERIFY2(peak > 1.3 && peak < 1.8, std::to_string(peak).c_str());
        QVERIFY2(after > 0.1 && after < 0.6 * peak, std::to_string(after).c_str());
        const double depth = s["puncture_depth_mm"].get<double>();
        QVERIFY2(depth > 3 && depth < 10, std::to_string(depth).c_str());
        QVERIFY(s["final_depth_mm"].get<double>() >= 29.0);
        QVERIFY(s["faults"].empty());
        QCOMPARE(s["final_state"].get<std::string>(), std::string("insert"));
    }

    void rcmSteeringKeepsTheEntryPoint()
    {
        const Json s = run({"rcm-steering"});
        QVERIFY(!s.is_null());
        checkLoopKeys(s);
        QVERIFY2(s["rcm_drift_mm"].get<double>() <= 0.1, s.dump().c_str());
        // +-8 deg of tilt at 25 mm: the tip sweeps 2 * 25 * sin 8 deg = 7.0 mm.
        const double arc = s["tip_arc_mm"].get<double>();
        QVERIFY2(arc > 6.0 && arc < 7.5, std::to_string(arc).c_str());
    }

    void targetTrackingReachesTheAlmond()
    {
        const Json s = run({"target-tracking"});
        QVERIFY(!s.is_null());
        checkLoopKeys(s);
        QVERIFY2(s["target_reached"].get<bool>(), s.dump().c_str());
        QVERIFY2(s["final_tip_error_mm"].get<double>() <= 1.0, s.dump().c_str());
        QVERIFY(s["steps_taken"].get<int>() >= 5); // align, insert, check, steer, insert, retract
        QVERIFY(s["corrections"].get<int>() >= 1);
        // The phantom has two boundaries to rupture on this path: the skin, then the almond. The
        // console's detector reports exactly those (it reported 5 while the needle stick-slipped).
        QCOMPARE(s["phantom_punctures"].get<int>(), 2);
        QVERIFY2(s["punctures"].get<int>() == 2, s.dump().c_str());
    }

    void imageGuidedReachesTheTrueAlmondClearOfTheVessel()
    {
        // The whole chain from the phantom's CT: beads -> registration, the almond found in the
        // image -> the plan (checked against the slave and the vessel) -> the run.
        const Json s = run({"image-guided"});
        QVERIFY(!s.is_null());
        checkLoopKeys(s);
        QCOMPARE(s["scenario"].get<std::string>(), std::string("image-guided"));
        QVERIFY2(s["target_reached"].get<bool>(), s.dump().c_str());
        // Against the phantom's true almond, not the planned target.
        const double tip = s["final_tip_error_mm"].get<double>();
        QVERIFY2(tip >= 0 && tip <= 1.5, s.dump().c_str());
        QCOMPARE(s["true_target_mm"], Json::array({6.0, -4.0, -40.0}));
        QVERIFY2(s["planned_target_error_mm"].get<double>() < 0.5, s.dump().c_str()); // within a pixel
        // The tip never came closer to the true vessel's wall than the margin.
        const double margin = s["margin_mm"].get<double>();
        QCOMPARE(margin, 3.0);
        QVERIFY2(s["min_clearance_mm"].get<double>() >= margin, s.dump().c_str());
        QVERIFY2(s["path_clearance_mm"].get<double>() >= margin, s.dump().c_str());
        QVERIFY2(s["fre_mm"].get<double>() < 0.5 && s["tre_estimate_mm"].get<double>() < 0.5, s.dump().c_str());
        QCOMPARE(s["beads"].get<int>(), 6);
        // The breach warning on the true tip: never warned, never held.
        QCOMPARE(s["breach"]["warnings"].get<int>(), 0);
        QCOMPARE(s["breach"]["holds"].get<int>(), 0);
        QCOMPARE(s["breach"]["level"].get<std::string>(), std::string("clear"));
        QVERIFY(s["faults"].empty());
        // The loop's own measure (the shaft against the vessel found in the image): close to the
        // planned path's clearance, never a hold.
        const double loop = s["loop_min_clearance_mm"].get<double>();
        qInfo("loop min clearance %.3f mm, planned path %.3f mm, true tip %.3f mm", loop,
              s["path_clearance_mm"].get<double>(), s["min_clearance_mm"].get<double>());
        QVERIFY2(loop >= margin && std::abs(loop - s["path_clearance_mm"].get<double>()) < 1.0, s.dump().c_str());
        QCOMPARE(s["loop_needle_holds"].get<int>(), 0);
    }

    void imageGuidedWithAWideHoldDistanceIsHeldByTheLoop()
    {
        // The same run with the hold at 10 mm (warning 12): the path passes closer than that, so the
        // loop's supervisor holds the needle before the almond; the reason is the hold's.
        Json config = Json::parse(ns::test::readFile(ns::test::resourcePath("config/default-rig.json")));
        config["procedure"]["breach_warning_mm"] = 12;
        config["procedure"]["breach_hold_mm"] = 10;
        QTemporaryDir dir;
        const std::string path = dir.path().toStdString() + "/rig.json";
        std::ofstream(path) << config.dump();
        const Json s = run({"image-guided", "--config", path});
        QVERIFY(!s.is_null());
        QCOMPARE(s["loop_needle_holds"].get<int>(), 1);
        QVERIFY2(!s["target_reached"].get<bool>(), s.dump().c_str());
        const std::string reason = s["loop_needle_hold"]["reason"].get<std::string>();
        QVERIFY2(reason.find("needle-hold, needle ") == 0 &&
                     reason.find(" mm from the critical structure, hold at 10.00 mm") != std::string::npos,
                 reason.c_str());
        const double least = s["loop_min_clearance_mm"].get<double>();
        QVERIFY2(least <= 10.0 && least > 8.0, s.dump().c_str()); // held near there: no deeper
        QVERIFY(s["faults"].empty());                             // not a Fault: the rig kept working
    }

    void imageGuidedRefusesAPlanInsideTheMargin()
    {
        // A margin wider than the path's clearance from the vessel (about 8.9 mm): refused, exit 1.
        Json config = Json::parse(ns::test::readFile(ns::test::resourcePath("config/default-rig.json")));
        config["procedure"]["clearance_margin_mm"] = 12;
        QTemporaryDir dir;
        const std::string path = dir.path().toStdString() + "/rig.json";
        std::ofstream(path) << config.dump();
        const auto r = ns::test::runCli({"scenario", "image-guided", "--config", path, "--json"});
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(r.err.find("the plan is refused: clearance") != std::string::npos, r.err.c_str());
    }

    void handHeldStillAtTheTargetHoldsASteadyForce_data()
    {
        QTest::addColumn<QStringList>("args");
        // The whole procedure to the almond's centre, then the hand still for 10 s (issue 10: the
        // force oscillated 0-1.2 N there). And a plain insertion stopped in the almond.
        QTest::newRow("target-tracking, 10 s at the target") << QStringList{"target-tracking", "--hold", "10"};
        QTest::newRow("insertion to 40 mm (in the almond), GUI-like 30 Hz hand, 10 s")
            << QStringList{"insertion", "--depth", "40", "--handle-speed", "3", "--hand-rate", "30", "--hold", "10"};
        QTest::newRow("insertion to 20 mm (gelatin), 10 s")
            << QStringList{"insertion", "--depth", "20", "--hold", "10"};
    }
    void handHeldStillAtTheTargetHoldsASteadyForce()
    {
        QFETCH(QStringList, args);
        std::vector<std::string> a;
        for (const QString& x : args)
            a.push_back(x.toStdString());
        const Json s = run(a);
        QVERIFY(!s.is_null());
        QVERIFY2(s["faults"].empty(), s.dump().c_str());
        const Json& h = s["hold"];
        QVERIFY2(h["seconds"].get<double>() >= 9.9, s.dump().c_str());
        // Steady: the filtered needle force within 0.05 N peak to peak (before the fix 1.8 N at
        // 6-7 Hz), the needle still. The handle force keeps the damping's velocity noise: one
        // 5 um count of the handle encoder per 1 ms cycle is 5 mm/s, x 12 N s/m (0.076 N p-p).
        QVERIFY2(h["force_pp_n"].get<double>() < 0.05, h.dump().c_str());
        QVERIFY2(h["handle_force_pp_n"].get<double>() < 0.1, h.dump().c_str());
        QVERIFY2(h["depth_pp_mm"].get<double>() < 0.03, h.dump().c_str());
        if (args[0] == QStringLiteral("target-tracking")) {
            QVERIFY2(s["target_reached"].get<bool>(), s.dump().c_str());
            QCOMPARE(s["punctures"].get<int>(), 2); // nothing more counted while held
        }
    }

    void slowInsertionIntoTheAlmondHasNoSpuriousPunctures_data()
    {
        QTest::addColumn<QString>("handleSpeed");
        QTest::addColumn<QString>("handRate");
        QTest::addColumn<QString>("depth");
        QTest::addColumn<int>("punctures");
        // The GUI script's last 5 mm: the hand at 3 mm/s, stepped at its ~30 Hz timer (13 events
        // were logged there); the needle stops in the almond and is held.
        QTest::newRow("3 mm/s, 30 Hz hand, into the almond") << "3"
                                                             << "30"
                                                             << "42" << 2;
        QTest::newRow("3 mm/s, every cycle, into the almond") << "3"
                                                              << "0"
                                                              << "42" << 2;
        QTest::newRow("3 mm/s, 30 Hz hand, pressing the almond") << "3"
                                                                 << "30"
                                                                 << "37" << 1;
        QTest::newRow("10 mm/s, into the almond") << "10"
                                                  << "0"
                                                  << "42" << 2;
    }
    void slowInsertionIntoTheAlmondHasNoSpuriousPunctures()
    {
        if (ns::test::kThreadSanitizer) QSKIP("a long run: beyond the time limit under ThreadSanitizer's slowdown");
        QFETCH(QString, handleSpeed);
        QFETCH(QString, handRate);
        QFETCH(QString, depth);
        QFETCH(int, punctures);
        const Json s = run({"insertion", "--handle-speed", handleSpeed.toStdString(), "--hand-rate",
                            handRate.toStdString(), "--depth", depth.toStdString()});
        QVERIFY(!s.is_null());
        QVERIFY(s["faults"].empty());
        QCOMPARE(s["phantom_punctures"].get<int>(), punctures);
        QVERIFY2(s["punctures"].get<int>() == punctures, s.dump().c_str());
        QVERIFY(s["final_depth_mm"].get<double>() >= depth.toDouble() - 0.5);
    }

    void everyInjectedFaultReachesTheSafeState_data()
    {
        QTest::addColumn<QString>("scenario");
        QTest::addColumn<QString>("inject");
        QTest::addColumn<QString>("kind");
        QTest::addColumn<QString>("reaction");
        QTest::newRow("heartbeat") << "insertion"
                                   << "heartbeat-loss:slave-leg-2@1.5"
                                   << "heartbeat-lost"
                                   << "slave hold";
        QTest::newRow("frame-loss") << "insertion"
                                    << "frame-loss:30@1.5"
                                    << "pdo-stale"
                                    << "needle hold";
        QTest::newRow("bus-off") << "insertion"
                                 << "bus-off:slave@1.5"
                                 << "bus-off"
                                 << "needle quick stop";
        QTest::newRow("encoder-stuck") << "rcm-steering"
                                       << "encoder-stuck:2@8"
                                       << "encoder-inconsistency"
                                       << "master torque off";
        QTest::newRow("encoder-jump") << "insertion"
                                      << "encoder-jump:3:5@1.5"
                                      << "encoder-inconsistency"
                                      << "handle force ramped to zero";
        QTest::newRow("force-overload") << "insertion"
                                        << "force-overload@1.5"
                                        << "force-sensor-overload"
                                        << "needle hold";
        QTest::newRow("force-nan") << "insertion"
                                   << "force-nan@1.5"
                                   << "force-sensor-fault"
                                   << "needle hold";
        QTest::newRow("drive-fault") << "insertion"
                                     << "drive-fault:needle-drive@1.5"
                                     << "drive-fault"
                                     << "needle quick stop";
        QTest::newRow("loop-stall") << "insertion"
                                    << "loop-stall:50@1.5"
                                    << "loop-overrun-streak"
                                    << "needle hold";
    }
    void everyInjectedFaultReachesTheSafeState()
    {
        QFETCH(QString, scenario);
        QFETCH(QString, inject);
        QFETCH(QString, kind);
        QFETCH(QString, reaction);
        const Json s = run({scenario.toStdString(), "--inject", inject.toStdString()});
        QVERIFY(!s.is_null());
        QCOMPARE(s["final_state"].get<std::string>(), std::string("fault"));
        bool found = false;
        for (const auto& f : s["faults"]) {
            if (f["kind"].get<std::string>() != kind.toStdString()) continue;
            found = true;
            QVERIFY2(f["reaction"].get<std::string>().find(reaction.toStdString()) != std::string::npos,
                     f.dump().c_str());
            QVERIFY2(f["reaction_cycles"].get<int>() <= 2, f.dump().c_str());
            QVERIFY(f["detected_at_s"].get<double>() >= 1.5);
        }
        QVERIFY2(found, s["faults"].dump().c_str());
    }

    void badOptionsAreRefused()
    {
        auto r = ns::test::runCli({"scenario", "nonsense"});
        QCOMPARE(r.exitCode, 2);
        QVERIFY(r.err.find("unknown scenario 'nonsense'") != std::string::npos);
        r = ns::test::runCli({"scenario", "insertion", "--inject", "warp-core-breach@1"});
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(r.err.find("warp-core-breach") != std::string::npos, r.err.c_str());
        r = ns::test::runCli({"scenario", "insertion", "--speed", "9"});
        QCOMPARE(r.exitCode, 2);
        QVERIFY(r.err.find("--speed") != std::string::npos);
    }

    void faultBeforeEngageEndsTheRun_data()
    {
        QTest::addColumn<QString>("inject");
        QTest::addColumn<QString>("kind");
        QTest::newRow("heartbeat") << "heartbeat-loss:slave-leg-1@0.1"
                                   << "heartbeat-lost";
        QTest::newRow("at-zero") << "drive-fault:needle-drive@0"
                                 << "drive-fault";
    }
    void faultBeforeEngageEndsTheRun()
    {
        // Issue 14.2: the operator never gets to engage; the run used to go on forever (the
        // script's "not aligned" branch returned before the end checks).
        QFETCH(QString, inject);
        QFETCH(QString, kind);
        const auto r =
            ns::test::runCli({"scenario", "insertion", "--json", "--inject", inject.toStdString()}, {}, 30000);
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        const Json s = Json::parse(r.out);
        QCOMPARE(s["final_state"].get<std::string>(), std::string("fault"));
        QVERIFY2(s["sim_time_s"].get<double>() < 5.0, s.dump().c_str());
        bool found = false;
        for (const auto& f : s["faults"])
            found = found || f["kind"].get<std::string>() == kind.toStdString();
        QVERIFY2(found, s["faults"].dump().c_str());
    }

    void outputsNeverDestroyInputs()
    {
        // Audit A1/A2 (issues 14, 16): --session replaced any existing file without a word (its
        // own --config, a FIFO: now a 114 KB regular file), --trace replaced its own --config.
        QTemporaryDir dir;
        const auto path = [&](const char* name) { return dir.filePath(QString::fromLatin1(name)).toStdString(); };
        const std::string cfg = path("cfg.json");
        const std::string text = ns::test::readFile(ns::test::resourcePath("config/default-rig.json"));
        std::ofstream(cfg) << text;
        QVERIFY(::symlink(cfg.c_str(), path("link.json").c_str()) == 0);
        QVERIFY(::link(cfg.c_str(), path("hard.json").c_str()) == 0);
        const auto scenario = [&](std::vector<std::string> extra) {
            std::vector<std::string> a{
                "scenario", "insertion", "--json", "--config", cfg, "--inject", "drive-fault:needle-drive@0"};
            a.insert(a.end(), extra.begin(), extra.end());
            return ns::test::runCli(a, {}, 30000);
        };
        const auto refused = [&](const std::vector<std::string>& extra, const char* why) {
            const auto r = scenario(extra);
            QVERIFY2(r.exitCode == 1 && r.err.find(why) != std::string::npos, (r.err + " / " + why).c_str());
            QCOMPARE(ns::test::readFile(cfg), text);
        };
        for (const char* o : {"--session", "--trace"}) {
            refused({o, cfg}, "names the input");
            refused({o, cfg, "--overwrite"}, "names the input");
            refused({o, path("link.json"), "--overwrite"}, "names the input");
            refused({o, path("hard.json"), "--overwrite"}, "names the input");
        }
        refused({"--session", path("s.nss"), "--trace", path("s.nss")}, "name the same file");
        const std::string old = path("old.nss");
        std::ofstream(old) << "an older recording";
        refused({"--session", old}, "give --overwrite");
        refused({"--trace", old}, "give --overwrite");
        QCOMPARE(ns::test::readFile(old), std::string("an older recording"));
        const std::string fifo = path("f.fifo");
        QCOMPARE(::mkfifo(fifo.c_str(), 0600), 0);
        refused({"--session", fifo, "--overwrite"}, "named pipe");
        refused({"--session", dir.path().toStdString(), "--overwrite"}, "a directory");
        struct stat st {};
        QVERIFY(::stat(fifo.c_str(), &st) == 0 && S_ISFIFO(st.st_mode));
        // With --overwrite an existing recording is replaced.
        const auto r = scenario({"--session", old, "--overwrite"});
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        QCOMPARE(ns::test::readFile(old).substr(0, 15), std::string("SQLite format 3"));
    }

    void injectionAfterTheEndSaysItNeverFired()
    {
        // Issue 16: `--inject force-nan@59` on a run that ends earlier: exit 0, no fault, no word.
        const auto r = ns::test::runCli(
            {"scenario", "insertion", "--json", "--inject", "force-nan@59", "--inject", "drive-fault:needle-drive@0"},
            {}, 30000);
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        QVERIFY2(r.err.find("--inject 'force-nan@59' never fired") != std::string::npos, r.err.c_str());
        QVERIFY2(r.err.find("drive-fault:needle-drive@0") == std::string::npos, r.err.c_str());
        const Json s = Json::parse(r.out);
        QCOMPARE(s["injections"].size(), std::size_t{2});
        QCOMPARE(s["injections"][0]["spec"].get<std::string>(), std::string("force-nan@59"));
        QCOMPARE(s["injections"][0]["at_s"].get<double>(), 59.0);
        QCOMPARE(s["injections"][0]["fired"].get<bool>(), false);
        QCOMPARE(s["injections"][1]["fired"].get<bool>(), true);
    }

    void encoderStuckAtRestIsFoundAtEngage()
    {
        // Issue 14.13: stuck at 0.2 s, before the operator engages (the master at rest), it was
        // never found in a whole target-tracking run. The engage probe's torque pulse names the
        // chain within its 30 ms window (chain 2: the second window).
        const Json s = run({"target-tracking", "--inject", "encoder-stuck:2@0.2"});
        QVERIFY(!s.is_null());
        bool found = false;
        for (const auto& f : s["faults"]) {
            if (f["kind"].get<std::string>() != "encoder-stuck" || f["node"] != "master-joint-2") continue;
            found = true;
            QVERIFY2(f["reaction"].get<std::string>().find("master torque off") != std::string::npos, f.dump().c_str());
            qInfo("stuck at 0.2 s, found at %.3f s", f["detected_at_s"].get<double>());
        }
        QVERIFY2(found, s["faults"].dump().c_str());
        QCOMPARE(s["final_state"].get<std::string>(), std::string("fault"));
    }

    void malformedOptionsAreRefusedByName_data()
    {
        // Issues 14.3 and 16: each must exit 2 before the run with the option, the token and why.
        QTest::addColumn<QStringList>("args");
        QTest::addColumn<QString>("message");
        const auto row = [](const char* name, QStringList a, const char* m) { QTest::newRow(name) << a << m; };
        row("stall-abc", {"--inject", "loop-stall:abc@1"},
            "--inject 'loop-stall:abc@1': the stall (ms) 'abc' is not a number");
        row("stall-negative", {"--inject", "loop-stall:-5@1"}, "the stall (ms) '-5' is out of range [0, 5000]");
        row("stall-huge", {"--inject", "loop-stall:1e9@1"}, "the stall (ms) '1e9' is out of range [0, 5000]");
        row("stall-nan", {"--inject", "loop-stall:nan@1"}, "the stall (ms) 'nan' is not finite");
        row("stall-inf", {"--inject", "loop-stall:inf@1"}, "the stall (ms) 'inf' is not finite");
        row("stall-zero", {"--inject", "loop-stall:0@1"}, "the stall must be longer than 0 ms");
        row("at-inf", {"--inject", "force-nan@inf"}, "the time (seconds) 'inf' is not finite");
        row("at-huge", {"--inject", "force-nan@1e9"}, "the time (seconds) '1e9' is out of range [0, 60]");
        row("at-suffix", {"--inject", "force-nan@1.5xyz"}, "'1.5xyz' is not a number (stray characters after it)");
        row("at-hex", {"--inject", "force-nan@0x2"}, "'0x2' is hexadecimal (decimal only)");
        row("at-comma", {"--inject", "force-nan@1,5"}, "'1,5' has a decimal comma");
        row("no-at", {"--inject", "force-nan"}, "expected KIND[:ARG]@SECONDS");
        row("jump-huge", {"--inject", "encoder-jump:1:5898239.7@1"},
            "angle (degrees) '5898239.7' is out of range [-360, 360]");
        row("chain", {"--inject", "encoder-stuck:5@1"}, "chain '5' is out of range [1, 4]");
        row("node", {"--inject", "heartbeat-loss:010@1"}, "node '010' is not a node of the configuration");
        row("loss", {"--inject", "frame-loss:101@1"}, "loss (percent) '101' is out of range [0, 100]");
        row("seed-negative", {"--seed", "-1"}, "--seed: '-1' is negative");
        row("seed-abc", {"--seed", "abc"}, "--seed: 'abc' is not a whole number");
        row("speed-suffix", {"--speed", "1abc"}, "--speed: '1abc' is not a number (stray characters after it)");
        row("speed-zero", {"--speed", "0"}, "--speed: 0 is out of range (0, 4]");
        row("depth-letter-o", {"--depth", "3O"}, "--depth: '3O' is not a number (stray characters after it)");
        row("escaped", {"--depth", "3\x1b[31m"}, "--depth: '3\\x1b[31m'");
    }
    void malformedOptionsAreRefusedByName()
    {
        QFETCH(QStringList, args);
        QFETCH(QString, message);
        std::vector<std::string> a{"scenario", "insertion"};
        for (const QString& x : args)
            a.push_back(x.toStdString());
        const auto r = ns::test::runCli(a, {}, 20000);
        QVERIFY2(r.exitCode == 2, (std::to_string(r.exitCode) + " " + r.err).c_str());
        QVERIFY2(r.err.find(message.toStdString()) != std::string::npos, r.err.c_str());
        QVERIFY(r.err.find('\x1b') == std::string::npos); // nothing reaches the terminal raw
    }

    void realTimePacedRunReportsPeriodError()
    {
        if (ns::test::kThreadSanitizer) QSKIP("real-time paced: not under ThreadSanitizer's slowdown");
        // --speed 4: 4 kHz real-time pacing of the 1 kHz simulated rig; the period error is measured.
        const Json s = run({"insertion", "--speed", "4"});
        QVERIFY(!s.is_null());
        QCOMPARE(s["time_mode"].get<std::string>(), std::string("real-time"));
        QVERIFY(s["loop"]["period_error_us"]["max"].get<double>() > 0);
        QVERIFY(s["peak_force_n"].get<double>() > 1.3);
    }
};

QTEST_GUILESS_MAIN(TestCliScenario)
#include "tst_cli_scenario.moc"
