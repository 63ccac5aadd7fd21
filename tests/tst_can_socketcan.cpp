// The SocketCAN transport on this host. The development and CI kernels have no CAN, so the
// transport must say so clearly; the real stack is exercised in the QEMU test (tests/vm/).
#include "hardware/can/socketcan_transport.hpp"
#include "support/status_text.hpp"

#include <QtTest>
#include <cerrno>
#include <sys/socket.h>
#include <unistd.h>

using namespace ns::can;

namespace {

/// errno of socket(PF_CAN, SOCK_RAW, CAN_RAW) on this kernel, 0 when it works.
int canSocketErrno()
{
    const int s = ::socket(PF_CAN, SOCK_RAW, 1 /* CAN_RAW */);
    if (s < 0) return errno;
    ::close(s);
    return 0;
}

} // namespace

class TestCanSocketcan : public QObject {
    Q_OBJECT
private slots:
    void clearErrorWithoutKernelSupport()
    {
        SocketCanTransport t;
        const std::string e = ns::test::statusText(t.open("can0", {.fd = true}));
        if (canSocketErrno() == EAFNOSUPPORT) {
            QCOMPARE(e, std::string("CAN interface 'can0': this kernel has no SocketCAN support (socket(PF_CAN) "
                                    "failed: EAFNOSUPPORT)"));
        } else {
            // A kernel with CAN: can0 may exist; the error path is covered by missingInterface.
            QVERIFY(e.empty() || e.find("can0") != std::string::npos);
        }
        if (!e.empty()) QVERIFY(!t.isOpen());
    }
    void missingInterface()
    {
        SocketCanTransport t;
        const std::string e = ns::test::statusText(t.open("can7"));
        if (canSocketErrno() == EAFNOSUPPORT) {
            QVERIFY2(e.find("EAFNOSUPPORT") != std::string::npos, e.c_str());
        } else {
            QCOMPARE(e, std::string("CAN interface 'can7': not found"));
        }
        QVERIFY(!t.isOpen());
    }
    void invalidInterfaceName()
    {
        SocketCanTransport t;
        QCOMPARE(ns::test::statusText(t.open("an-interface-name-too-long")),
                 std::string("CAN interface 'an-interface-name-too-long': invalid name (1 to 15 characters, no '/')"));
        QVERIFY(ns::test::statusText(t.open("")).find("invalid") != std::string::npos);
    }
    void closedTransportRefusesQuietly()
    {
        SocketCanTransport t;
        QCOMPARE(t.send(CanFrame::make(0x123, {1, 2})), SendResult::Error);
        CanFrame f;
        QVERIFY(!t.receive(f));
        QCOMPARE(t.pollFd(), -1);
        QCOMPARE(t.kernelErrorMask(), -1LL);
        const std::array<CanFilter, 1> filters{{{0x181, 0x7FF, false}}};
        t.setFilters(filters); // no socket: nothing to do, no crash
        t.setErrorMask(0x40);
        QCOMPARE(t.stats().txFrames, 0u);
    }
    void errnoNames()
    {
        QCOMPARE(errnoName(EAFNOSUPPORT), std::string("EAFNOSUPPORT"));
        QCOMPARE(errnoName(ENODEV), std::string("ENODEV"));
        QCOMPARE(errnoName(ENOBUFS), std::string("ENOBUFS"));
    }
};

QTEST_GUILESS_MAIN(TestCanSocketcan)
#include "tst_can_socketcan.moc"
