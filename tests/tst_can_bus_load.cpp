// Bus load from first principles, hand-computed for both shipped profiles, and the validation
// of the "can" configuration section (every error names its field).
#include "hardware/can/bus_load.hpp"
#include "hardware/can/can_config.hpp"
#include "support/test_support.hpp"

#include <QtTest>

using namespace ns;
using namespace ns::can;

namespace {

Json loadJson(const std::string& name)
{
    return parseJsonText(test::readFile(test::resourcePath("config/" + name)), name).value();
}

CanConfig parse(const Json& root)
{
    return CanConfig::fromJson(JsonReader(root, "").object("can"));
}

std::string errorOf(const Json& root)
{
    try {
        parse(root);
    } catch (const ConfigError& e) {
        return e.what();
    }
    return {};
}

const BusLoad& busNamed(const std::vector<BusLoad>& loads, const std::string& name)
{
    for (const auto& l : loads)
        if (l.bus == name) return l;
    throw std::runtime_error("no bus " + name);
}

bool near(double a, double b, double tol = 1e-9)
{
    return std::abs(a - b) <= tol;
}

} // namespace

class TestCanBusLoad : public QObject {
    Q_OBJECT
private slots:
    void classicFrameLengths()
    {
        // 47 + 8n + floor((34 + 8n - 1) / 4) for 11-bit identifiers.
        const unsigned expected[9] = {55, 65, 75, 85, 95, 105, 115, 125, 135};
        for (unsigned n = 0; n <= 8; ++n)
            QCOMPARE(classicFrameBits(n), expected[n]);
        // 29-bit: 67 + 64 + floor(117 / 4) = 160 for 8 bytes; 67 + 0 + floor(53 / 4) = 80 for none.
        QCOMPARE(classicFrameBits(8, true), 160u);
        QCOMPARE(classicFrameBits(0, true), 80u);
        // The physics of the protocol note: a 6-byte frame at 1 Mbit/s is ~0.11 ms on the wire.
        QVERIFY(near(classicFrameTimeS(6, 1e6), 115e-6));
        QVERIFY(near(classicFrameTimeS(8, 500e3), 270e-6));
    }
    void fdFrameLengths()
    {
        // 6 bytes, base id. Nominal: 17 (SOF..BRS) + floor(16/4) = 4 stuff + 13 trailer = 34.
        // Data: ESI+DLC 5 + 48 + stuff (floor((17+5+48-1)/4) = 17, minus 4) 13 + SC 4 + CRC 17
        // + 6 fixed stuff bits = 93.
        FdFrameBits b = fdFrameBits(6);
        QCOMPARE(b.nominalBits, 34u);
        QCOMPARE(b.dataBits, 93u);
        QVERIFY(near(fdFrameTimeS(6, 1e6, 5e6), 34e-6 + 93 / 5e6));       // 52.6 µs
        QVERIFY(near(fdFrameTimeS(6, 1e6, 5e6, false), (34 + 93) / 1e6)); // no BRS: all nominal
        // 64 bytes: data 5 + 512 + (floor(533/4) = 133 - 4) + 4 + CRC-21 21 + 7 = 678 bits.
        b = fdFrameBits(64);
        QCOMPARE(b.nominalBits, 34u);
        QCOMPARE(b.dataBits, 678u);
        // 20 bytes (above 16: CRC-21): 5 + 160 + (floor(181/4) = 45 - 4) + 4 + 21 + 7 = 238.
        QCOMPARE(fdFrameBits(20).dataBits, 238u);
        // 9 bytes round up to 12: 5 + 96 + (floor(117/4) = 29 - 4) + 4 + 17 + 6 = 153.
        QCOMPARE(fdFrameBits(9).dataBits, 153u);
        // Extended: SOF + 11 + SRR + IDE + 18 + RRS + FDF + res + BRS = 36, + floor(35/4) = 8 stuff, + 13.
        QCOMPARE(fdFrameBits(0, true).nominalBits, 57u);
        // An FD frame with BRS beats a classic one of the same size at 1/5 Mbit/s.
        QVERIFY(fdFrameTimeS(6, 1e6, 5e6) < classicFrameTimeS(6, 1e6));
    }
    void defaultProfileFitsAtOneMillisecond()
    {
        const CanConfig c = parse(loadJson("default-rig.json"));
        QVERIFY(near(c.periodS, 0.001));
        const auto loads = computeBusLoads(c);
        QCOMPARE(loads.size(), std::size_t(2));
        // master: SYNC 55 + 10 PDOs x 52.6 + 5 node heartbeats (65 µs every 20 ms) 16.25
        //         + console heartbeat (65 µs every 10 ms) 6.5 = 603.75 µs per 1000 µs.
        const BusLoad& m = busNamed(loads, "master");
        QCOMPARE(m.nodes, std::size_t(5));
        QVERIFY(near(m.busyTimePerCycleS, 603.75e-6));
        QVERIFY(near(m.load, 0.60375));
        QVERIFY(m.withinLimit());
        // slave: SYNC 55 + (5 RPDOs + 6 TPDOs) x 52.6 + 6 x 65 / 20 + 6.5 = 659.6 µs.
        const BusLoad& s = busNamed(loads, "slave");
        QCOMPARE(s.nodes, std::size_t(6));
        QVERIFY(near(s.busyTimePerCycleS, 659.6e-6));
        QVERIFY(near(s.load, 0.6596));
        QVERIFY(s.withinLimit());
        // The force sensor sends a TPDO but gets no RPDO.
        int rpdo = -1, tpdo = -1;
        for (const auto& item : s.items) {
            if (item.what == "RPDO") rpdo = int(item.framesPerCycle);
            if (item.what == "TPDO") tpdo = int(item.framesPerCycle);
        }
        QCOMPARE(rpdo, 5);
        QCOMPARE(tpdo, 6);
        // Shortest period: cyclic 55 + 11 x 52.6 = 633.6 µs; heartbeat share 0.0195 + 0.0065.
        QVERIFY(near(s.minPeriodS, 633.6e-6 / (0.8 - 0.026), 1e-12));
    }
    void classicProfileNeedsTwoMilliseconds()
    {
        const CanConfig c = parse(loadJson("classic-can-rig.json"));
        QVERIFY(near(c.periodS, 0.002));
        for (const auto& b : c.buses) {
            QVERIFY(!b.fd);
            QCOMPARE(b.dataBitrateBps, 0.0);
        }
        auto loads = computeBusLoads(c);
        // master: 55 + 10 x 115 + 5 x 65 x 2/20 (32.5) + 65 x 2/10 (13) = 1250.5 µs per 2000 µs.
        QVERIFY(near(busNamed(loads, "master").load, 1250.5 / 2000));
        // slave: 55 + 11 x 115 + 6 x 65 x 2/20 (39) + 13 = 1372 µs per 2000 µs = 68.6 %.
        QVERIFY(near(busNamed(loads, "slave").load, 0.686));
        QVERIFY(busNamed(loads, "slave").withinLimit());
        // The same rig at 1 ms: slave 55 + 1265 + 19.5 + 6.5 = 1346 µs: 134.6 %, refused.
        loads = computeBusLoads(c, 0.001);
        QVERIFY(near(busNamed(loads, "slave").load, 1.346));
        QVERIFY(near(busNamed(loads, "master").load, 1.22775));
        QVERIFY(!busNamed(loads, "slave").withinLimit());
        QVERIFY(!busNamed(loads, "master").withinLimit());
        // It fits from 1320 / (0.8 - 0.026) = 1705.4 µs.
        QVERIFY(near(busNamed(loads, "slave").minPeriodS, 1320e-6 / 0.774, 1e-12));
    }
    void parsedValuesInSi()
    {
        const CanConfig c = parse(loadJson("default-rig.json"));
        QCOMPARE(int(c.syncCobId), 0x080);
        QCOMPARE(int(c.consoleNodeId), 0x7F);
        QVERIFY(near(c.consoleHeartbeatS, 0.010));
        QVERIFY(near(c.nodeHeartbeatS, 0.020));
        QVERIFY(near(c.heartbeatTimeoutFactor, 3));
        QVERIFY(near(c.sdoTimeoutS, 0.050));
        QVERIFY(near(c.bootTimeoutS, 2.0));
        QCOMPARE(c.bootRetries, 3);
        QCOMPARE(c.pdoStaleCycles, 5);
        QCOMPARE(c.nodes.size(), std::size_t(11));
        const auto* joint = c.findNode("master-joint-3");
        QVERIFY(joint);
        QCOMPARE(int(joint->id), 3);
        QCOMPARE(joint->kind, NodeKind::JointCst);
        QVERIFY(near(joint->countsPerRev, 131072));
        QVERIFY(near(joint->ratedTorqueNm, 0.8));
        const auto* handle = c.findNode("master-handle");
        QVERIFY(near(handle->countsPerMetre, 200000));
        QVERIFY(near(handle->pinionRadiusM, 0.010));
        const auto* leg = c.findNode("slave-leg-2");
        QCOMPARE(int(leg->id), 0x12);
        QCOMPARE(leg->bus, std::string("slave"));
        QVERIFY(near(leg->countsPerMetre, 1e6));
        QVERIFY(near(leg->maxVelocityMPerS, 0.040));
        QVERIFY(near(leg->maxAccelerationMPerS2, 0.800));
        QVERIFY(near(leg->lagTimeConstantS, 0.005));
        QVERIFY(near(leg->followingErrorM, 0.002));
        QCOMPARE(c.findNode("needle-drive")->kind, NodeKind::NeedleCsp);
        QVERIFY(near(c.findNode("force-sensor")->rangeN, 20));
        QVERIFY(!hasRpdo(NodeKind::ForceSensor) && hasRpdo(NodeKind::LegCsp));
        QCOMPARE(c.findBus("slave")->interface, std::string("vcan-slave"));
        QVERIFY(near(c.findBus("master")->dataBitrateBps, 5e6));
        QCOMPARE(c.nodesOnBus("master").size(), std::size_t(5));
    }
    void validationNamesTheField_data()
    {
        QTest::addColumn<QString>("pointer");
        QTest::addColumn<QString>("value");
        QTest::addColumn<QString>("expected");
        QTest::newRow("duplicate id on a bus")
            << "/can/nodes/1/id"
            << "\"0x01\""
            << "can.nodes[1].id: node id 0x01 is already used by \"master-joint-1\" on bus \"master\"";
        QTest::newRow("id 0") << "/can/nodes/0/id"
                              << "0"
                              << "can.nodes[0].id: value 0 out of range [1, 127]";
        QTest::newRow("id 128") << "/can/nodes/4/id"
                                << "\"0x80\""
                                << "can.nodes[4].id: value 0x80 out of range [1, 127]";
        QTest::newRow("console's id") << "/can/nodes/2/id"
                                      << "127"
                                      << "can.nodes[2].id: node id 0x7F is the console's own";
        QTest::newRow("unknown bus") << "/can/nodes/6/bus"
                                     << "\"slaev\""
                                     << "can.nodes[6].bus: no bus named \"slaev\" (buses: master, slave)";
        QTest::newRow("unknown kind") << "/can/nodes/0/kind"
                                      << "\"joint-csp\""
                                      << "can.nodes[0].kind: unknown kind \"joint-csp\"";
        QTest::newRow("field of another kind") << "/can/nodes/0/range_n"
                                               << "20"
                                               << "can.nodes[0].range_n: unknown field for kind \"joint-cst\"";
        QTest::newRow("nominal too fast")
            << "/can/buses/0/nominal_bitrate_bps"
            << "2000000"
            << "can.buses[0].nominal_bitrate_bps: value 2e+06 out of range [10000, 1e+06]";
        QTest::newRow("data slower than nominal")
            << "/can/buses/1/data_bitrate_bps"
            << "500000"
            << "can.buses[1].data_bitrate_bps: value 500000 out of range [1e+06, 1e+07]";
        QTest::newRow("classic with data rate") << "/can/buses/1/fd"
                                                << "false"
                                                << "can.buses[1].data_bitrate_bps: only valid with \"fd\": true";
        QTest::newRow("duplicate bus") << "/can/buses/1/name"
                                       << "\"master\""
                                       << "can.buses[1].name: bus name \"master\" is used twice";
        QTest::newRow("shared interface")
            << "/can/buses/1/interface"
            << "\"vcan-master\""
            << "can.buses[1].interface: interface \"vcan-master\" is already used by bus \"master\"";
        QTest::newRow("sync collides")
            << "/can/sync_cob_id"
            << "\"0x095\""
            << "can.sync_cob_id: 0x095 collides with the EMCY of node \"needle-drive\" (id 0x15)";
        QTest::newRow("period") << "/can/period_us"
                                << "50"
                                << "can.period_us: value 50 out of range [100, 100000]";
        QTest::newRow("heartbeat faster than cycle")
            << "/can/period_us"
            << "20000"
            << "can.console_heartbeat_ms: the console sends at most one heartbeat per control cycle: 10 ms is shorter "
               "than period_us 20000";
        QTest::newRow("negative rated torque") << "/can/nodes/3/rated_torque_nm"
                                               << "-0.8"
                                               << "can.nodes[3].rated_torque_nm: value -0.8 out of range";
        QTest::newRow("wrong unit") << "/can/nodes/7/following_error_um"
                                    << "2000"
                                    << "can.nodes[7].following_error_um: unknown field for kind \"leg-csp\"";
        QTest::newRow("missing per-kind value") << "/can/nodes/10/range_n"
                                                << "null"
                                                << "can.nodes[10].range_n: is null";
        QTest::newRow("string timeout") << "/can/sdo_timeout_ms"
                                        << "\"fifty\""
                                        << "can.sdo_timeout_ms: is the string \"fifty\", expected a number";
    }
    void validationNamesTheField()
    {
        QFETCH(QString, pointer);
        QFETCH(QString, value);
        QFETCH(QString, expected);
        Json root = loadJson("default-rig.json");
        root[Json::json_pointer(pointer.toStdString())] = Json::parse(value.toStdString());
        const std::string msg = errorOf(root);
        QVERIFY2(msg.find(expected.toStdString()) == 0, msg.c_str());
    }
    void missingFieldsAndSameIdOnTwoBuses()
    {
        Json root = loadJson("default-rig.json");
        root["can"]["nodes"][0].erase("counts_per_rev");
        std::string msg = errorOf(root);
        QVERIFY2(msg.find("can.nodes[0].counts_per_rev: missing") == 0, msg.c_str());

        root = loadJson("default-rig.json");
        root["can"]["buses"][0].erase("data_bitrate_bps");
        msg = errorOf(root);
        QVERIFY2(msg.find("can.buses[0].data_bitrate_bps: missing") == 0, msg.c_str());

        root = loadJson("default-rig.json");
        root["can"]["nodes"] = Json::array();
        QVERIFY(errorOf(root).find("can.nodes: needs at least one node") == 0);

        // Node ids are per bus: the same id on the other bus is fine.
        root = loadJson("default-rig.json");
        root["can"]["nodes"][5]["id"] = "0x01";
        QCOMPARE(errorOf(root), std::string());
        QCOMPARE(int(parse(root).findNode("slave-leg-1")->id), 1);
    }
};

QTEST_GUILESS_MAIN(TestCanBusLoad)
#include "tst_can_bus_load.moc"
