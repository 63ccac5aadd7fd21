// Golden frames of the CANopen subset. Every expected byte is written by hand from CiA 301
// (NMT, SYNC, EMCY, heartbeat, SDO expedited) and CiA 402 (controlword / statusword) and the
// fixed PDO mapping of CAN_PROTOCOL.md, not produced by the encoder. Decoders refuse frames of
// the wrong length or kind.
#include "hardware/canopen/canopen_codec.hpp"
#include "hardware/canopen/cob_id.hpp"

#include <QtTest>
#include <initializer_list>

using namespace ns::canopen;

namespace ns::canopen {
// QCOMPARE's words for a classification (found by argument-dependent lookup).
char* toString(const CobId& c)
{
    return qstrdup(
        QString::asprintf("{%s, node %u, base 0x%03X}", toString(c.function), c.node, c.base).toUtf8().constData());
}
} // namespace ns::canopen
using ns::can::CanFrame;

namespace {
/// True when f is exactly COB-ID id with these bytes (the rest of data untouched = zero).
bool isFrame(const CanFrame& f, std::uint32_t id, std::initializer_list<std::uint8_t> bytes)
{
    if (f.id != id || f.len != bytes.size() || f.extended || f.rtr || f.error) return false;
    std::size_t i = 0;
    for (auto b : bytes)
        if (f.data[i++] != b) return false;
    return true;
}
std::string dump(const CanFrame& f)
{
    char buf[256];
    int n = std::snprintf(buf, sizeof buf, "%03X#", f.id);
    for (int i = 0; i < f.len; ++i)
        n += std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), "%02X",
                           f.data[static_cast<std::size_t>(i)]);
    return buf;
}
} // namespace

#define QVERIFY_FRAME(f, id, ...) QVERIFY2(isFrame((f), (id), __VA_ARGS__), dump(f).c_str())

class TestCanopenCodec : public QObject {
    Q_OBJECT
private slots:
    void nmtCommands()
    {
        // CiA 301 7.2.8.3.1: COB-ID 0x000, byte 0 command specifier, byte 1 node id (0 = all).
        QVERIFY_FRAME(encodeNmt(NmtCommand::Start, 0x11), 0x000, {0x01, 0x11});
        QVERIFY_FRAME(encodeNmt(NmtCommand::Stop, 0x05), 0x000, {0x02, 0x05});
        QVERIFY_FRAME(encodeNmt(NmtCommand::EnterPreOperational, 0x00), 0x000, {0x80, 0x00});
        QVERIFY_FRAME(encodeNmt(NmtCommand::ResetNode, 0x16), 0x000, {0x81, 0x16});
        QVERIFY_FRAME(encodeNmt(NmtCommand::ResetCommunication, 0x00), 0x000, {0x82, 0x00});
        NmtCommand c{};
        std::uint8_t id = 0xFF;
        QVERIFY(decodeNmt(CanFrame::make(0x000, {0x81, 0x13}), c, id));
        QCOMPARE(c, NmtCommand::ResetNode);
        QCOMPARE(id, 0x13);
        QVERIFY(!decodeNmt(CanFrame::make(0x000, {0x03, 0x13}), c, id)); // no such command
        QVERIFY(!decodeNmt(CanFrame::make(0x000, {0x01}), c, id));       // DLC 1
        QVERIFY(!decodeNmt(CanFrame::make(0x000, {0x01, 0x80}), c, id)); // node id 128
        QVERIFY(!decodeNmt(CanFrame::make(0x001, {0x01, 0x11}), c, id)); // not the NMT COB-ID
    }

