// CAN between processes on this machine: frames, filters, error frames and statistics between
// endpoints, two real processes (fork), an endpoint that closes and one that is killed.
#include "hardware/can/can_clock.hpp"
#include "hardware/can/can_error.hpp"
#include "hardware/can/loopback_transport.hpp"
#include "support/status_text.hpp"
#include "support/verify_ok.hpp"

#include <QTemporaryDir>
#include <QtTest>
#include <arpa/inet.h>
#include <csignal>
#include <dirent.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

using namespace ns::can;

namespace {

/// Waits (up to timeoutMs, a guard against hangs, not a timing check) for one frame.
bool receiveWithin(CanTransport& t, CanFrame& f, int timeoutMs = 5000)
{
    const std::int64_t deadline = monotonicNs() + std::int64_t(timeoutMs) * 1000000;
    while (true) {
        if (t.receive(f)) return true;
        const std::int64_t left = (deadline - monotonicNs()) / 1000000;
        if (left <= 0) return false;
        pollfd p{t.pollFd(), POLLIN, 0};
        ::poll(&p, 1, static_cast<int>(left));
    }
}

/// Nothing more arrives: frames sent on loopback are queued before send() returns, so after
/// the sender's send() an empty socket means nothing was delivered.
bool nothingPending(CanTransport& t)
{
    CanFrame f;
    return !t.receive(f);
}

std::vector<std::string> filesIn(const std::string& dir)
{
    std::vector<std::string> out;
    if (DIR* d = ::opendir(dir.c_str())) {
        while (dirent* e = ::readdir(d))
            if (e->d_name[0] != '.') out.push_back(e->d_name);
        ::closedir(d);
    }
    return out;
}

CanFrame fdFrame(std::uint32_t id, unsigned len, bool brs)
{
    CanFrame f;
    f.id = id;
    f.fd = true;
    f.brs = brs;
    f.len = static_cast<std::uint8_t>(len);
    for (unsigned i = 0; i < len; ++i)
        f.data[i] = static_cast<std::uint8_t>(i * 7 + 1);
    return f;
}

/// The child of the two-process test: echoes every frame with id + 1 until it gets id 0x7FF.
int echoChild(const std::string& dir)
{
    LoopbackTransport t;
    if (!t.open("echo", {.directory = dir}).ok()) return 10;
    // Announce ourselves so that the parent knows we are on the bus.
    for (int i = 0; i < 500 && t.peerCount() == 0; ++i) {
        ::usleep(10000);
        t.refreshPeers();
    }
    if (t.peerCount() == 0) return 11;
    if (t.send(CanFrame::make(0x700, {0x05})) != SendResult::Ok) return 12;
    CanFrame f;
    for (;;) {
        if (!receiveWithin(t, f, 10000)) return 13;
        if (f.id == 0x7FF) break;
        CanFrame reply = f;
        reply.id = f.id + 1;
        if (t.send(reply) != SendResult::Ok) return 14;
    }
    t.close();
    return 0;
}

} // namespace

class TestCanLoopback : public QObject {
    Q_OBJECT
    QTemporaryDir tmp_;
    LoopbackOptions opts() const { return {.directory = tmp_.path().toStdString()}; }

private slots:
    void initTestCase() { QVERIFY(tmp_.isValid()); }

    void framesOfEveryKindArrive()
    {
        LoopbackTransport a, b;
        NS_VERIFY_OK(a.open("kinds", opts()));
        NS_VERIFY_OK(b.open("kinds", opts()));
        QCOMPARE(b.peerCount(), std::size_t(1)); // b saw a when it joined
        b.setErrorMask(err::kAllClasses);

        CanFrame ext = CanFrame::make(0x1ABCDE12, {0xDE, 0xAD});
        ext.extended = true;
        CanFrame rtr = CanFrame::make(0x701, {});
        rtr.rtr = true;
        rtr.len = 1;
        const std::vector<CanFrame> frames = {CanFrame::make(0x181, {0x37, 0x02, 0x10, 0x27, 0, 0}),
                                              ext,
                                              rtr,
                                              fdFrame(0x215, 64, true),
                                              fdFrame(0x216, 12, false),
                                              CanFrame::make(0x7FF, {}),
                                              makeErrorFrame(err::kBusOff)};
        const std::int64_t before = monotonicNs();
        for (const auto& f : frames)
            QCOMPARE(a.send(f), SendResult::Ok);
        QCOMPARE(a.peerCount(), std::size_t(1)); // a learnt of b through inotify at its first send
        std::int64_t last = 0;
        for (const auto& expected : frames) {
            CanFrame got;
            QVERIFY(receiveWithin(b, got));
            QVERIFY2(got == expected, ("frame id " + std::to_string(expected.id)).c_str());
            QVERIFY(got.timestampNs >= before - 1000000); // kernel µs stamp, converted to monotonic
            QVERIFY(got.timestampNs <= monotonicNs());
            QVERIFY(got.timestampNs >= last);
            last = got.timestampNs;
        }
        QVERIFY(nothingPending(b));
        QVERIFY(nothingPending(a)); // an endpoint does not hear itself
        QCOMPARE(a.stats().txFrames, 7u);
        QCOMPARE(b.stats().rxFrames, 6u);
        QCOMPARE(b.stats().errorFrames, 1u);
        QCOMPARE(b.stats().busOffEvents, 1u);
        QCOMPARE(b.stats().state, BusState::BusOff);
        QCOMPARE(b.stats().rxDropped, 0u);
        QCOMPARE(b.name(), std::string("loop-kinds"));
    }

