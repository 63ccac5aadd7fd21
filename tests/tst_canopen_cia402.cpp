// The CiA 402 state machine on both sides: the simulated device's transitions for every
// controlword command, and the console's Cia402Drive driving it (bring-up 0x06/0x07/0x0F, quick
// stop, disable, fault latched and reset only on an explicit request with one rising edge of
// bit 7).
#include "hardware/canopen/cia402_drive.hpp"
#include "hardware/sim/cia402_device.hpp"
#include "support/state_compare.hpp"

#include <QtTest>

using namespace ns;
using namespace ns::canopen;
using ns::sim::Cia402Device;
using S = ns::canopen::Cia402State;

namespace {

/// Puts a device in a state through legal transitions.
Cia402Device deviceIn(S s)
{
    Cia402Device d;
    auto apply = [&](std::uint16_t c) { d.applyControlword(c); };
    switch (s) {
    case S::SwitchOnDisabled: break;
    case S::ReadyToSwitchOn: apply(0x06); break;
    case S::SwitchedOn: apply(0x06), apply(0x07); break;
    case S::OperationEnabled: apply(0x06), apply(0x07), apply(0x0F); break;
    case S::QuickStopActive: apply(0x06), apply(0x07), apply(0x0F), apply(0x02); break;
    case S::FaultReactionActive: d.raiseFault(); break;
    case S::Fault: d.raiseFault(), d.completeFaultReaction(); break;
    default: break;
    }
    return d;
}

/// One cycle of console and device: the console sees the statusword, sends a controlword.
std::uint16_t cycle(Cia402Drive& console, Cia402Device& device, DriveRequest r)
{
    console.onStatusword(device.statusword());
    const std::uint16_t c = console.controlword(r);
    device.applyControlword(c);
    return c;
}

} // namespace

class TestCanopenCia402 : public QObject {
    Q_OBJECT
private slots:
    void deviceTransitionTable_data()
    {
        QTest::addColumn<int>("from");
        QTest::addColumn<int>("controlword");
        QTest::addColumn<int>("to");
        auto row = [](const char* name, S from, int c, S to) {
            QTest::newRow(name) << static_cast<int>(from) << c << static_cast<int>(to);
        };
        row("2 shutdown", S::SwitchOnDisabled, 0x06, S::ReadyToSwitchOn);
        row("disabled ignores switch on", S::SwitchOnDisabled, 0x07, S::SwitchOnDisabled);
        row("disabled ignores enable", S::SwitchOnDisabled, 0x0F, S::SwitchOnDisabled);
        row("3 switch on", S::ReadyToSwitchOn, 0x07, S::SwitchedOn);
        row("7 disable voltage", S::ReadyToSwitchOn, 0x00, S::SwitchOnDisabled);
        row("7 quick stop", S::ReadyToSwitchOn, 0x02, S::SwitchOnDisabled);
        row("4 enable operation", S::SwitchedOn, 0x0F, S::OperationEnabled);
        row("6 shutdown", S::SwitchedOn, 0x06, S::ReadyToSwitchOn);
        row("10 disable voltage", S::SwitchedOn, 0x00, S::SwitchOnDisabled);
        row("5 disable operation", S::OperationEnabled, 0x07, S::SwitchedOn);
        row("8 shutdown", S::OperationEnabled, 0x06, S::ReadyToSwitchOn);
        row("9 disable voltage", S::OperationEnabled, 0x00, S::SwitchOnDisabled);
        row("11 quick stop", S::OperationEnabled, 0x02, S::QuickStopActive);
        row("enabled holds on 0x0F", S::OperationEnabled, 0x0F, S::OperationEnabled);
        row("12 disable voltage", S::QuickStopActive, 0x00, S::SwitchOnDisabled);
        row("16 enable operation", S::QuickStopActive, 0x0F, S::OperationEnabled);
        row("quick stop holds on 0x02", S::QuickStopActive, 0x02, S::QuickStopActive);
        row("15 fault reset edge", S::Fault, 0x80, S::SwitchOnDisabled);
        row("fault ignores enable", S::Fault, 0x0F, S::Fault);
        row("fault ignores shutdown", S::Fault, 0x06, S::Fault);
        row("reaction ignores reset", S::FaultReactionActive, 0x80, S::FaultReactionActive);
    }
    void deviceTransitionTable()
    {
        QFETCH(int, from);
        QFETCH(int, controlword);
        QFETCH(int, to);
        Cia402Device d = deviceIn(static_cast<S>(from));
        QCOMPARE(static_cast<int>(d.state()), from);
        d.applyControlword(static_cast<std::uint16_t>(controlword));
        QCOMPARE(toString(d.state()), toString(static_cast<S>(to)));
        // The statusword the device reports decodes to the state it is in.
        QCOMPARE(decodeStatusword(d.statusword()), d.state());
    }

