// The SDO client against a simulated node's SDO server on a virtual bus: expedited upload and
// download, aborts decoded into words, the timeout (with the client's abort towards the server),
// answers that do not match the pending transfer, and sends that fail.
#include "hardware/can/virtual_bus.hpp"
#include "hardware/canopen/canopen_manager.hpp"
#include "hardware/canopen/sdo_client.hpp"
#include "hardware/sim/sim_drive.hpp"
#include "support/state_compare.hpp"

#include <QtTest>

using namespace ns;
using namespace ns::canopen;
using ns::can::CanFrame;

namespace {

constexpr std::int64_t kMs = 1'000'000;

struct Fixture {
    std::shared_ptr<can::ManualClock> clock = std::make_shared<can::ManualClock>();
    std::shared_ptr<can::VirtualBus> bus = can::VirtualBus::create("t", {}, clock);
    std::unique_ptr<can::VirtualEndpoint> console = bus->connect("console");
    std::unique_ptr<can::VirtualEndpoint> nodeSide = bus->connect("node");
    std::unique_ptr<can::VirtualEndpoint> sniffer = bus->connect("sniffer");
    sim::SimCspDrive drive{"slave-leg-3", 0x13, sim::CspDriveParams{}};
    SdoClient client{0x13};

    Fixture()
    {
        drive.attach(nodeSide.get(), false);
        drive.powerOn(clock->nowNs());
        drainSniffer();
        CanFrame f;
        while (console->receive(f)) {
        }
    }
    /// The node answers what reached it; the console offers the answers to the client.
    void exchange()
    {
        CanFrame f;
        while (nodeSide->receive(f))
            drive.handleFrame(f, clock->nowNs());
        while (console->receive(f)) {
            Sdo s;
            if (decodeSdo(f, s)) client.handleResponse(*console, f.id, s);
        }
    }
    std::vector<CanFrame> drainSniffer()
    {
        std::vector<CanFrame> out;
        CanFrame f;
        while (sniffer->receive(f))
            out.push_back(f);
        return out;
    }
};

} // namespace

class TestCanopenSdo : public QObject {
    Q_OBJECT
private slots:
    void uploadReadsTheDeviceType()
    {
        Fixture fx;
        QVERIFY(fx.client.startUpload(*fx.console, 0x1000, 0, fx.clock->nowNs(), 50 * kMs));
        NS_COMPARE_STATE(fx.client.status(), SdoStatus::Pending);
        QVERIFY(!fx.client.startUpload(*fx.console, 0x1001, 0, fx.clock->nowNs(), 50 * kMs)); // one at a time
        fx.exchange();
        NS_COMPARE_STATE(fx.client.status(), SdoStatus::Done);
        QCOMPARE(fx.client.value(), 0x00020192u);
        QCOMPARE(fx.client.valueSize(), 4);
        // What went over the wire: the request and the expedited response, byte for byte.
        const auto frames = fx.drainSniffer();
        QCOMPARE(frames.size(), std::size_t{2});
        QCOMPARE(frames[0].id, 0x613u);
        QCOMPARE(frames[0].data[0], 0x40);
        QCOMPARE(frames[1].id, 0x593u);
        QCOMPARE(frames[1].data[0], 0x43);
    }

    void downloadWritesAndTheDeviceMirrorsIt()
    {
        Fixture fx;
        QVERIFY(fx.client.startDownload(*fx.console, 0x6060, 0, kModeCsp, 1, fx.clock->nowNs(), 50 * kMs));
        fx.exchange();
        NS_COMPARE_STATE(fx.client.status(), SdoStatus::Done);
        QCOMPARE(fx.drive.od().getSigned(0x6060), 8);
        QCOMPARE(fx.drive.od().getSigned(0x6061), 8); // modes of operation display
        fx.client.reset();
        QVERIFY(fx.client.startDownload(*fx.console, 0x607D, 2, static_cast<std::uint32_t>(-5), 4, fx.clock->nowNs(),
                                        50 * kMs));
        fx.exchange();
        NS_COMPARE_STATE(fx.client.status(), SdoStatus::Done);
        QCOMPARE(fx.drive.od().getSigned(0x607D, 2), -5);
        // Read it back: a signed 32-bit value.
        fx.client.reset();
        QVERIFY(fx.client.startUpload(*fx.console, 0x607D, 2, fx.clock->nowNs(), 50 * kMs));
        fx.exchange();
        QCOMPARE(static_cast<std::int32_t>(fx.client.value()), -5);
    }

