// Error frames decoded by hand-written golden bytes (semantics of linux/can/error.h), the
// text shown to the operator, and the bus state a transport derives from them.
#include "hardware/can/can_error.hpp"

#include <QtTest>

using namespace ns::can;

namespace {

CanFrame errorFrame(std::uint32_t classes, std::array<std::uint8_t, 8> d)
{
    CanFrame f;
    f.error = true;
    f.id = classes;
    f.len = 8;
    std::copy(d.begin(), d.end(), f.data.begin());
    return f;
}

bool contains(const std::string& s, const char* part)
{
    return s.find(part) != std::string::npos;
}

} // namespace

class TestCanError : public QObject {
    Q_OBJECT
private slots:
    void busOff()
    {
        // CAN_ERR_BUSOFF = 0x40, no detail bytes.
        const auto e = decodeErrorFrame(errorFrame(0x040, {}));
        QVERIFY(e.busOff);
        QVERIFY(!e.restarted && !e.controllerProblem && !e.protocolViolation && !e.noAck);
        QCOMPARE(e.classes, 0x040u);
        QCOMPARE(describeError(e), std::string("bus-off"));
        QCOMPARE(nextBusState(BusState::ErrorPassive, e), BusState::BusOff);
    }
    void controllerPassiveWithCounters()
    {
        // CAN_ERR_CRTL (0x04) | CAN_ERR_CNT (0x200); data[1] = CAN_ERR_CRTL_TX_PASSIVE (0x20);
        // data[6] = TX error counter 133, data[7] = RX error counter 0.
        const auto e = decodeErrorFrame(errorFrame(0x204, {0, 0x20, 0, 0, 0, 0, 133, 0}));
        QVERIFY(e.controllerProblem);
        QVERIFY(e.controller.txPassive);
        QVERIFY(!e.controller.rxPassive && !e.controller.txWarning && !e.controller.rxOverflow);
        QVERIFY(e.countersValid);
        QCOMPARE(int(e.txErrorCount), 133);
        QCOMPARE(int(e.rxErrorCount), 0);
        QVERIFY(e.errorPassive);
        QVERIFY(!e.errorWarning);
        QCOMPARE(describeError(e), std::string("controller: TX error-passive; counters TX 133 RX 0"));
        QCOMPARE(nextBusState(BusState::ErrorActive, e), BusState::ErrorPassive);
    }
    void controllerWarningAndOverflow()
    {
        // data[1] = CAN_ERR_CRTL_RX_WARNING (0x04) | CAN_ERR_CRTL_RX_OVERFLOW (0x01).
        const auto e = decodeErrorFrame(errorFrame(0x004, {0, 0x05, 0, 0, 0, 0, 0, 0}));
        QVERIFY(e.controller.rxWarning && e.controller.rxOverflow);
        QVERIFY(e.errorWarning && !e.errorPassive);
        QVERIFY(!e.countersValid); // data[6]/[7] mean nothing without CAN_ERR_CNT
        QCOMPARE(describeError(e), std::string("controller: RX buffer overflow, RX error-warning"));
        QCOMPARE(nextBusState(BusState::ErrorActive, e), BusState::ErrorWarning);
    }
    void backToActive()
    {
        // data[1] = CAN_ERR_CRTL_ACTIVE (0x40).
        const auto e = decodeErrorFrame(errorFrame(0x004, {0, 0x40, 0, 0, 0, 0, 0, 0}));
        QVERIFY(e.controller.backToActive);
        QCOMPARE(nextBusState(BusState::ErrorPassive, e), BusState::ErrorActive);
        QVERIFY(contains(describeError(e), "back to error-active"));
    }
    void unspecifiedControllerKeepsState()
    {
        const auto e = decodeErrorFrame(errorFrame(0x004, {}));
        QCOMPARE(nextBusState(BusState::ErrorWarning, e), BusState::ErrorWarning);
        QCOMPARE(describeError(e), std::string("controller: unspecified"));
    }
    void protocolStuffErrorOnTransmission()
    {
        // CAN_ERR_PROT (0x08) | CAN_ERR_BUSERROR (0x80); data[2] = CAN_ERR_PROT_STUFF (0x04) |
        // CAN_ERR_PROT_TX (0x80); data[3] = CAN_ERR_PROT_LOC_DATA (0x0A).
        const auto e = decodeErrorFrame(errorFrame(0x088, {0, 0, 0x84, 0x0A, 0, 0, 0, 0}));
        QVERIFY(e.protocolViolation && e.busError);
        QVERIFY(e.protocol.stuff && e.protocol.onTransmission);
        QVERIFY(!e.protocol.form && !e.protocol.singleBit);
        QCOMPARE(int(e.protocol.location), 0x0A);
        QCOMPARE(describeError(e),
                 std::string("protocol violation: stuff error, on transmission at data section; bus error"));
        QCOMPARE(nextBusState(BusState::ErrorActive, e), BusState::ErrorActive);
    }
    void protocolLocations()
    {
        QCOMPARE(std::string(protocolLocationName(0x19)), std::string("ACK slot"));
        QCOMPARE(std::string(protocolLocationName(0x08)), std::string("CRC sequence"));
        QCOMPARE(std::string(protocolLocationName(0x03)), std::string("start of frame"));
        QCOMPARE(std::string(protocolLocationName(0x00)), std::string("unspecified"));
        QCOMPARE(std::string(protocolLocationName(0x55)), std::string("unknown location"));
    }
    void lostArbitration()
    {
        // CAN_ERR_LOSTARB (0x02), data[0] = bit 5.
        auto e = decodeErrorFrame(errorFrame(0x002, {5, 0, 0, 0, 0, 0, 0, 0}));
        QVERIFY(e.lostArbitration);
        QCOMPARE(e.lostArbitrationBit, 5);
        QCOMPARE(describeError(e), std::string("lost arbitration at bit 5"));
        e = decodeErrorFrame(errorFrame(0x002, {}));
        QCOMPARE(e.lostArbitrationBit, -1); // CAN_ERR_LOSTARB_UNSPEC
        QCOMPARE(describeError(e), std::string("lost arbitration"));
    }
    void noAckAndTransceiver()
    {
        // CAN_ERR_ACK (0x20) | CAN_ERR_TRX (0x10), data[4] = CAN_ERR_TRX_CANH_SHORT_TO_GND (0x07).
        const auto e = decodeErrorFrame(errorFrame(0x030, {0, 0, 0, 0, 0x07, 0, 0, 0}));
        QVERIFY(e.noAck && e.transceiverProblem);
        QCOMPARE(int(e.transceiverStatus), 0x07);
        QCOMPARE(describeError(e), std::string("no ACK on transmission; transceiver: CANH short to GND"));
        QCOMPARE(std::string(transceiverStatusName(0x70)), std::string("CANL short to GND"));
    }
    void restartedAfterBusOff()
    {
        // CAN_ERR_RESTARTED (0x100).
        const auto e = decodeErrorFrame(errorFrame(0x100, {}));
        QVERIFY(e.restarted && !e.busOff);
        QCOMPARE(nextBusState(BusState::BusOff, e), BusState::ErrorActive);
        QCOMPARE(describeError(e), std::string("controller restarted"));
    }
    void countersAlone()
    {
        // CAN_ERR_CNT only: 100 TX errors is error-warning (96..127); 16 is error-active again.
        auto e = decodeErrorFrame(errorFrame(0x200, {0, 0, 0, 0, 0, 0, 100, 3}));
        QVERIFY(e.errorWarning && !e.errorPassive);
        QCOMPARE(nextBusState(BusState::ErrorActive, e), BusState::ErrorWarning);
        e = decodeErrorFrame(errorFrame(0x200, {0, 0, 0, 0, 0, 0, 16, 0}));
        QVERIFY(!e.errorWarning && !e.errorPassive);
        QCOMPARE(nextBusState(BusState::ErrorWarning, e), BusState::ErrorActive);
        // RX counter 128 is error-passive.
        e = decodeErrorFrame(errorFrame(0x200, {0, 0, 0, 0, 0, 0, 0, 128}));
        QVERIFY(e.errorPassive);
    }
    void txTimeoutAndUnknownClasses()
    {
        const auto e = decodeErrorFrame(errorFrame(0x401, {}));
        QVERIFY(e.txTimeout);
        QCOMPARE(describeError(e), std::string("TX timeout; unknown classes 0x400"));
    }
    void notAnErrorFrame()
    {
        CanFrame f = CanFrame::make(0x040, {1, 2, 3});
        const auto e = decodeErrorFrame(f);
        QCOMPARE(e.classes, 0u);
        QVERIFY(!e.busOff);
        QCOMPARE(describeError(e), std::string("no error"));
    }
    void statsFollowFrames()
    {
        TransportStats s;
        applyErrorFrame(s, decodeErrorFrame(errorFrame(0x004, {0, 0x08, 0, 0, 0, 0, 0, 0}))); // TX warning
        QCOMPARE(s.state, BusState::ErrorWarning);
        applyErrorFrame(s, decodeErrorFrame(errorFrame(0x004, {0, 0x20, 0, 0, 0, 0, 0, 0}))); // TX passive
        QCOMPARE(s.state, BusState::ErrorPassive);
        applyErrorFrame(s, decodeErrorFrame(errorFrame(0x040, {})));
        QCOMPARE(s.state, BusState::BusOff);
        // Counters below warning while bus-off do not bring it back: only a restart does.
        applyErrorFrame(s, decodeErrorFrame(errorFrame(0x200, {})));
        QCOMPARE(s.state, BusState::BusOff);
        applyErrorFrame(s, decodeErrorFrame(errorFrame(0x100, {})));
        QCOMPARE(s.state, BusState::ErrorActive);
        applyErrorFrame(s, decodeErrorFrame(errorFrame(0x040, {})));
        QCOMPARE(s.errorFrames, 6u);
        QCOMPARE(s.busOffEvents, 2u);
        QCOMPARE(std::string(toString(s.state)), std::string("bus-off"));
    }
    void makeErrorFrameRoundTrip()
    {
        const CanFrame f = makeErrorFrame(err::kBusOff | err::kCounters, {0, 0, 0, 0, 0, 0, 255, 7});
        QVERIFY(f.error);
        QCOMPARE(int(f.len), 8);
        const auto e = decodeErrorFrame(f);
        QVERIFY(e.busOff && e.countersValid);
        QCOMPARE(int(e.txErrorCount), 255);
        QCOMPARE(int(e.rxErrorCount), 7);
    }
};

QTEST_GUILESS_MAIN(TestCanError)
#include "tst_can_error.moc"