    void deviceFaultResetNeedsARisingEdge()
    {
        Cia402Device d = deviceIn(S::OperationEnabled);
        d.applyControlword(0x8F); // bit 7 already high while enabled: no fault to reset
        d.raiseFault();
        NS_COMPARE_STATE(d.state(), S::FaultReactionActive);
        d.completeFaultReaction();
        d.applyControlword(0x80); // bit 7 still high: no edge, still Fault
        NS_COMPARE_STATE(d.state(), S::Fault);
        d.applyControlword(0x00);
        d.applyControlword(0x80); // the edge
        NS_COMPARE_STATE(d.state(), S::SwitchOnDisabled);
        // External reactions: quick stop only from Operation enabled.
        Cia402Device e = deviceIn(S::SwitchedOn);
        QVERIFY(!e.externalQuickStop());
        NS_COMPARE_STATE(e.state(), S::SwitchedOn);
        Cia402Device f = deviceIn(S::OperationEnabled);
        QVERIFY(f.externalQuickStop());
        NS_COMPARE_STATE(f.state(), S::QuickStopActive);
    }

    void consoleBringsUpWith06_07_0F()
    {
        Cia402Drive console;
        Cia402Device device;
        QCOMPARE(console.controlword(DriveRequest::Enable), cw::kDisableVoltage); // state unknown yet
        std::vector<std::uint16_t> sent;
        for (int i = 0; i < 5; ++i)
            sent.push_back(cycle(console, device, DriveRequest::Enable));
        const std::vector<std::uint16_t> expected = {0x06, 0x07, 0x0F, 0x0F, 0x0F};
        QCOMPARE(sent, expected);
        NS_COMPARE_STATE(device.state(), S::OperationEnabled);
        console.onStatusword(device.statusword());
        NS_COMPARE_STATE(console.state(), S::OperationEnabled);
        NS_COMPARE_STATE(toDriveState(console.state()), DriveState::OperationEnabled);
        // Hold keeps it there.
        QCOMPARE(cycle(console, device, DriveRequest::Hold), 0x0F);
        NS_COMPARE_STATE(device.state(), S::OperationEnabled);
    }

    void quickStopHoldAndReEnable()
    {
        Cia402Drive console;
        Cia402Device device;
        for (int i = 0; i < 4; ++i)
            cycle(console, device, DriveRequest::Enable);
        QCOMPARE(cycle(console, device, DriveRequest::QuickStop), cw::kQuickStop);
        NS_COMPARE_STATE(device.state(), S::QuickStopActive);
        for (int i = 0; i < 3; ++i)
            QCOMPARE(cycle(console, device, DriveRequest::Hold), cw::kQuickStop); // stays stopped
        NS_COMPARE_STATE(device.state(), S::QuickStopActive);
        // Enable from quick stop goes through Switch-on-disabled, then up again.
        QCOMPARE(cycle(console, device, DriveRequest::Enable), cw::kDisableVoltage);
        NS_COMPARE_STATE(device.state(), S::SwitchOnDisabled);
        for (int i = 0; i < 3; ++i)
            cycle(console, device, DriveRequest::Enable);
        NS_COMPARE_STATE(device.state(), S::OperationEnabled);
        QCOMPARE(cycle(console, device, DriveRequest::Disable), cw::kDisableVoltage);
        NS_COMPARE_STATE(device.state(), S::SwitchOnDisabled);
        QCOMPARE(cycle(console, device, DriveRequest::Hold), cw::kDisableVoltage);
        NS_COMPARE_STATE(device.state(), S::SwitchOnDisabled);
    }

