// The console's CANopen manager on raw frames: malformed frames counted per kind and never
// decoded as data, heartbeat consumption with per-node timeouts, the console heartbeat and
// SYNC on every bus, NMT state tracking, EMCY history, bus-off from error frames and recovery.
#include "hardware/can/virtual_bus.hpp"
#include "hardware/canopen/canopen_manager.hpp"
#include "support/state_compare.hpp"

#include <QtTest>
#include <linux/can/error.h>

using namespace ns;
using namespace ns::canopen;
using ns::can::CanFrame;

namespace {

constexpr std::int64_t kMs = 1'000'000;

struct Fixture {
    std::shared_ptr<can::ManualClock> clock = std::make_shared<can::ManualClock>();
    std::shared_ptr<can::VirtualBus> busA = can::VirtualBus::create("a", {}, clock);
    std::shared_ptr<can::VirtualBus> busB = can::VirtualBus::create("b", {}, clock);
    std::unique_ptr<can::VirtualEndpoint> consoleA = busA->connect("console");
    std::unique_ptr<can::VirtualEndpoint> consoleB = busB->connect("console");
    std::unique_ptr<can::VirtualEndpoint> nodesA = busA->connect("nodes");
    std::unique_ptr<can::VirtualEndpoint> nodesB = busB->connect("nodes");
    std::unique_ptr<CanopenManager> m;

    Fixture()
    {
        std::vector<NodeSpec> specs;
        specs.push_back({"master-joint-1", 0x01, 0, TpdoLayout::Drive, 60 * kMs});
        specs.push_back({"slave-leg-1", 0x11, 1, TpdoLayout::Drive, 60 * kMs});
        specs.push_back({"force-sensor", 0x16, 1, TpdoLayout::Force, 30 * kMs});
        m = std::make_unique<CanopenManager>(specs, std::vector<can::CanTransport*>{consoleA.get(), consoleB.get()},
                                             0x7F, 10 * kMs);
    }
    std::size_t malformed(MalformedKind k) const { return m->statistics().malformed[static_cast<std::size_t>(k)]; }
    void process() { m->processInput(clock->nowNs()); }
    void operational()
    {
        nodesA->send(encodeHeartbeat(0x01, NmtWireState::Operational));
        nodesB->send(encodeHeartbeat(0x11, NmtWireState::Operational));
        nodesB->send(encodeHeartbeat(0x16, NmtWireState::Operational));
        process();
    }
    int drain(can::VirtualEndpoint& ep, std::vector<CanFrame>* out = nullptr)
    {
        CanFrame f;
        int n = 0;
        while (ep.receive(f)) {
            ++n;
            if (out) out->push_back(f);
        }
        return n;
    }
};

} // namespace

class TestCanopenManager : public QObject {
    Q_OBJECT
private slots:
    void pdosAreDecodedOnlyFromOperationalNodes()
    {
        Fixture fx;
        fx.nodesB->send(encodeDriveTpdo(0x11, {0x0637, 80000}));
        fx.process();
        QCOMPARE(fx.malformed(MalformedKind::PdoNotOperational), 1u);
        QVERIFY(!fx.m->node(1).pdoSeen);
        QCOMPARE(fx.m->node(1).feedback.positionActual, 0);
        fx.operational();
        fx.nodesB->send(encodeDriveTpdo(0x11, {0x0637, 80000}));
        fx.nodesB->send(encodeForceTpdo(0x16, {1500, 0x0300}));
        fx.process();
        QVERIFY(fx.m->node(1).pdoSeen);
        QCOMPARE(fx.m->node(1).feedback.positionActual, 80000);
        NS_COMPARE_STATE(fx.m->node(1).drive.state(), Cia402State::OperationEnabled);
        QCOMPARE(fx.m->node(2).force.forceMilliNewton, 1500);
        QCOMPARE(fx.m->statistics().pdosIn, 2u);
        QCOMPARE(fx.m->statistics().malformedTotal(), 1u);
    }