    void syncAndHeartbeat()
    {
        QVERIFY_FRAME(encodeSync(), 0x080, {});
        // Heartbeat 0x700 + id, one byte: 0x00 boot-up, 0x04 stopped, 0x05 operational, 0x7F pre-operational.
        QVERIFY_FRAME(encodeHeartbeat(0x15, NmtWireState::Operational), 0x715, {0x05});
        QVERIFY_FRAME(encodeHeartbeat(0x11, NmtWireState::BootUp), 0x711, {0x00});
        QVERIFY_FRAME(encodeHeartbeat(0x7F, NmtWireState::PreOperational), 0x77F, {0x7F});
        QVERIFY_FRAME(encodeHeartbeat(0x01, NmtWireState::Stopped), 0x701, {0x04});
        std::uint8_t id = 0;
        NmtWireState s{};
        QVERIFY(decodeHeartbeat(CanFrame::make(0x713, {0x7F}), id, s));
        QCOMPARE(id, 0x13);
        QCOMPARE(s, NmtWireState::PreOperational);
        QVERIFY(decodeHeartbeat(CanFrame::make(0x713, {0x85}), id, s)); // node-guarding toggle bit ignored
        QCOMPARE(s, NmtWireState::Operational);
        QVERIFY(!decodeHeartbeat(CanFrame::make(0x713, {0x06}), id, s));       // no such state
        QVERIFY(!decodeHeartbeat(CanFrame::make(0x713, {0x05, 0x00}), id, s)); // DLC 2
        QVERIFY(!decodeHeartbeat(CanFrame::make(0x700, {0x05}), id, s));       // node 0
    }

    void emcy()
    {
        // CiA 301 7.2.7.3: 0x080 + id; error code (u16 LE), error register 0x1001, 5 vendor bytes.
        Emcy e;
        e.errorCode = 0x8611;
        e.errorRegister = 0x21;
        e.vendor[0] = 0xDE;
        e.vendor[4] = 0xAD;
        QVERIFY_FRAME(encodeEmcy(0x12, e), 0x092, {0x11, 0x86, 0x21, 0xDE, 0x00, 0x00, 0x00, 0xAD});
        std::uint8_t id = 0;
        Emcy d;
        QVERIFY(decodeEmcy(CanFrame::make(0x096, {0x01, 0xFF, 0x81, 0, 0, 0, 0, 0}), id, d));
        QCOMPARE(id, 0x16);
        QCOMPARE(d.errorCode, 0xFF01);
        QCOMPARE(d.errorRegister, 0x81);
        QCOMPARE(std::string(describeEmcy(0xFF01)), std::string("force sensor overload"));
        QCOMPARE(std::string(describeEmcy(0x8611)), std::string("following error"));
        QCOMPARE(std::string(describeEmcy(0x3456)), std::string("voltage error"));    // by class
        QVERIFY(!decodeEmcy(CanFrame::make(0x092, {0x11, 0x86, 0x21}), id, d));       // DLC 3
        QVERIFY(!decodeEmcy(CanFrame::make(0x080, {0, 0, 0, 0, 0, 0, 0, 0}), id, d)); // that is SYNC
    }

    void sdoDownloadRequests()
    {
        // CiA 301 7.2.4.3.3, initiate download, expedited, size indicated:
        // byte 0 = 001 0 nn 1 1 (ccs 1, n = 4 - size), index LE, sub-index, data LE.
        Sdo s;
        s.kind = SdoKind::InitiateDownload;
        s.index = 0x6060;
        s.subIndex = 0;
        s.data = 8;
        s.size = 1;
        QVERIFY_FRAME(encodeSdoRequest(0x13, s), 0x613, {0x2F, 0x60, 0x60, 0x00, 0x08, 0x00, 0x00, 0x00});
        s.index = 0x1017;
        s.data = 20;
        s.size = 2;
        QVERIFY_FRAME(encodeSdoRequest(0x01, s), 0x601, {0x2B, 0x17, 0x10, 0x00, 0x14, 0x00, 0x00, 0x00});
        s.index = 0x1016;
        s.subIndex = 1;
        s.data = 0x007F001E; // console 0x7F, 30 ms
        s.size = 4;
        QVERIFY_FRAME(encodeSdoRequest(0x11, s), 0x611, {0x23, 0x16, 0x10, 0x01, 0x1E, 0x00, 0x7F, 0x00});
        s.index = 0x607D;
        s.subIndex = 2;
        s.data = static_cast<std::uint32_t>(-40000); // 0xFFFF63C0
        s.size = 4;
        QVERIFY_FRAME(encodeSdoRequest(0x14, s), 0x614, {0x23, 0x7D, 0x60, 0x02, 0xC0, 0x63, 0xFF, 0xFF});
        // 3 bytes: n = 1 -> 0x27.
        s.data = 0x123456;
        s.size = 3;
        QVERIFY_FRAME(encodeSdoRequest(0x14, s), 0x614, {0x27, 0x7D, 0x60, 0x02, 0x56, 0x34, 0x12, 0x00});
    }

