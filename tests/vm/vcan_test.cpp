// The SocketCAN transport against the real Linux CAN stack: run inside the QEMU VM of
// run_vm_test.sh, where vcan0 (CAN FD, MTU 72) and vcan1 (classic, MTU 16) are up and vcan2
// exists but is down. Plain C++ (statically linked, no Qt): its own checks and report.
#include "hardware/can/can_clock.hpp"
#include "hardware/can/can_error.hpp"
#include "hardware/can/candump_log.hpp"
#include "hardware/can/loopback_transport.hpp"
#include "hardware/can/socketcan_transport.hpp"
#include "hardware/can/tracing_transport.hpp"
#include "tests/support/status_text.hpp"

#include <cstdio>
#include <cstring>
#include <poll.h>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

using namespace ns::can;

namespace {

int checks = 0;
int failures = 0;
const char* currentTest = "";

void check(bool ok, const char* what, int line, const std::string& detail = {})
{
    ++checks;
    if (ok) return;
    ++failures;
    std::printf("FAIL %s (line %d): %s%s%s\n", currentTest, line, what, detail.empty() ? "" : " -- ", detail.c_str());
    std::fflush(stdout);
}
#define CHECK(cond) check((cond), #cond, __LINE__)
#define CHECK_MSG(cond, detail) check((cond), #cond, __LINE__, (detail))
#define CHECK_EQ_STR(a, b) check((a) == (b), #a " == " #b, __LINE__, "got '" + std::string(a) + "'")

bool receiveWithin(CanTransport& t, CanFrame& f, int timeoutMs = 3000)
{
    const std::int64_t deadline = monotonicNs() + std::int64_t(timeoutMs) * 1000000;
    while (!t.receive(f)) {
        const std::int64_t left = (deadline - monotonicNs()) / 1000000;
        if (left <= 0) return false;
        pollfd p{t.pollFd(), POLLIN, 0};
        ::poll(&p, 1, static_cast<int>(left));
    }
    return true;
}

/// Frames on vcan are delivered to the other sockets inside send(): afterwards, an empty
/// socket means nothing (more) was delivered.
bool nothingPending(CanTransport& t)
{
    CanFrame f;
    return !t.receive(f);
}

CanFrame fdFrame(std::uint32_t id, unsigned len, bool brs)
{
    CanFrame f;
    f.id = id;
    f.fd = true;
    f.brs = brs;
    f.len = static_cast<std::uint8_t>(len);
    for (unsigned i = 0; i < len; ++i)
        f.data[i] = static_cast<std::uint8_t>(0xA0 + i);
    return f;
}

void openPair(SocketCanTransport& a, SocketCanTransport& b, const char* iface, SocketCanOptions o = {})
{
    CHECK_EQ_STR(ns::test::statusText(a.open(iface, o)), "");
    CHECK_EQ_STR(ns::test::statusText(b.open(iface, o)), "");
}

void testOpenErrors()
{
    currentTest = "open errors";
    SocketCanTransport t;
    CHECK_EQ_STR(ns::test::statusText(t.open("can7")), "CAN interface 'can7': not found");
    CHECK(!t.isOpen());
    CHECK_EQ_STR(ns::test::statusText(t.open("lo")), "CAN interface 'lo': not a CAN interface");
    CHECK_EQ_STR(ns::test::statusText(t.open("vcan2")),
                 "CAN interface 'vcan2': down (bring it up: ip link set vcan2 up)");
    SocketCanOptions fd;
    fd.fd = true;
    const std::string e = ns::test::statusText(t.open("vcan1", fd));
    CHECK_MSG(e.find("CAN interface 'vcan1': not CAN FD capable (MTU 16)") == 0, e);
    CHECK_EQ_STR(ns::test::statusText(t.open("vcan1")), "");
    CHECK(t.isOpen());
    CHECK_EQ_STR(ns::test::statusText(t.open("vcan0", fd)), "");
    CHECK(t.fdEnabled());
}

void testClassic()
{
    currentTest = "classic frames between two sockets";
    SocketCanTransport a, b;
    openPair(a, b, "vcan0");
    CanFrame ext = CanFrame::make(0x1ABCDE12, {0xDE, 0xAD, 0xBE, 0xEF});
    ext.extended = true;
    CanFrame rtr = CanFrame::make(0x705, {});
    rtr.rtr = true;
    rtr.len = 1;
    const std::vector<CanFrame> frames = {CanFrame::make(0x181, {0x37, 0x02, 0x10, 0x27, 0x00, 0x00}), ext, rtr,
                                          CanFrame::make(0x000, {0x01, 0x00}), CanFrame::make(0x080, {})};
    for (const auto& f : frames)
        CHECK(a.send(f) == SendResult::Ok);
    for (const auto& expected : frames) {
        CanFrame got;
        CHECK(receiveWithin(b, got));
        CHECK_MSG(got == expected, "id " + std::to_string(expected.id));
        CHECK(!got.fd);
    }
    CHECK(nothingPending(b));
    CHECK(nothingPending(a)); // CAN_RAW_RECV_OWN_MSGS is off
    CHECK(a.stats().txFrames == frames.size());
    CHECK(b.stats().rxFrames == frames.size());
    CHECK(b.name() == "vcan0");

    // Invalid frames never reach the socket.
    CHECK(a.send(CanFrame::make(0x800, {})) == SendResult::Invalid);
    CHECK(a.send(fdFrame(0x100, 12, true)) == SendResult::Invalid); // FD on a classic socket

    currentTest = "receive own messages";
    SocketCanTransport own;
    SocketCanOptions o;
    o.receiveOwn = true;
    CHECK_EQ_STR(ns::test::statusText(own.open("vcan0", o)), "");
    CHECK(own.send(CanFrame::make(0x321, {1})) == SendResult::Ok);
    CanFrame got;
    CHECK(receiveWithin(own, got) && got.id == 0x321);
}

void testFd()
{
    currentTest = "CAN FD frames";
    SocketCanOptions o;
    o.fd = true;
    SocketCanTransport a, b, classic;
    openPair(a, b, "vcan0", o);
    CHECK_EQ_STR(ns::test::statusText(classic.open("vcan0")), "");
    const std::vector<CanFrame> frames = {fdFrame(0x215, 64, true), fdFrame(0x216, 12, false), fdFrame(0x217, 5, true),
                                          CanFrame::make(0x181, {1, 2, 3, 4, 5, 6})};
    for (const auto& f : frames)
        CHECK(a.send(f) == SendResult::Ok);
    for (const auto& expected : frames) {
        CanFrame got;
        CHECK(receiveWithin(b, got));
        CHECK_MSG(got == expected, "id " + std::to_string(expected.id));
        CHECK(got.fd == expected.fd && got.brs == expected.brs);
    }
    // A classic socket only sees the classic frame.
    CanFrame got;
    CHECK(receiveWithin(classic, got) && got.id == 0x181 && !got.fd);
    CHECK(nothingPending(classic));
    CHECK(a.send(fdFrame(0x100, 9, true)) == SendResult::Invalid); // not a valid FD length
}

void testFilters()
{
    currentTest = "CAN_RAW_FILTER";
    SocketCanTransport a, b;
    openPair(a, b, "vcan0");
    const std::array<CanFilter, 2> some{{{0x181, 0x7FF, false}, {0x700, 0x780, false}}};
    b.setFilters(some);
    CHECK(b.lastError().empty());
    for (std::uint32_t id : {0x181u, 0x182u, 0x201u, 0x705u, 0x77Fu, 0x081u})
        CHECK(a.send(CanFrame::make(id, {1})) == SendResult::Ok);
    std::vector<std::uint32_t> ids;
    CanFrame f;
    while (receiveWithin(b, f, 100))
        ids.push_back(f.id);
    CHECK((ids == std::vector<std::uint32_t>{0x181, 0x705, 0x77F}));

    const std::array<CanFilter, 1> inverted{{{0x080, 0x7FF, true}}};
    b.setFilters(inverted);
    CHECK(a.send(CanFrame::make(0x080, {})) == SendResult::Ok);
    CHECK(a.send(CanFrame::make(0x181, {})) == SendResult::Ok);
    CHECK(receiveWithin(b, f) && f.id == 0x181);
    CHECK(nothingPending(b));

    b.setFilters({}); // everything again (not the kernel's "nothing" of an empty list)
    CHECK(a.send(CanFrame::make(0x080, {})) == SendResult::Ok);
    CHECK(receiveWithin(b, f) && f.id == 0x080);

    std::vector<CanFilter> tooMany(600, CanFilter{0x100, 0x7FF, false});
    b.setFilters(tooMany);
    CHECK_MSG(b.lastError().find("too many CAN filters (600") == 0, b.lastError());
}

void testErrorFrames()
{
    currentTest = "CAN_RAW_ERR_FILTER and error frames";
    SocketCanTransport a, b;
    openPair(a, b, "vcan0");
    // The socket always listens to the bus-state classes; the caller's mask selects delivery.
    CHECK(b.kernelErrorMask() == static_cast<long long>(err::kStateClasses));
    b.setErrorMask(err::kBusOff | err::kProtocol);
    CHECK(b.lastError().empty());
    CHECK(b.kernelErrorMask() == static_cast<long long>(err::kBusOff | err::kProtocol | err::kStateClasses));

    // vcan cannot produce bus errors, but a raw socket may send an error frame (CAN_ERR_FLAG),
    // and vcan loops it back to the other sockets through their error filter.
    CHECK(a.send(makeErrorFrame(err::kController, {0, 0x20, 0, 0, 0, 0, 0, 0})) == SendResult::Ok); // TX passive
    CHECK(a.send(makeErrorFrame(err::kTxTimeout)) == SendResult::Ok);                               // not subscribed
    CHECK(a.send(makeErrorFrame(err::kProtocol, {0, 0, 0x04, 0x0A, 0, 0, 0, 0})) == SendResult::Ok);
    CHECK(a.send(makeErrorFrame(err::kBusOff)) == SendResult::Ok);
    CHECK(a.send(CanFrame::make(0x123, {7})) == SendResult::Ok);
    CanFrame f;
    CHECK(receiveWithin(b, f) && f.error && f.id == err::kProtocol);
    const CanErrorInfo info = decodeErrorFrame(f);
    CHECK(info.protocol.stuff && info.protocol.location == 0x0A);
    CHECK(receiveWithin(b, f) && f.error && f.id == err::kBusOff);
    CHECK(b.stats().state == BusState::BusOff);
    CHECK(b.stats().busOffEvents == 1);
    CHECK(receiveWithin(b, f) && !f.error && f.id == 0x123);
    CHECK(nothingPending(b));
    CHECK(b.stats().errorFrames == 3); // the TX-timeout frame never reached the socket
    CHECK(a.send(makeErrorFrame(err::kRestarted)) == SendResult::Ok);
    CHECK(nothingPending(b)); // consumed for the state, not delivered
    CHECK(b.stats().state == BusState::ErrorActive);
    CHECK(b.stats().errorFrames == 4);
    // Without any mask set, a socket still tracks the state.
    SocketCanTransport c;
    CHECK_EQ_STR(ns::test::statusText(c.open("vcan0")), "");
    CHECK(a.send(makeErrorFrame(err::kBusOff)) == SendResult::Ok);
    CHECK(nothingPending(c));
    CHECK(c.stats().state == BusState::BusOff);
}

void testNonBlockingAndTimestamps()
{
    currentTest = "non-blocking receive";
    SocketCanTransport a, b;
    openPair(a, b, "vcan0");
    CanFrame f;
    CHECK(!b.receive(f));
    pollfd p{b.pollFd(), POLLIN, 0};
    CHECK(::poll(&p, 1, 0) == 0);

    currentTest = "receive timestamps";
    const std::int64_t before = monotonicNs();
    for (int i = 0; i < 50; ++i)
        CHECK(a.send(CanFrame::make(0x181, {std::uint8_t(i)})) == SendResult::Ok);
    std::int64_t last = 0;
    for (int i = 0; i < 50; ++i) {
        CHECK(receiveWithin(b, f));
        CHECK(f.data[0] == i);
        CHECK(f.timestampNs > 0);
        CHECK(f.timestampNs >= last);
        CHECK_MSG(f.timestampNs >= before - 1000000 && f.timestampNs <= monotonicNs(),
                  std::to_string(f.timestampNs - before) + " ns after the first send");
        last = f.timestampNs;
    }
}

void testKernelDrops()
{
    currentTest = "SO_RXQ_OVFL drop counter";
    SocketCanTransport a, b;
    SocketCanOptions small;
    small.receiveBufferBytes = 1; // the kernel's minimum: a handful of frames
    CHECK_EQ_STR(ns::test::statusText(a.open("vcan0")), "");
    CHECK_EQ_STR(ns::test::statusText(b.open("vcan0", small)), "");
    int sent = 0;
    for (int i = 0; i < 400; ++i)
        sent += a.send(CanFrame::make(0x181, {std::uint8_t(i)})) == SendResult::Ok;
    CanFrame f;
    int got = 0;
    while (b.receive(f))
        ++got;
    CHECK(a.send(CanFrame::make(0x182, {})) == SendResult::Ok); // the count rides on the next frame
    CHECK(receiveWithin(b, f));
    CHECK_MSG(b.stats().rxDropped > 0, "received " + std::to_string(got) + " of " + std::to_string(sent));
    CHECK(b.stats().rxDropped + std::uint64_t(got) == std::uint64_t(sent));
}

int echoChild(const char* iface)
{
    SocketCanTransport t;
    if (!t.open(iface).ok()) return 10;
    if (t.send(CanFrame::make(0x700, {0x05})) != SendResult::Ok) return 11; // "I am up"
    CanFrame f;
    while (receiveWithin(t, f, 10000)) {
        if (f.id == 0x7FF) return 0;
        if (f.id == 0x700) continue;
        f.id += 1;
        if (t.send(f) != SendResult::Ok) return 12;
    }
    return 13;
}

void testTwoProcesses()
{
    currentTest = "two processes on vcan0";
    SocketCanTransport parent;
    CHECK_EQ_STR(ns::test::statusText(parent.open("vcan0")), "");
    std::fflush(stdout);
    const pid_t pid = ::fork();
    if (pid == 0) ::_exit(echoChild("vcan0"));
    CanFrame f;
    CHECK(receiveWithin(parent, f, 10000) && f.id == 0x700);
    int echoed = 0;
    for (int i = 0; i < 100; ++i) {
        CHECK(parent.send(CanFrame::make(0x200 + 2 * (i % 8), {std::uint8_t(i)})) == SendResult::Ok);
        if (receiveWithin(parent, f) && f.id == 0x201u + 2 * (i % 8) && f.data[0] == i) ++echoed;
    }
    CHECK(echoed == 100);
    CHECK(parent.send(CanFrame::make(0x7FF, {})) == SendResult::Ok);
    int status = 0;
    CHECK(::waitpid(pid, &status, 0) == pid && WIFEXITED(status) && WEXITSTATUS(status) == 0);
}

void testLoopbackAndTracing()
{
    currentTest = "loopback transport between processes";
    LoopbackOptions lo;
    lo.directory = "/tmp";
    LoopbackTransport parent;
    CHECK_EQ_STR(ns::test::statusText(parent.open("vm", lo)), "");
    std::fflush(stdout);
    const pid_t pid = ::fork();
    if (pid == 0) {
        LoopbackTransport t;
        if (!t.open("vm", lo).ok()) ::_exit(10);
        CanFrame f;
        if (!receiveWithin(t, f, 10000)) ::_exit(11);
        f.id += 1;
        ::_exit(t.send(f) == SendResult::Ok ? 0 : 12);
    }
    CanFrame f;
    bool echoed = false;
    // The child joins asynchronously: resend until it answers.
    for (int i = 0; i < 100 && !echoed; ++i) {
        CHECK(parent.send(fdFrame(0x300, 24, true)) == SendResult::Ok);
        echoed = receiveWithin(parent, f, 100) && f.id == 0x301 && f.len == 24;
    }
    CHECK(echoed);
    int status = 0;
    CHECK(::waitpid(pid, &status, 0) == pid && WIFEXITED(status) && WEXITSTATUS(status) == 0);

    currentTest = "tracing SocketCAN to a candump log";
    SocketCanOptions o;
    o.fd = true;
    SocketCanTransport a, b;
    openPair(a, b, "vcan0", o);
    std::vector<CanFrame> frames;
    for (int i = 0; i < 20; ++i)
        frames.push_back(i % 2 ? fdFrame(0x400 + i, 16, true) : CanFrame::make(0x400 + i, {std::uint8_t(i)}));
    {
        auto ta = TracingTransport::create(a, "/tmp/a.log"), tb = TracingTransport::create(b, "/tmp/b.log");
        CHECK_MSG(ta.ok(), ta.ok() ? "" : ta.error().message());
        CHECK_MSG(tb.ok(), tb.ok() ? "" : tb.error().message());
        if (!ta.ok() || !tb.ok()) return;
        for (const auto& fr : frames)
            CHECK((*ta)->send(fr) == SendResult::Ok);
        for (std::size_t i = 0; i < frames.size(); ++i)
            CHECK(receiveWithin(**tb, f));
    }
    const auto readSent = readCandumpFile("/tmp/a.log");
    const auto readReceived = readCandumpFile("/tmp/b.log");
    CHECK_MSG(readSent.ok(), readSent.ok() ? "" : readSent.error().message());
    CHECK_MSG(readReceived.ok(), readReceived.ok() ? "" : readReceived.error().message());
    if (!readSent.ok() || !readReceived.ok()) return;
    const auto& sent = *readSent;
    const auto& received = *readReceived;
    CHECK(sent.size() == frames.size() && received.size() == frames.size());
    for (std::size_t i = 0; i < frames.size() && i < sent.size() && i < received.size(); ++i) {
        CHECK(sent[i].frame == frames[i] && received[i].frame == frames[i]);
        CHECK(sent[i].interface == "vcan0" && sent[i].direction == TraceDirection::Tx);
        CHECK(received[i].direction == TraceDirection::Rx);
    }
}

} // namespace

int main()
{
    std::setvbuf(stdout, nullptr, _IOLBF, 0);
    std::printf("vcan_test: SocketCAN transport against the kernel's CAN stack\n");
    testOpenErrors();
    testClassic();
    testFd();
    testFilters();
    testErrorFrames();
    testNonBlockingAndTimestamps();
    testKernelDrops();
    testTwoProcesses();
    testLoopbackAndTracing();
    std::printf("vcan_test: %d checks, %d failed: %s\n", checks, failures, failures ? "FAIL" : "PASS");
    return failures ? 1 : 0;
}