    void malformedFramesCountedPerKindNeverDecoded()
    {
        Fixture fx;
        fx.operational();
        fx.nodesB->send(encodeDriveTpdo(0x11, {0x0637, 1234}));
        fx.process();
        const auto before = fx.m->node(1).feedback;
        // Wrong DLC: a 5-byte TPDO, a 2-byte heartbeat, a 4-byte EMCY, a 7-byte SDO answer.
        fx.nodesB->send(CanFrame::make(0x191, {0x37, 0x06, 0xFF, 0xFF, 0xFF}));
        fx.nodesB->send(CanFrame::make(0x711, {0x05, 0x00}));
        fx.nodesB->send(CanFrame::make(0x091, {0x11, 0x86, 0x21, 0x00}));
        fx.nodesB->send(CanFrame::make(0x591, {0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02}));
        // Unknown COB-ID: no such service; a node that is not configured; a configured node on
        // the wrong bus; an RPDO (only the console sends those); a foreign NMT master; a foreign SYNC.
        fx.nodesB->send(CanFrame::make(0x123, {0x01}));
        fx.nodesB->send(encodeDriveTpdo(0x30, {0x0637, 1}));
        fx.nodesA->send(encodeDriveTpdo(0x11, {0x0637, 1}));
        fx.nodesB->send(encodeCspRpdo(0x11, {0x0F, 5}));
        fx.nodesB->send(encodeNmt(NmtCommand::Stop, 0));
        fx.nodesB->send(encodeSync());
        // SDO not for us: an answer with no transfer pending; another client's request to our node.
        fx.nodesB->send(encodeSdoResponse(0x11, Sdo{SdoKind::UploadResponse, 0x1000, 0, 7, 4}));
        fx.nodesB->send(encodeSdoRequest(0x11, Sdo{SdoKind::InitiateUpload, 0x1000, 0, 0, 4}));
        // PDO from a node that is not operational: the force sensor goes pre-operational.
        fx.nodesB->send(encodeHeartbeat(0x16, NmtWireState::PreOperational));
        fx.nodesB->send(encodeForceTpdo(0x16, {999, 0}));
        // Invalid content: heartbeat state 0x06; an SDO command specifier 7.
        fx.nodesB->send(CanFrame::make(0x711, {0x06}));
        fx.nodesB->send(CanFrame::make(0x591, {0xE0, 0x00, 0x10, 0x00, 0, 0, 0, 0}));
        // Unsupported: a remote request and an extended frame.
        CanFrame rtr = CanFrame::make(0x191, {});
        rtr.rtr = true;
        rtr.len = 6;
        fx.nodesB->send(rtr);
        CanFrame ext = encodeDriveTpdo(0x11, {0x0637, 1});
        ext.extended = true;
        fx.nodesB->send(ext);
        fx.process();

        QCOMPARE(fx.malformed(MalformedKind::WrongDlc), 4u);
        QCOMPARE(fx.malformed(MalformedKind::UnknownCobId), 6u);
        QCOMPARE(fx.malformed(MalformedKind::SdoNotForUs), 2u);
        QCOMPARE(fx.malformed(MalformedKind::PdoNotOperational), 1u);
        QCOMPARE(fx.malformed(MalformedKind::InvalidContent), 2u);
        QCOMPARE(fx.malformed(MalformedKind::Unsupported), 2u);
        QCOMPARE(fx.m->statistics().malformedTotal(), 17u);
        // Nothing of that reached the data.
        QCOMPARE(fx.m->node(1).feedback.positionActual, before.positionActual);
        QCOMPARE(fx.m->node(1).feedback.statusword, before.statusword);
        QCOMPARE(fx.m->node(2).force.forceMilliNewton, 0);
        QCOMPARE(fx.m->emcyHistory().size(), std::size_t{0});
        NS_COMPARE_STATE(fx.m->node(1).nmt, NmtState::Operational); // the invalid heartbeat changed nothing
        NS_COMPARE_STATE(fx.m->node(2).nmt, NmtState::PreOperational);
    }