    void invalidFramesRefused()
    {
        LoopbackTransport a;
        NS_VERIFY_OK(a.open("invalid", opts()));
        CanFrame f = CanFrame::make(0x800, {1});
        QCOMPARE(a.send(f), SendResult::Invalid); // 12-bit standard id
        f = CanFrame::make(0x100, {1, 2, 3, 4, 5, 6, 7, 8});
        f.len = 9;
        QCOMPARE(a.send(f), SendResult::Invalid); // classic with 9 bytes
        QCOMPARE(a.send(fdFrame(0x100, 9, true)), SendResult::Invalid);
        CanFrame fdRtr = fdFrame(0x100, 8, false);
        fdRtr.rtr = true;
        QCOMPARE(a.send(fdRtr), SendResult::Invalid);
        QCOMPARE(a.send(fdFrame(0x100, 48, true)), SendResult::Ok); // nobody listening is fine
        QCOMPARE(a.stats().txFrames, 1u);
    }

    void badNamesAndDirectories()
    {
        LoopbackTransport a;
        QVERIFY(ns::test::statusText(a.open("../etc", opts())).find("invalid") != std::string::npos);
        QVERIFY(ns::test::statusText(a.open("", opts())).find("invalid") != std::string::npos);
        const std::string dir = tmp_.path().toStdString() + "/needlesteer-bus-plainfile";
        std::FILE* file = std::fopen(dir.c_str(), "w");
        QVERIFY(file);
        std::fclose(file);
        const std::string e = ns::test::statusText(a.open("plainfile", opts()));
        QVERIFY2(e.find("is not a directory") != std::string::npos, e.c_str());
        QVERIFY(!a.isOpen());
    }

    void filters()
    {
        LoopbackTransport a, b;
        NS_VERIFY_OK(a.open("filters", opts()));
        NS_VERIFY_OK(b.open("filters", opts()));
        const std::array<CanFilter, 2> only{{{0x181, 0x7FF, false}, {0x700, 0x780, false}}};
        b.setFilters(only);
        for (std::uint32_t id : {0x181u, 0x182u, 0x201u, 0x705u, 0x77Fu, 0x081u}) {
            QCOMPARE(a.send(CanFrame::make(id, {1})), SendResult::Ok);
        }
        std::vector<std::uint32_t> got;
        CanFrame f;
        while (receiveWithin(b, f, 200))
            got.push_back(f.id);
        QCOMPARE(got, (std::vector<std::uint32_t>{0x181, 0x705, 0x77F}));
        QCOMPARE(b.stats().filteredOut, 3u);
        QCOMPARE(b.stats().rxFrames, 3u);

        const std::array<CanFilter, 1> allBut{{{0x080, 0x7FF, true}}};
        b.setFilters(allBut);
        QCOMPARE(a.send(CanFrame::make(0x080, {})), SendResult::Ok);
        QCOMPARE(a.send(CanFrame::make(0x181, {2})), SendResult::Ok);
        QVERIFY(receiveWithin(b, f));
        QCOMPARE(f.id, 0x181u);
        QVERIFY(nothingPending(b));

        b.setFilters({}); // empty: everything again
        QCOMPARE(a.send(CanFrame::make(0x080, {})), SendResult::Ok);
        QVERIFY(receiveWithin(b, f));
        QCOMPARE(f.id, 0x080u);
    }

