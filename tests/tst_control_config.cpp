// The control sections of the rig configuration: defaults, the shipped file, and refusals that
// name the field (unknown keys, ranges, units, cross-section consistency).
#include "core/config/control_config.hpp"
#include "support/test_support.hpp"

#include <QtTest>

using namespace ns;

class TestControlConfig : public QObject {
    Q_OBJECT
private:
    static std::string errorOf(const Json& root)
    {
        try {
            ControlConfig::fromJson(root);
        } catch (const ConfigError& e) {
            return e.what();
        }
        return {};
    }
    static Json shipped()
    {
        return parseJsonText(test::readFile(test::resourcePath("config/default-rig.json")), "rig").value();
    }
    static void expectError(const Json& root, const std::string& field, const std::string& words)
    {
        const std::string msg = errorOf(root);
        QVERIFY2(msg.rfind(field + ":", 0) == 0, msg.c_str());
        QVERIFY2(msg.find(words) != std::string::npos, msg.c_str());
    }
private slots:
    void shippedFileGivesTheDocumentedDefaults()
    {
        const ControlConfig c = ControlConfig::fromJson(shipped());
        QCOMPARE(c.loop.rateHz, 1000.0);
        QCOMPARE(c.loop.spinMargin, 0.0);
        QVERIFY(c.loop.realTime.schedFifo && c.loop.realTime.lockMemory);
        QCOMPARE(c.loop.threadOptions().period(), 1e-3);
        QCOMPARE(c.teleop.orientationScale, 2.0);
        QCOMPARE(c.teleop.insertionScale, 2.0);
        QVERIFY(std::abs(c.teleop.engageTolerance - deg2rad(5)) < 1e-15);
        QVERIFY(std::abs(c.teleop.insertionRate - 0.010) < 1e-15);
        QCOMPARE(c.force.path.cutoffHz, 30.0);
        QCOMPARE(c.force.path.scale, 1.0);
        QCOMPARE(c.force.path.handleSaturation, 5.0);
        QCOMPARE(c.force.path.rateLimit, 200.0);
        QCOMPARE(c.force.path.damping, 12.0);
        QVERIFY(std::abs(c.force.designSkinStiffness - 1420) < 1e-9);
        QCOMPARE(c.safety.forceLimit, 8.0);
        QVERIFY(std::abs(c.safety.residualLimit - deg2rad(0.1)) < 1e-15);
        QVERIFY(std::abs(c.safety.trackingErrorLimit - 0.002) < 1e-15);
        QCOMPARE(c.safety.overrunStreak, 5u);
        for (bool m : c.safety.monitored)
            QVERIFY(m);
        QVERIFY(std::abs(c.procedure.steps.targetTolerance - 0.001) < 1e-15);
        QVERIFY(std::abs(c.procedure.puncture.window - 0.020) < 1e-15);
        QCOMPARE(c.procedure.steps.needleStroke, 0.080); // from the slave section
        QVERIFY(std::abs(c.procedure.insertion.speed - 0.002) < 1e-15);
        // The file's values are the compiled-in defaults: an empty root gives the same.
        const ControlConfig d = ControlConfig::fromJson(Json::object());
        QCOMPARE(d.force.path.damping, c.force.path.damping);
        QCOMPARE(d.haptics.holdStiffness, c.haptics.holdStiffness);
        QCOMPARE(d.procedure.insertion.holdMargin, c.procedure.insertion.holdMargin);
        QCOMPARE(d.safety.handleRampRate, c.safety.handleRampRate);
    }
    void unknownKeysAndWrongUnitsAreNamed()
    {
        Json j = shipped();
        j["force"].erase("cutoff_hz");
        j["force"]["cutoff_khz"] = 0.03;
        expectError(j, "force.cutoff_khz", "did you mean \"cutoff_hz\"");
        j = shipped();
        j["teleop"]["haptics"]["hold_stiffnes_nm_per_rad"] = 1;
        expectError(j, "teleop.haptics.hold_stiffnes_nm_per_rad", "unknown key");
        j = shipped();
        j["loop"]["sched_fifo"] = "yes";
        expectError(j, "loop.sched_fifo", "true or false");
    }
    void rangesAreNamed()
    {
        Json j = shipped();
        j["loop"]["rate_hz"] = 5000;
        expectError(j, "loop.rate_hz", "out of range [1, 4000]");
        j = shipped();
        j["loop"]["spin_margin_us"] = 1000;
        expectError(j, "loop.spin_margin_us", "below the period");
        j = shipped();
        j["safety"]["force_limit_n"] = -1;
        expectError(j, "safety.force_limit_n", "out of range");
        j = shipped();
        j["teleop"]["steer_rate_deg_per_s"] = 60;
        expectError(j, "teleop.steer_rate_deg_per_s", "align_rate_deg_per_s");
        j = shipped();
        j["procedure"]["puncture"]["drop_fraction"] = 1.5;
        expectError(j, "procedure.puncture.drop_fraction", "out of range [0, 1]");
    }
    void crossSectionChecks()
    {
        Json j = shipped();
        j["force"]["damping_n_s_per_m"] = 1.0;
        expectError(j, "force.damping_n_s_per_m", "below the stability bound");
        j = shipped();
        j["loop"]["rate_hz"] = 100;
        j["can"]["period_us"] = 10000;
        j["force"]["cutoff_hz"] = 60;
        expectError(j, "force.cutoff_hz", "half the loop rate");
        j = shipped();
        j["loop"]["rate_hz"] = 500; // can.period_us stays 1000
        expectError(j, "loop.rate_hz", "can.period_us");
        j["can"]["period_us"] = 2000; // the classic-CAN profile
        QVERIFY(errorOf(j).empty());
        j = shipped();
        j["procedure"]["force_controlled_insertion"]["force_limit_n"] = 9;
        expectError(j, "procedure.force_controlled_insertion.force_limit_n", "safety.force_limit_n");
    }
    void watchdogAgainstThePeriodAndTheDrivesTimeout()
    {
        // Issue 14.12: the watchdog limit (safety.loop_watchdog_ms, default 30) and the drives'
        // own timeout on the console's heartbeat (factor x console_heartbeat_ms), which must not
        // be longer than what the console tolerates.
        const ControlConfig c = ControlConfig::fromJson(shipped());
        QCOMPARE(c.safety.watchdogLimit, 0.100); // default-rig.json (the simulated rig on a VM); 30 ms without the key
        QCOMPARE(ControlConfig::fromJson(Json::object()).safety.watchdogLimit, 0.030);
        QVERIFY(std::abs(c.safety.frozenEncoderLimit - deg2rad(0.1)) < 1e-15);
        Json j = shipped();
        j["safety"]["loop_watchdog_ms"] = 25; // the drives wait 3 x 10 ms = 30 ms
        expectError(j, "can.console_heartbeat_ms",
                    "3 x 10 = 30 ms, longer than the console's watchdog "
                    "safety.loop_watchdog_ms (25 ms)");
        j["can"]["console_heartbeat_ms"] = 8; // 24 ms: fine
        QVERIFY2(errorOf(j).empty(), errorOf(j).c_str());
        j = shipped();
        j["safety"]["loop_watchdog_ms"] = 1.5;
        expectError(j, "safety.loop_watchdog_ms", "shorter than two control periods (2 ms)");
        j["safety"]["loop_watchdog_ms"] = 5000;
        expectError(j, "safety.loop_watchdog_ms", "5000");
        j = shipped();
        j["safety"]["loop_watchdog_s"] = 0.03;
        QVERIFY2(errorOf(j).find("loop_watchdog_s") != std::string::npos, errorOf(j).c_str());
        j = shipped();
        j["safety"]["frozen_encoder_deg"] = 0;
        expectError(j, "safety.frozen_encoder_deg", "0");
    }
    void unmonitoredNodesByName()
    {
        Json j = shipped();
        j["safety"]["unmonitored_nodes"] = Json::array({"force-sensor"});
        const ControlConfig c = ControlConfig::fromJson(j);
        QVERIFY(!c.safety.monitored[static_cast<std::size_t>(RigNode::ForceSensor)]);
        QVERIFY(c.safety.monitored[static_cast<std::size_t>(RigNode::NeedleDrive)]);
        j["safety"]["unmonitored_nodes"] = Json::array({"force-sensor", "needle"});
        expectError(j, "safety.unmonitored_nodes[1]", "known: master-joint-1");
    }
};

QTEST_GUILESS_MAIN(TestControlConfig)
#include "tst_control_config.moc"