    void heartbeatTimeoutsPerNode()
    {
        Fixture fx;
        fx.operational();
        for (int t = 0; t < 100; ++t) {
            fx.clock->advance(1 * kMs);
            // The joint keeps sending every 20 ms, the leg stops at once, the sensor every 20 ms.
            if (t % 20 == 19) {
                fx.nodesA->send(encodeHeartbeat(0x01, NmtWireState::Operational));
                fx.nodesB->send(encodeHeartbeat(0x16, NmtWireState::Operational));
            }
            fx.process();
            const std::int64_t now = fx.clock->nowNs();
            QVERIFY(fx.m->node(0).heartbeat.alive(now));
            QVERIFY(fx.m->node(2).heartbeat.alive(now)); // 30 ms timeout, 20 ms period
            QCOMPARE(fx.m->node(1).heartbeat.alive(now), t + 1 <= 60);
        }
        QCOMPARE(fx.m->statistics().heartbeatLosses, 1u); // counted once per loss
        QCOMPARE(fx.m->node(1).heartbeat.ageSeconds(fx.clock->nowNs()), 0.1);
        // It comes back: alive again, a new loss is a new count.
        fx.nodesB->send(encodeHeartbeat(0x11, NmtWireState::Operational));
        fx.process();
        QVERIFY(fx.m->node(1).heartbeat.alive(fx.clock->nowNs()));
        fx.clock->advance(61 * kMs);
        fx.process();
        QCOMPARE(fx.m->statistics().heartbeatLosses, 4u); // the leg again, the joint and the sensor
    }

    void nmtStateFollowsCommandsAndHeartbeats()
    {
        Fixture fx;
        NS_COMPARE_STATE(fx.m->node(1).nmt, NmtState::Unknown);
        fx.nodesB->send(encodeHeartbeat(0x11, NmtWireState::BootUp));
        fx.process();
        NS_COMPARE_STATE(fx.m->node(1).nmt, NmtState::PreOperational);
        QVERIFY(fx.m->node(1).bootUpSeen);
        QCOMPARE(fx.m->node(1).heartbeat.bootUps(), 1u);
        fx.m->sendNmt(NmtCommand::Start, -1, fx.clock->nowNs());
        std::vector<CanFrame> a, b;
        QCOMPARE(fx.drain(*fx.nodesA, &a), 1);
        QCOMPARE(fx.drain(*fx.nodesB, &b), 1);
        QVERIFY(a[0] == encodeNmt(NmtCommand::Start, 0));
        NS_COMPARE_STATE(fx.m->node(1).nmt, NmtState::Operational);
        // A heartbeat the node sent before it saw the start does not undo it...
        fx.clock->advance(5 * kMs);
        fx.nodesB->send(encodeHeartbeat(0x11, NmtWireState::PreOperational));
        fx.process();
        NS_COMPARE_STATE(fx.m->node(1).nmt, NmtState::Operational);
        // ...but one sent well after it is the node's word.
        fx.clock->advance(40 * kMs);
        fx.nodesB->send(encodeHeartbeat(0x11, NmtWireState::PreOperational));
        fx.process();
        NS_COMPARE_STATE(fx.m->node(1).nmt, NmtState::PreOperational);
        // One node: on its own bus only.
        fx.m->sendNmt(NmtCommand::ResetNode, 1, fx.clock->nowNs());
        QCOMPARE(fx.drain(*fx.nodesA), 0);
        b.clear();
        QCOMPARE(fx.drain(*fx.nodesB, &b), 1);
        QVERIFY(b[0] == encodeNmt(NmtCommand::ResetNode, 0x11));
        NS_COMPARE_STATE(fx.m->node(1).nmt, NmtState::Initialising);
        QVERIFY(!fx.m->node(1).heartbeat.seen());
    }