    void errorMaskSelectsDeliveryStateAlwaysTracked()
    {
        LoopbackTransport a, b;
        NS_VERIFY_OK(a.open("errors", opts()));
        NS_VERIFY_OK(b.open("errors", opts()));
        // Default mask 0: error frames are not delivered, but the bus state follows them.
        QCOMPARE(a.send(makeErrorFrame(err::kController, {0, 0x20, 0, 0, 0, 0, 0, 0})), SendResult::Ok);
        QCOMPARE(a.send(CanFrame::make(0x123, {9})), SendResult::Ok);
        CanFrame f;
        QVERIFY(receiveWithin(b, f));
        QCOMPARE(f.id, 0x123u);
        QVERIFY(!f.error);
        QCOMPARE(b.stats().state, BusState::ErrorPassive);
        QCOMPARE(b.stats().errorFrames, 1u);

        b.setErrorMask(err::kBusOff);
        QCOMPARE(a.send(makeErrorFrame(err::kProtocol, {0, 0, 0x04, 0x0A, 0, 0, 0, 0})), SendResult::Ok);
        QCOMPARE(a.send(makeErrorFrame(err::kBusOff)), SendResult::Ok);
        QVERIFY(receiveWithin(b, f));
        QVERIFY(f.error);
        QCOMPARE(f.id, err::kBusOff);
        QVERIFY(nothingPending(b));
        QCOMPARE(b.stats().busOffEvents, 1u);
        QCOMPARE(b.stats().state, BusState::BusOff);
        QCOMPARE(b.stats().errorFrames, 3u);
    }

    void busesAreIsolated()
    {
        LoopbackTransport a, b, c;
        NS_VERIFY_OK(a.open("iso-one", opts()));
        NS_VERIFY_OK(b.open("iso-one", opts()));
        NS_VERIFY_OK(c.open("iso-two", opts()));
        QCOMPARE(a.send(CanFrame::make(0x101, {1})), SendResult::Ok);
        CanFrame f;
        QVERIFY(receiveWithin(b, f));
        QVERIFY(nothingPending(c));
        QCOMPARE(c.peerCount(), std::size_t(0));
    }

    void threeEndpointsAllHear()
    {
        LoopbackTransport a, b, c;
        NS_VERIFY_OK(a.open("three", opts()));
        NS_VERIFY_OK(b.open("three", opts()));
        NS_VERIFY_OK(c.open("three", opts()));
        QCOMPARE(a.send(CanFrame::make(0x080, {})), SendResult::Ok);
        QCOMPARE(a.peerCount(), std::size_t(2));
        CanFrame f;
        QVERIFY(receiveWithin(b, f));
        QVERIFY(receiveWithin(c, f));
        QCOMPARE(c.send(CanFrame::make(0x181, {})), SendResult::Ok);
        QVERIFY(receiveWithin(a, f));
        QCOMPARE(f.id, 0x181u);
        QVERIFY(receiveWithin(b, f));
        QCOMPARE(f.id, 0x181u);
    }

    void closedEndpointLeavesTheBus()
    {
        LoopbackTransport a, b;
        NS_VERIFY_OK(a.open("leave", opts()));
        NS_VERIFY_OK(b.open("leave", opts()));
        QCOMPARE(a.send(CanFrame::make(0x100, {})), SendResult::Ok);
        QCOMPARE(a.peerCount(), std::size_t(1));
        const std::string bPath = b.endpointPath();
        QVERIFY(::access(bPath.c_str(), F_OK) == 0);
        b.close();
        QVERIFY(::access(bPath.c_str(), F_OK) != 0);
        QCOMPARE(a.send(CanFrame::make(0x100, {})), SendResult::Ok);
        QCOMPARE(a.peerCount(), std::size_t(0));
        b.close(); // twice is fine
    }

    void malformedDatagramsDropped()
    {
        LoopbackTransport a;
        NS_VERIFY_OK(a.open("malformed", opts()));
        const std::string name = a.endpointPath().substr(a.endpointPath().rfind('-') + 1);
        const int port = std::stoi(name);
        const int s = ::socket(AF_INET, SOCK_DGRAM, 0);
        sockaddr_in to{};
        to.sin_family = AF_INET;
        to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        to.sin_port = htons(static_cast<std::uint16_t>(port));
        const char junk[] = "not a CAN frame at all";
        QVERIFY(::sendto(s, junk, sizeof junk, 0, reinterpret_cast<sockaddr*>(&to), sizeof to) > 0);
        ::close(s);
        // A well-formed frame of another bus is dropped too: pretend an endpoint of bus
        // "malformed-elsewhere" lives at a's port (as after a crash and a reused port).
        LoopbackTransport other;
        NS_VERIFY_OK(other.open("malformed-elsewhere", opts()));
        const std::string forged = other.directory() + "/1-99-" + std::to_string(port);
        const int forgedFd = ::open(forged.c_str(), O_RDWR | O_CREAT, 0600);
        QVERIFY(forgedFd >= 0);
        QVERIFY(::flock(forgedFd, LOCK_EX) == 0); // held: looks alive
        other.refreshPeers();
        QCOMPARE(other.peerCount(), std::size_t(1));
        QCOMPARE(other.send(CanFrame::make(0x181, {1, 2})), SendResult::Ok);
        ::close(forgedFd);
        CanFrame f;
        QVERIFY(!receiveWithin(a, f, 200));
        QCOMPARE(a.counters().malformed, 2u);
        QCOMPARE(a.stats().rxFrames, 0u);
    }