    void abortsAreDecodedIntoWords()
    {
        struct Case {
            bool upload;
            std::uint16_t index;
            std::uint8_t sub;
            std::uint32_t value;
            std::uint8_t size;
            std::uint32_t code;
            const char* words;
        };
        const Case cases[] = {
            {true, 0x2000, 0, 0, 0, 0x06020000, "object does not exist in the object dictionary"},
            {false, 0x1000, 0, 1, 4, 0x06010002, "attempt to write a read only object"},
            {true, 0x607D, 5, 0, 0, 0x06090011, "sub-index does not exist"},
            {false, 0x6060, 0, 8, 2, 0x06070010,
             "data type does not match, length of service parameter does not match"},
            {false, 0x6060, 0, 10, 1, 0x06090030, "invalid value for parameter"}, // CST on a CSP drive
            {false, 0x6007, 0, 7, 2, 0x06090031, "value of parameter written too high"},
        };
        for (const Case& c : cases) {
            Fixture fx;
            const bool started = c.upload
                                     ? fx.client.startUpload(*fx.console, c.index, c.sub, fx.clock->nowNs(), 50 * kMs)
                                     : fx.client.startDownload(*fx.console, c.index, c.sub, c.value, c.size,
                                                               fx.clock->nowNs(), 50 * kMs);
            QVERIFY(started);
            fx.exchange();
            NS_COMPARE_STATE(fx.client.status(), SdoStatus::Aborted);
            QVERIFY(fx.client.abortedByServer());
            QCOMPARE(fx.client.abortCode(), c.code);
            QCOMPARE(std::string(describeSdoAbort(fx.client.abortCode())), std::string(c.words));
        }
        // The refused writes changed nothing.
        Fixture fx;
        QCOMPARE(fx.drive.od().get(0x1000), 0x00020192u);
    }

    void timeoutAbortsTowardsTheServer()
    {
        Fixture fx;
        fx.drive.faults().sdoSilent = true;
        QVERIFY(fx.client.startUpload(*fx.console, 0x1000, 0, fx.clock->nowNs(), 50 * kMs));
        fx.exchange();
        fx.clock->advance(49 * kMs);
        NS_COMPARE_STATE(fx.client.poll(*fx.console, fx.clock->nowNs()), SdoStatus::Pending);
        fx.clock->advance(1 * kMs);
        NS_COMPARE_STATE(fx.client.poll(*fx.console, fx.clock->nowNs()), SdoStatus::TimedOut);
        QCOMPARE(fx.client.abortCode(), kSdoAbortTimeout);
        QVERIFY(!fx.client.abortedByServer());
        const auto frames = fx.drainSniffer();
        QCOMPARE(frames.size(), std::size_t{2});
        QCOMPARE(frames[1].id, 0x613u);
        Sdo a;
        QVERIFY(decodeSdo(frames[1], a));
        QCOMPARE(a.kind, SdoKind::Abort);
        QCOMPARE(a.data, 0x05040000u);
        // The server takes the client's abort silently (no answer to an abort).
        fx.drive.faults().sdoSilent = false;
        fx.exchange();
        QCOMPARE(fx.drainSniffer().size(), std::size_t{0});
        // A late answer after the timeout is unexpected, not a result.
        Sdo late;
        late.kind = SdoKind::UploadResponse;
        late.index = 0x1000;
        late.data = 1;
        QCOMPARE(fx.client.handleResponse(*fx.console, 0x593, late), SdoClient::Accept::Unexpected);
        NS_COMPARE_STATE(fx.client.status(), SdoStatus::TimedOut);
        // One ignored object only: the node answers everything else.
        fx.drive.faults().sdoIgnoreIndex = 0x6060;
        fx.client.reset();
        QVERIFY(fx.client.startUpload(*fx.console, 0x6060, 0, fx.clock->nowNs(), 50 * kMs));
        fx.exchange();
        NS_COMPARE_STATE(fx.client.status(), SdoStatus::Pending);
        fx.clock->advance(60 * kMs);
        NS_COMPARE_STATE(fx.client.poll(*fx.console, fx.clock->nowNs()), SdoStatus::TimedOut);
        fx.client.reset();
        QVERIFY(fx.client.startUpload(*fx.console, 0x1000, 0, fx.clock->nowNs(), 50 * kMs));
        fx.exchange();
        NS_COMPARE_STATE(fx.client.status(), SdoStatus::Done);
    }