    void sdoUploadAndResponses()
    {
        Sdo s;
        s.kind = SdoKind::InitiateUpload; // ccs 2: 0x40, reserved data bytes zero
        s.index = 0x1000;
        s.subIndex = 0;
        QVERIFY_FRAME(encodeSdoRequest(0x11, s), 0x611, {0x40, 0x00, 0x10, 0x00, 0x00, 0x00, 0x00, 0x00});
        // Upload response (scs 2), expedited, 4 bytes: 0x43; device type 0x00020192 (CiA 402 servo).
        s.kind = SdoKind::UploadResponse;
        s.data = 0x00020192;
        s.size = 4;
        QVERIFY_FRAME(encodeSdoResponse(0x11, s), 0x591, {0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00});
        // Download response (scs 3): 0x60.
        s.kind = SdoKind::DownloadResponse;
        s.index = 0x6060;
        QVERIFY_FRAME(encodeSdoResponse(0x13, s), 0x593, {0x60, 0x60, 0x60, 0x00, 0x00, 0x00, 0x00, 0x00});
        // Abort (cs 4): 0x80, abort code LE.
        s.kind = SdoKind::Abort;
        s.index = 0x2000;
        s.subIndex = 0;
        s.data = 0x06020000;
        QVERIFY_FRAME(encodeSdoResponse(0x11, s), 0x591, {0x80, 0x00, 0x20, 0x00, 0x00, 0x00, 0x02, 0x06});

        Sdo d;
        // A 2-byte expedited upload response: 0x4B; the data beyond the size is not part of the value.
        QVERIFY(decodeSdo(CanFrame::make(0x593, {0x4B, 0x17, 0x10, 0x00, 0x14, 0x00, 0xEE, 0xEE}), d));
        QCOMPARE(d.kind, SdoKind::UploadResponse);
        QCOMPARE(d.index, 0x1017);
        QCOMPARE(d.size, 1 + 1);
        QCOMPARE(d.data, 20u);
        QVERIFY(decodeSdo(CanFrame::make(0x593, {0x4F, 0x60, 0x60, 0x00, 0x0A, 0xEE, 0xEE, 0xEE}), d));
        QCOMPARE(d.size, 1);
        QCOMPARE(d.data, 10u);
        QVERIFY(decodeSdo(CanFrame::make(0x591, {0x80, 0x60, 0x60, 0x00, 0x30, 0x00, 0x09, 0x06}), d));
        QCOMPARE(d.kind, SdoKind::Abort);
        QCOMPARE(d.data, 0x06090030u);
        QCOMPARE(std::string(describeSdoAbort(d.data)), std::string("invalid value for parameter"));
        QCOMPARE(std::string(describeSdoAbort(0x05040000)), std::string("SDO protocol timed out"));
        QCOMPARE(std::string(describeSdoAbort(0x06010002)), std::string("attempt to write a read only object"));
        QCOMPARE(std::string(describeSdoAbort(0x12345678)), std::string("unknown abort code"));
        QVERIFY(decodeSdo(CanFrame::make(0x613, {0x2F, 0x60, 0x60, 0x00, 0x08, 0, 0, 0}), d));
        QCOMPARE(d.kind, SdoKind::InitiateDownload);
        QCOMPARE(d.size, 1);
        // Refused: DLC 7, a segmented (not expedited) upload response, an upload response on the
        // request COB-ID (an upload request with its reserved bits set), a download request on the
        // response COB-ID, a COB-ID outside SDO, reserved bits in an abort or a download response.
        QVERIFY(!decodeSdo(CanFrame::make(0x591, {0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02}), d));
        QVERIFY(!decodeSdo(CanFrame::make(0x591, {0x41, 0x00, 0x10, 0x00, 0x10, 0x00, 0x00, 0x00}), d));
        QVERIFY(!decodeSdo(CanFrame::make(0x611, {0x43, 0x00, 0x10, 0x00, 0, 0, 0, 0}), d));
        QVERIFY(!decodeSdo(CanFrame::make(0x591, {0x2F, 0x60, 0x60, 0x00, 0x08, 0, 0, 0}), d));
        QVERIFY(!decodeSdo(CanFrame::make(0x491, {0x43, 0x00, 0x10, 0x00, 0, 0, 0, 0}), d));
        QVERIFY(!decodeSdo(CanFrame::make(0x591, {0x81, 0x00, 0x10, 0x00, 0, 0, 0x02, 0x06}), d));
        QVERIFY(!decodeSdo(CanFrame::make(0x591, {0x61, 0x00, 0x10, 0x00, 0, 0, 0, 0}), d));
    }

