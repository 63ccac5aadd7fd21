// needlesteer scenario: the paper's three experiments through the whole stack, their summaries'
// keys and figures, and every injectable fault reaching its documented safe state.
#include "support/test_support.hpp"

#include <QtTest>
#include <nlohmann/json.hpp>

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

    void realTimePacedRunReportsPeriodError()
    {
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