    void overflowIsCountedAsDropped()
    {
        LoopbackTransport a, b;
        NS_VERIFY_OK(a.open("overflow", opts()));
        NS_VERIFY_OK(b.open("overflow", {.directory = tmp_.path().toStdString(), .receiveBufferBytes = 4096}));
        constexpr int kSent = 400; // far more than a 4 KiB receive buffer holds
        for (int i = 0; i < kSent; ++i)
            QCOMPARE(a.send(CanFrame::make(0x181, {std::uint8_t(i)})), SendResult::Ok);
        CanFrame f;
        while (b.receive(f)) {
        }
        QCOMPARE(a.send(CanFrame::make(0x182, {})), SendResult::Ok); // reveals the gap
        QVERIFY(receiveWithin(b, f));
        QCOMPARE(f.id, 0x182u);
        const auto s = b.stats();
        QVERIFY2(s.rxDropped > 0, "the kernel should have dropped frames beyond the buffer");
        QCOMPARE(s.rxFrames + s.rxDropped, std::uint64_t(kSent + 1));
    }

    void twoProcesses()
    {
        LoopbackTransport parent;
        NS_VERIFY_OK(parent.open("echo", opts()));
        const std::string dir = tmp_.path().toStdString();
        const pid_t pid = ::fork();
        QVERIFY(pid >= 0);
        if (pid == 0) ::_exit(echoChild(dir));

        CanFrame f;
        QVERIFY(receiveWithin(parent, f, 10000)); // the child's hello
        QCOMPARE(f.id, 0x700u);
        constexpr int kFrames = 200;
        int echoed = 0;
        for (int i = 0; i < kFrames; ++i) {
            CanFrame out = fdFrame(0x200 + (i % 16) * 2, 16, true);
            out.data[0] = static_cast<std::uint8_t>(i);
            QCOMPARE(parent.send(out), SendResult::Ok);
            QVERIFY(receiveWithin(parent, f, 10000));
            QCOMPARE(f.id, out.id + 1);
            QCOMPARE(int(f.data[0]), i);
            QVERIFY(f.fd && f.brs && f.len == 16);
            ++echoed;
        }
        QCOMPARE(echoed, kFrames);
        QCOMPARE(parent.send(CanFrame::make(0x7FF, {})), SendResult::Ok);
        int status = 0;
        QCOMPARE(::waitpid(pid, &status, 0), pid);
        QVERIFY(WIFEXITED(status));
        QCOMPARE(WEXITSTATUS(status), 0);
        QCOMPARE(parent.send(CanFrame::make(0x100, {})), SendResult::Ok);
        QCOMPARE(parent.peerCount(), std::size_t(0));
        QCOMPARE(filesIn(parent.directory()).size(), std::size_t(1)); // only ours is left
        QCOMPARE(parent.stats().rxDropped, 0u);
    }

    void killedProcessIsCleanedUp()
    {
        LoopbackTransport survivor;
        NS_VERIFY_OK(survivor.open("crash", opts()));
        const std::string dir = tmp_.path().toStdString();
        const pid_t pid = ::fork();
        QVERIFY(pid >= 0);
        if (pid == 0) {
            LoopbackTransport t;
            if (!t.open("crash", {.directory = dir}).ok()) ::_exit(10);
            t.send(CanFrame::make(0x701, {0x05}));
            for (;;)
                ::pause(); // until SIGKILL: no close, the file stays behind
        }
        CanFrame f;
        QVERIFY(receiveWithin(survivor, f, 10000));
        QCOMPARE(f.id, 0x701u);
        QCOMPARE(filesIn(survivor.directory()).size(), std::size_t(2));
        ::kill(pid, SIGKILL);
        int status = 0;
        QCOMPARE(::waitpid(pid, &status, 0), pid);
        QVERIFY(WIFSIGNALED(status));
        // The dead endpoint's file is still there until somebody sends.
        QCOMPARE(filesIn(survivor.directory()).size(), std::size_t(2));
        QCOMPARE(survivor.send(CanFrame::make(0x080, {})), SendResult::Ok);
        QCOMPARE(survivor.peerCount(), std::size_t(0));
        QCOMPARE(survivor.counters().staleRemoved, 1u);
        QCOMPARE(filesIn(survivor.directory()).size(), std::size_t(1));

        // The rig keeps running and a new console joins the same bus.
        LoopbackTransport newcomer;
        NS_VERIFY_OK(newcomer.open("crash", opts()));
        QCOMPARE(survivor.send(CanFrame::make(0x181, {1})), SendResult::Ok);
        QVERIFY(receiveWithin(newcomer, f));
        QCOMPARE(f.id, 0x181u);
    }
};

QTEST_GUILESS_MAIN(TestCanLoopback)
#include "tst_can_loopback.moc"