    void pdos()
    {
        // RPDO1 of a CSP drive: controlword 0x000F (enable operation), target 100000 = 0x000186A0.
        QVERIFY_FRAME(encodeCspRpdo(0x11, {0x000F, 100000}), 0x211, {0x0F, 0x00, 0xA0, 0x86, 0x01, 0x00});
        // Negative target: -2 = 0xFFFFFFFE.
        QVERIFY_FRAME(encodeCspRpdo(0x15, {0x0006, -2}), 0x215, {0x06, 0x00, 0xFE, 0xFF, 0xFF, 0xFF});
        // RPDO1 of a CST drive: controlword, target torque -250 per mille = 0xFF06, two zero bytes.
        QVERIFY_FRAME(encodeCstRpdo(0x01, {0x000F, -250}), 0x201, {0x0F, 0x00, 0x06, 0xFF, 0x00, 0x00});
        // With the fault-reset bit: 0x0080.
        QVERIFY_FRAME(encodeCstRpdo(0x05, {0x0080, 0}), 0x205, {0x80, 0x00, 0x00, 0x00, 0x00, 0x00});
        // TPDO1: statusword 0x1637 (operation enabled + voltage, remote, following), position -1.
        QVERIFY_FRAME(encodeDriveTpdo(0x11, {0x1637, -1}), 0x191, {0x37, 0x16, 0xFF, 0xFF, 0xFF, 0xFF});
        // Force sensor TPDO: 1234 mN = 0x000004D2, status: overload + counter 0x2A.
        QVERIFY_FRAME(encodeForceTpdo(0x16, {1234, 0x2A01}), 0x196, {0xD2, 0x04, 0x00, 0x00, 0x01, 0x2A});

        CspCommand csp;
        QVERIFY(decodeCspRpdo(CanFrame::make(0x214, {0x0F, 0x00, 0x40, 0x9C, 0x00, 0x00}), csp));
        QCOMPARE(csp.controlword, 0x000F);
        QCOMPARE(csp.targetPosition, 40000);
        CstCommand cst;
        QVERIFY(decodeCstRpdo(CanFrame::make(0x203, {0x07, 0x00, 0xE8, 0x03, 0x00, 0x00}), cst));
        QCOMPARE(cst.targetTorquePerMille, 1000);
        QVERIFY(!decodeCstRpdo(CanFrame::make(0x203, {0x07, 0x00, 0xE8, 0x03, 0x01, 0x00}), cst)); // padding
        DriveFeedback fb;
        QVERIFY(decodeDriveTpdo(CanFrame::make(0x193, {0x27, 0x02, 0x78, 0x56, 0x34, 0x12}), fb));
        QCOMPARE(fb.statusword, 0x0227);
        QCOMPARE(fb.positionActual, 0x12345678);
        QVERIFY(!decodeDriveTpdo(CanFrame::make(0x193, {0x27, 0x02, 0x78, 0x56, 0x34}), fb)); // DLC 5
        ForceSample fs;
        QVERIFY(decodeForceTpdo(CanFrame::make(0x196, {0x18, 0xFC, 0xFF, 0xFF, 0x02, 0x07}), fs));
        QCOMPARE(fs.forceMilliNewton, -1000);
        QCOMPARE(fs.status & kForceFaultBit, kForceFaultBit);
        QCOMPARE(forceCounter(fs.status), 7);
        // A CAN FD frame carrying the same 6 bytes decodes the same way.
        CanFrame fd = CanFrame::make(0x193, {0x27, 0x02, 0x78, 0x56, 0x34, 0x12});
        fd.fd = fd.brs = true;
        QVERIFY(decodeDriveTpdo(fd, fb));
        // Remote frames are not data.
        CanFrame rtr = CanFrame::make(0x193, {0, 0, 0, 0, 0, 0});
        rtr.rtr = true;
        QVERIFY(!decodeDriveTpdo(rtr, fb));
    }