    void answersThatDoNotMatchAreNotResults()
    {
        Fixture fx;
        QVERIFY(fx.client.startUpload(*fx.console, 0x1000, 0, fx.clock->nowNs(), 50 * kMs));
        Sdo other;
        other.kind = SdoKind::UploadResponse;
        other.index = 0x1001; // another object
        QCOMPARE(fx.client.handleResponse(*fx.console, 0x593, other), SdoClient::Accept::Unexpected);
        QCOMPARE(fx.client.handleResponse(*fx.console, 0x594, other), SdoClient::Accept::NotMine); // another node
        NS_COMPARE_STATE(fx.client.status(), SdoStatus::Pending);
        // The right object but a download response to an upload: a protocol error, aborted both ways.
        Sdo wrongKind;
        wrongKind.kind = SdoKind::DownloadResponse;
        wrongKind.index = 0x1000;
        fx.drainSniffer();
        QCOMPARE(fx.client.handleResponse(*fx.console, 0x593, wrongKind), SdoClient::Accept::Consumed);
        NS_COMPARE_STATE(fx.client.status(), SdoStatus::Aborted);
        QCOMPARE(fx.client.abortCode(), kSdoAbortCommandSpecifier);
        QVERIFY(!fx.client.abortedByServer());
        const auto frames = fx.drainSniffer();
        QCOMPARE(frames.size(), std::size_t{1});
        QCOMPARE(frames[0].data[0], 0x80);
    }

    void sendFailureIsReported()
    {
        Fixture fx;
        fx.bus->setBusOff(true);
        QVERIFY(!fx.client.startUpload(*fx.console, 0x1000, 0, fx.clock->nowNs(), 50 * kMs));
        NS_COMPARE_STATE(fx.client.status(), SdoStatus::SendFailed);
        fx.bus->setBusOff(false);
        QVERIFY(fx.client.startUpload(*fx.console, 0x1000, 0, fx.clock->nowNs(), 50 * kMs));
        fx.exchange();
        NS_COMPARE_STATE(fx.client.status(), SdoStatus::Done);
    }

    void managerRoutesAndCountsThroughTheClients()
    {
        // Through the manager: answers reach the node's client, aborts and timeouts are counted,
        // an answer without a pending transfer is counted as "SDO not for us".
        Fixture fx;
        NodeSpec spec;
        spec.name = "slave-leg-3";
        spec.id = 0x13;
        CanopenManager m({spec}, {fx.console.get()}, 0x7F, 10 * kMs);
        auto& c = m.node(0).sdo;
        auto pumpNode = [&] {
            CanFrame f;
            while (fx.nodeSide->receive(f))
                fx.drive.handleFrame(f, fx.clock->nowNs());
            m.processInput(fx.clock->nowNs());
        };
        QVERIFY(c.startDownload(m.bus(0), 0x6060, 0, 3, 1, fx.clock->nowNs(), 50 * kMs));
        pumpNode();
        NS_COMPARE_STATE(c.status(), SdoStatus::Aborted);
        QCOMPARE(m.statistics().sdoAborts, 1u);
        c.reset();
        fx.drive.faults().sdoSilent = true;
        QVERIFY(c.startUpload(m.bus(0), 0x1000, 0, fx.clock->nowNs(), 50 * kMs));
        pumpNode();
        fx.clock->advance(51 * kMs);
        pumpNode();
        NS_COMPARE_STATE(c.status(), SdoStatus::TimedOut);
        QCOMPARE(m.statistics().sdoTimeouts, 1u);
        // The node answers a request the console never made (another client's, or a stale one).
        fx.nodeSide->send(encodeSdoResponse(0x13, Sdo{SdoKind::UploadResponse, 0x1000, 0, 5, 4}));
        m.processInput(fx.clock->nowNs());
        QCOMPARE(m.statistics().malformed[static_cast<std::size_t>(MalformedKind::SdoNotForUs)], 1u);
        QCOMPARE(c.value(), 0u);
    }
};

QTEST_GUILESS_MAIN(TestCanopenSdo)
#include "tst_canopen_sdo.moc"