    void faultIsLatchedAndResetOnlyOnRequest()
    {
        Cia402Drive console;
        Cia402Device device;
        for (int i = 0; i < 4; ++i)
            cycle(console, device, DriveRequest::Enable);
        device.raiseFault();
        console.onStatusword(device.statusword());
        QVERIFY(console.faultLatched());
        device.completeFaultReaction();
        // Asking to enable, holding, quick-stopping: never a fault reset.
        for (auto r : {DriveRequest::Enable, DriveRequest::Hold, DriveRequest::QuickStop, DriveRequest::Disable,
                       DriveRequest::Enable}) {
            for (int i = 0; i < 10; ++i) {
                const std::uint16_t c = cycle(console, device, r);
                QVERIFY((c & cw::kFaultResetBit) == 0);
            }
        }
        NS_COMPARE_STATE(device.state(), S::Fault);
        QVERIFY(console.faultLatched());
        QCOMPARE(console.faultCount(), 1u);
        // The explicit request: one rising edge, the drive leaves Fault, the latch clears.
        QCOMPARE(cycle(console, device, DriveRequest::FaultReset), cw::kFaultResetBit);
        NS_COMPARE_STATE(device.state(), S::SwitchOnDisabled);
        console.onStatusword(device.statusword());
        QVERIFY(!console.faultLatched());
        for (int i = 0; i < 4; ++i)
            cycle(console, device, DriveRequest::Enable);
        NS_COMPARE_STATE(device.state(), S::OperationEnabled);
    }

    void oneEdgePerRequestEvenIfTheFaultReturns()
    {
        Cia402Drive console;
        Cia402Device device;
        device.raiseFault();
        device.completeFaultReaction();
        int edges = 0;
        std::uint16_t last = 0;
        for (int i = 0; i < 20; ++i) {
            const std::uint16_t c = cycle(console, device, DriveRequest::FaultReset);
            if ((c & cw::kFaultResetBit) && !(last & cw::kFaultResetBit)) ++edges;
            last = c;
            if (i == 5) { // the cause persists: the drive faults again while the request is held
                device.raiseFault();
                device.completeFaultReaction();
            }
        }
        QCOMPARE(edges, 1);
        NS_COMPARE_STATE(device.state(), S::Fault);
        QVERIFY(console.faultLatched());
        QCOMPARE(console.faultCount(), 2u);
        // A new request is a new edge.
        cycle(console, device, DriveRequest::Hold);
        QCOMPARE(cycle(console, device, DriveRequest::FaultReset), cw::kFaultResetBit);
        NS_COMPARE_STATE(device.state(), S::SwitchOnDisabled);
    }

    void aFaultReportedThenGoneStaysLatched()
    {
        // A drive that leaves Fault by itself (e.g. power cycled) does not clear the console's latch.
        Cia402Drive console;
        console.onStatusword(statuswordFor(S::Fault));
        console.onStatusword(statuswordFor(S::SwitchOnDisabled));
        QVERIFY(console.faultLatched());
        QCOMPARE(console.controlword(DriveRequest::Enable), cw::kDisableVoltage);
        QCOMPARE(console.controlword(DriveRequest::FaultReset), cw::kFaultResetBit);
        console.onStatusword(statuswordFor(S::SwitchOnDisabled));
        QVERIFY(!console.faultLatched());
        QCOMPARE(console.controlword(DriveRequest::Enable), cw::kShutdown);
    }
};

QTEST_GUILESS_MAIN(TestCanopenCia402)
#include "tst_canopen_cia402.moc"