    void cia402Statusword()
    {
        // CiA 402 statusword table (bits 6, 5, 3, 2, 1, 0), with other bits set as drives do.
        QCOMPARE(decodeStatusword(0x0000), Cia402State::NotReadyToSwitchOn);
        QCOMPARE(decodeStatusword(0x0250), Cia402State::SwitchOnDisabled);    // 0x40 + voltage + remote
        QCOMPARE(decodeStatusword(0x0231), Cia402State::ReadyToSwitchOn);     // 0x21
        QCOMPARE(decodeStatusword(0x0233), Cia402State::SwitchedOn);          // 0x23
        QCOMPARE(decodeStatusword(0x1637), Cia402State::OperationEnabled);    // 0x27
        QCOMPARE(decodeStatusword(0x0217), Cia402State::QuickStopActive);     // 0x07
        QCOMPARE(decodeStatusword(0x021F), Cia402State::FaultReactionActive); // 0x0F
        QCOMPARE(decodeStatusword(0x2208), Cia402State::Fault);               // 0x08 + following error
        QCOMPARE(decodeStatusword(0x0068), Cia402State::Unknown);
        for (auto s : {Cia402State::NotReadyToSwitchOn, Cia402State::SwitchOnDisabled, Cia402State::ReadyToSwitchOn,
                       Cia402State::SwitchedOn, Cia402State::OperationEnabled, Cia402State::QuickStopActive,
                       Cia402State::FaultReactionActive, Cia402State::Fault})
            QCOMPARE(decodeStatusword(statuswordFor(s)), s);
        // Controlword commands (CiA 402 "command coding").
        QCOMPARE(cw::kShutdown, 0x0006);
        QCOMPARE(cw::kSwitchOn, 0x0007);
        QCOMPARE(cw::kEnableOperation, 0x000F);
        QCOMPARE(cw::kQuickStop, 0x0002);
        QCOMPARE(cw::kFaultResetBit, 0x0080);
    }
    // The COB-ID classifier: every function code of the rig's CANopen subset with node ids 1 and
    // 127 (0 is not a node under a node function), NMT and SYNC, and the boundary ids.
    void cobIdClassifier()
    {
        static_assert(classifyCobId(0x181).function == CobFunction::Tpdo1); // constexpr
        const CobFunction nodeFunctions[] = {CobFunction::Emcy,  CobFunction::Tpdo1, CobFunction::Rpdo1,
                                             CobFunction::SdoTx, CobFunction::SdoRx, CobFunction::Heartbeat};
        const std::uint32_t bases[] = {kEmcyBase, kTpdo1Base, kRpdo1Base, kSdoTxBase, kSdoRxBase, kHeartbeatBase};
        for (std::size_t i = 0; i < std::size(bases); ++i) {
            for (std::uint8_t node : {std::uint8_t{1}, std::uint8_t{0x13}, std::uint8_t{127}}) {
                const CobId c = classifyCobId(bases[i] + node);
                QVERIFY2(c.function == nodeFunctions[i], toString(nodeFunctions[i]));
                QCOMPARE(c.node, node);
                QCOMPARE(c.base, bases[i]);
                QCOMPARE(cobIdOf(c.function, c.node), bases[i] + node);
            }
            // Node id 0 under a node function is no node (0x080 is SYNC, below).
            if (bases[i] != kSyncCobId) {
                QCOMPARE(classifyCobId(bases[i]).function, CobFunction::Other);
                QCOMPARE(classifyCobId(bases[i]).node, std::uint8_t{0});
            }
        }
        QCOMPARE(classifyCobId(0x000), (CobId{CobFunction::Nmt, 0, 0x000}));
        QCOMPARE(classifyCobId(0x080), (CobId{CobFunction::Sync, 0, 0x080}));
        QCOMPARE(classifyCobId(0x081), (CobId{CobFunction::Emcy, 1, 0x080}));
        // A configured SYNC COB-ID: 0x080 is then no SYNC, and the configured id is SYNC whatever its bits.
        QCOMPARE(classifyCobId(0x080, 0x090).function, CobFunction::Other);
        QCOMPARE(classifyCobId(0x090, 0x090), (CobId{CobFunction::Sync, 0, 0x080}));
        QCOMPARE(classifyCobId(0x091, 0x090).function, CobFunction::Emcy);
        QCOMPARE(cobIdOf(CobFunction::Sync, 5, 0x090), 0x090u);
        // Boundaries: the last id of one function and the first of the next.
        QCOMPARE(classifyCobId(0x07F), (CobId{CobFunction::Other, 0x7F, 0x000})); // NMT function, a node id
        QCOMPARE(classifyCobId(0x0FF), (CobId{CobFunction::Emcy, 0x7F, 0x080}));
        QCOMPARE(classifyCobId(0x100).function, CobFunction::Other); // TIME
        QCOMPARE(classifyCobId(0x17F).function, CobFunction::Other);
        QCOMPARE(classifyCobId(0x180).function, CobFunction::Other);
        QCOMPARE(classifyCobId(0x1FF), (CobId{CobFunction::Tpdo1, 0x7F, 0x180}));
        QCOMPARE(classifyCobId(0x27F), (CobId{CobFunction::Rpdo1, 0x7F, 0x200}));
        QCOMPARE(classifyCobId(0x281), (CobId{CobFunction::Other, 1, 0x280})); // TPDO2: not the rig's
        QCOMPARE(classifyCobId(0x57F), (CobId{CobFunction::Other, 0x7F, 0x500}));
        QCOMPARE(classifyCobId(0x5FF), (CobId{CobFunction::SdoTx, 0x7F, 0x580}));
        QCOMPARE(classifyCobId(0x67F), (CobId{CobFunction::SdoRx, 0x7F, 0x600}));
        QCOMPARE(classifyCobId(0x680).function, CobFunction::Other);
        QCOMPARE(classifyCobId(0x6FF).function, CobFunction::Other);
        QCOMPARE(classifyCobId(0x700).function, CobFunction::Other);
        QCOMPARE(classifyCobId(0x77F), (CobId{CobFunction::Heartbeat, 0x7F, 0x700}));
        QCOMPARE(classifyCobId(0x780).function, CobFunction::Other);
        QCOMPARE(classifyCobId(0x7E5).function, CobFunction::Other); // LSS
        QCOMPARE(classifyCobId(0x7FF).function, CobFunction::Other);
        // More than 11 bits is no CANopen COB-ID.
        QCOMPARE(classifyCobId(0x800), CobId{});
        QCOMPARE(classifyCobId(0x881), CobId{});
        QCOMPARE(classifyCobId(0xFFFFFFFFu), CobId{});
        QCOMPARE(cobIdOf(CobFunction::Other, 1), 0u);
    }
};

QTEST_GUILESS_MAIN(TestCanopenCodec)
#include "tst_canopen_codec.moc"