    void consoleHeartbeatAndSyncOnEveryBus()
    {
        Fixture fx;
        int hbA = 0, hbB = 0, syncs = 0;
        for (int t = 0; t < 100; ++t) {
            fx.m->sendSync();
            fx.m->produceHeartbeat(fx.clock->nowNs());
            std::vector<CanFrame> a, b;
            fx.drain(*fx.nodesA, &a);
            fx.drain(*fx.nodesB, &b);
            for (const auto& f : a) {
                if (f.id == 0x77F) {
                    ++hbA;
                    QCOMPARE(f.data[0], 0x05);
                }
                if (f.id == 0x080 && f.len == 0) ++syncs;
            }
            for (const auto& f : b)
                if (f.id == 0x77F) ++hbB;
            fx.clock->advance(1 * kMs);
        }
        QCOMPARE(hbA, 10); // every 10 ms over 100 ms
        QCOMPARE(hbB, 10);
        QCOMPARE(syncs, 100);
        QCOMPARE(fx.m->statistics().syncsSent, 100u);
    }

    void emcyHistoryAndErrorReset()
    {
        Fixture fx;
        fx.operational();
        Emcy e;
        e.errorCode = 0x8611;
        e.errorRegister = 0x21;
        fx.nodesB->send(encodeEmcy(0x11, e));
        fx.clock->advance(3 * kMs);
        e.errorCode = 0xFF01;
        fx.nodesB->send(encodeEmcy(0x16, e));
        fx.process();
        QCOMPARE(fx.m->emcyHistory().size(), std::size_t{2});
        QCOMPARE(fx.m->emcyHistory().at(0).nodeId, 0x11);
        QCOMPARE(std::string(fx.m->emcyHistory().at(0).describe()), std::string("following error"));
        QCOMPARE(fx.m->emcyHistory().at(1).emcy.errorCode, 0xFF01);
        QCOMPARE(fx.m->emcyHistory().at(1).bus, 1);
        QCOMPARE(fx.m->node(1).lastEmcyCode, 0x8611);
        QCOMPARE(fx.m->node(1).emcyCount, 1u);
        e.errorCode = 0x0000; // error reset
        fx.nodesB->send(encodeEmcy(0x11, e));
        fx.process();
        QCOMPARE(fx.m->node(1).lastEmcyCode, 0);
        QCOMPARE(fx.m->node(1).emcyCount, 1u);
        // The history keeps the last 64, oldest first.
        for (int i = 0; i < 100; ++i) {
            e.errorCode = static_cast<std::uint16_t>(0x1000 + i);
            fx.nodesA->send(encodeEmcy(0x01, e));
        }
        fx.process();
        QCOMPARE(fx.m->emcyHistory().size(), EmcyHistory::kCapacity);
        QCOMPARE(fx.m->emcyHistory().total(), 103u);
        QCOMPARE(fx.m->emcyHistory().at(0).emcy.errorCode, 0x1000 + 100 - 64);
        QCOMPARE(fx.m->emcyHistory().latest()->emcy.errorCode, 0x1000 + 99);
    }

    void busOffFromErrorFramesAndSendsThenRecovery()
    {
        Fixture fx;
        fx.busB->setBusOff(true);
        fx.process();
        QVERIFY(fx.m->busOff(1));
        QVERIFY(!fx.m->busOff(0));
        QVERIFY(fx.m->anyBusOff());
        QCOMPARE(fx.m->statistics().errorFrames, 1u);
        QCOMPARE(fx.m->statistics().busOffEvents, 1u);
        fx.m->sendSync(); // fails on bus b
        QCOMPARE(fx.m->statistics().sendFailures, 1u);
        QCOMPARE(fx.m->statistics().busOffEvents, 1u); // the same bus-off, not a new one
        fx.busB->setBusOff(false);
        fx.process();
        QVERIFY(!fx.m->busOff(1));
        QVERIFY(!fx.m->anyBusOff());
        const auto out = fx.m->statistics().framesOut;
        fx.m->sendSync();
        QCOMPARE(fx.m->statistics().framesOut, out + 2);
        // The error frames are not counted as data frames or as malformed.
        QCOMPARE(fx.m->statistics().framesIn, 0u);
        QCOMPARE(fx.m->statistics().malformedTotal(), 0u);
        QCOMPARE(fx.m->describeNode(1), std::string("node 0x11 (slave-leg-1)"));
    }
};

QTEST_GUILESS_MAIN(TestCanopenManager)
#include "tst_canopen_manager.moc"
