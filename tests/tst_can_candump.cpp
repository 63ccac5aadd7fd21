// candump log traces: the writer's exact text, writer -> reader round trips (classic, extended,
// RTR, FD, error frames), reader errors naming the line, the tracing decorator and replay.
// (can-utils reading our traces: tst_can_canutils.cpp.)
#include "hardware/can/can_clock.hpp"
#include "hardware/can/can_error.hpp"
#include "hardware/can/candump_log.hpp"
#include "hardware/can/loopback_transport.hpp"
#include "hardware/can/trace_replay.hpp"
#include "hardware/can/tracing_transport.hpp"
#include "support/can_frames.hpp"
#include "support/status_text.hpp"
#include "support/test_support.hpp"
#include "support/verify_ok.hpp"

#include <QTemporaryDir>
#include <QtTest>
#include <fstream>
#include <optional>
#include <poll.h>
#include <random>
#include <sstream>

using namespace ns::can;
using namespace ns::can::test;

namespace {

bool receiveWithin(CanTransport& t, CanFrame& f, int timeoutMs = 5000)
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

std::string parseError(const std::string& line)
{
    TraceRecord r;
    return ns::test::statusText(parseCandumpLine(line, r));
}

} // namespace

class TestCanCandump : public QObject {
    Q_OBJECT
    QTemporaryDir tmp_;
    std::string path(const char* name) const { return tmp_.filePath(name).toStdString(); }

private slots:
    void writerText()
    {
        QCOMPARE(toCandumpLine(CanFrame::make(0x1A5, {0x0F, 0, 0, 0xA0, 0x86, 0x01, 0x00}), "can0", kT),
                 std::string("(1699999999.123456) can0 1A5#0F0000A0860100\n"));
        CanFrame ext = CanFrame::make(0x12345678, {0xDE, 0xAD, 0xBE, 0xEF});
        ext.extended = true;
        QCOMPARE(toCandumpLine(ext, "can0", kT), std::string("(1699999999.123456) can0 12345678#DEADBEEF\n"));
        CanFrame low = CanFrame::make(0x5, {});
        low.extended = true;
        QCOMPARE(toCandumpLine(low, "can1", kT), std::string("(1699999999.123456) can1 00000005#\n"));
        CanFrame rtr = CanFrame::make(0x123, {});
        rtr.rtr = true;
        QCOMPARE(toCandumpLine(rtr, "can0", kT), std::string("(1699999999.123456) can0 123#R\n"));
        rtr.len = 4;
        QCOMPARE(toCandumpLine(rtr, "can0", kT, TraceDirection::Tx),
                 std::string("(1699999999.123456) can0 123#R4 T\n"));
        QCOMPARE(toCandumpLine(fd(0x215, {0x11, 0x22, 0x33, 0x44, 0x55, 0x66}, true), "vcan0", kT, TraceDirection::Rx),
                 std::string("(1699999999.123456) vcan0 215##1112233445566 R\n"));
        QCOMPARE(toCandumpLine(fd(0x7FF, {}, false), "can0", kT), std::string("(1699999999.123456) can0 7FF##0\n"));
        QCOMPARE(toCandumpLine(makeErrorFrame(err::kBusOff), "can0", kT),
                 std::string("(1699999999.123456) can0 20000040#0000000000000000\n"));
        QCOMPARE(toCandumpLine(CanFrame::make(0x080, {}), "can0", 5000),
                 std::string("(0000000000.000005) can0 080#\n"));
        // Not representable: nothing written.
        CanFrame bad = CanFrame::make(0x100, {});
        bad.len = 9;
        QCOMPARE(toCandumpLine(bad, "can0", kT), std::string());
        QCOMPARE(toCandumpLine(fd(0x100, std::vector<std::uint8_t>(9, 0), true), "can0", kT), std::string());
    }

    void readerAcceptsCandumpVariants()
    {
        CanFrame f;
        NS_VERIFY_OK(parseCandumpFrame("123#11.22.33", f)); // long-format separators
        QCOMPARE(int(f.len), 3);
        QCOMPARE(int(f.data[2]), 0x33);
        NS_VERIFY_OK(parseCandumpFrame("123#r", f));
        QVERIFY(f.rtr);
        NS_VERIFY_OK(parseCandumpFrame("215##5AABB", f)); // FDF (4) | BRS (1) as newer kernels set
        QVERIFY(f.fd && f.brs);
        QCOMPARE(int(f.len), 2);
        NS_VERIFY_OK(parseCandumpFrame("2000000C#0000000000000000", f));
        QVERIFY(f.error);
        QCOMPARE(f.id, 0x00Cu);
        TraceRecord r;
        NS_VERIFY_OK(parseCandumpLine("(1699999999.1) can0 123#  \r", r));
        QCOMPARE(r.frame.timestampNs, 1699999999100000000LL);
        QCOMPARE(r.interface, std::string("can0"));
        QCOMPARE(r.direction, TraceDirection::Unknown);
    }

    void roundTrip()
    {
        const auto frames = sampleFrames(7, 600);
        std::stringstream log;
        for (const auto& f : frames)
            log << toCandumpLine(f, "vcan-slave", f.timestampNs, TraceDirection::Rx);
        CandumpReader reader(log);
        TraceRecord r;
        std::size_t n = 0;
        for (;;) {
            const ns::Result<bool> more = reader.next(r);
            NS_VERIFY_OK(more);
            if (!*more) break;
            const CanFrame& expected = frames[n];
            QVERIFY2(r.frame == expected, ("line " + std::to_string(n + 1)).c_str());
            QCOMPARE(r.frame.timestampNs, expected.timestampNs);
            QCOMPARE(r.interface, std::string("vcan-slave"));
            QCOMPARE(r.direction, TraceDirection::Rx);
            ++n;
        }
        QCOMPARE(n, frames.size());
    }

    void readerErrorsNameTheLine()
    {
        std::stringstream log("(1699999999.000001) can0 123#00\n"
                              "\n"
                              "# a comment\n"
                              "(1699999999.000002) can0 12G#00\n");
        CandumpReader reader(log);
        TraceRecord r;
        const ns::Result<bool> first = reader.next(r);
        QVERIFY(first.ok() && *first);
        const ns::Result<bool> bad = reader.next(r);
        QVERIFY(!bad.ok());
        QCOMPARE(bad.error().what, std::string("line 4"));
        QCOMPARE(reader.lineNumber(), std::size_t(4));
        QCOMPARE(bad.error().message(), std::string("line 4: identifier '12G' is not hexadecimal"));
        QCOMPARE(parseError("1699999999.000001 can0 123#00"),
                 std::string("expected '(' and a timestamp at the start of the line"));
        QCOMPARE(parseError("(16999x.1) can0 123#00"), std::string("timestamp '16999x.1' is not seconds.microseconds"));
        QCOMPARE(parseError("(1.000001) can0"), std::string("missing frame after the interface name 'can0'"));
        QCOMPARE(parseError("(1.000001) can0 1234#00"),
                 std::string("identifier '1234' must have 3 hex digits (standard) or 8 (extended), found 4"));
        QCOMPARE(parseError("(1.000001) can0 800#00"), std::string("standard identifier '800' exceeds 7FF"));
        QCOMPARE(parseError("(1.000001) can0 123#001"), std::string("odd number of hex digits in the data '001'"));
        QCOMPARE(parseError("(1.000001) can0 123#00X0"), std::string("'X' is not a hex digit in the data '00X0'"));
        QCOMPARE(parseError("(1.000001) can0 123#000102030405060708"),
                 std::string("more than 8 data bytes in a classic frame (CAN FD frames are written ID##F...)"));
        QCOMPARE(parseError("(1.000001) can0 123##1000102030405060708"),
                 std::string("9 data bytes is not a valid CAN FD length (0..8, 12, 16, 20, 24, 32, 48, 64)"));
        QCOMPARE(parseError("(1.000001) can0 123##"),
                 std::string("CAN FD frame '123##': expected one hex flags digit after '##'"));
        QCOMPARE(parseError("(1.000001) can0 123#R9"), std::string("remote request '123#R9': DLC '9' is not 0..8"));
        QCOMPARE(parseError("(1.000001) can0 123#00 X"),
                 std::string("unexpected text after the frame: 'X' (only T or R may follow)"));
        QCOMPARE(parseError("(1.000001) can0 123"), std::string("frame '123' has no '#' between identifier and data"));
        QCOMPARE(parseError("(1.000001) can0 E0000000#00"),
                 std::string("error frame identifier 'E0000000' has bits above the error flag"));

        const std::string file = path("bad.log");
        std::ofstream(file) << "(1.000001) can0 123#00\n(1.000002) can0 123#0\n";
        const auto read = readCandumpFile(file);
        QVERIFY(!read.ok());
        QCOMPARE(read.error().message(), file + ": line 2: odd number of hex digits in the data '0'");
        const auto missing = readCandumpFile(path("no-such.log"));
        QVERIFY(!missing.ok());
        QCOMPARE(missing.error().message(), path("no-such.log") + ": cannot open the trace");
    }

    void tracingTransportWritesBothDirections()
    {
        LoopbackOptions lo{.directory = tmp_.path().toStdString()};
        LoopbackTransport a, b;
        NS_VERIFY_OK(a.open("trace", lo));
        NS_VERIFY_OK(b.open("trace", lo));
        const std::string fileA = path("a.log"), fileB = path("b.log");
        const std::int64_t wallBefore = realtimeNs();
        const auto frames = sampleFrames(3, 60);
        {
            const auto ta = ns::test::valueOf(TracingTransport::create(a, fileA, {.interface = "can-a"}));
            const auto tb = ns::test::valueOf(TracingTransport::create(b, fileB));
            tb->setErrorMask(err::kAllClasses);
            for (auto f : frames)
                QCOMPARE(ta->send(f), SendResult::Ok);
            CanFrame got;
            for (std::size_t i = 0; i < frames.size(); ++i)
                QVERIFY(receiveWithin(*tb, got));
            tb->flush();
            QCOMPARE(tb->traceStats().written, std::uint64_t(frames.size()));
            QCOMPARE(ta->traceStats().overflow, 0u);
        } // destructors drain and close
        const std::int64_t wallAfter = realtimeNs();
        const auto sent = ns::test::readTrace(fileA);
        const auto received = ns::test::readTrace(fileB);
        QCOMPARE(sent.size(), frames.size());
        QCOMPARE(received.size(), frames.size());
        for (std::size_t i = 0; i < frames.size(); ++i) {
            QVERIFY(sent[i].frame == frames[i]);
            QVERIFY(received[i].frame == frames[i]);
            QCOMPARE(sent[i].direction, TraceDirection::Tx);
            QCOMPARE(received[i].direction, TraceDirection::Rx);
            QCOMPARE(sent[i].interface, std::string("can-a"));
            QCOMPARE(received[i].interface, std::string("loop-trace"));
            // Wall-clock times of this run (µs resolution; 1 ms slack for the clock conversion).
            QVERIFY(sent[i].frame.timestampNs >= wallBefore - 1000000 &&
                    sent[i].frame.timestampNs <= wallAfter + 1000000);
            QVERIFY(received[i].frame.timestampNs >= sent[i].frame.timestampNs - 1000000);
            if (i) QVERIFY(received[i].frame.timestampNs >= received[i - 1].frame.timestampNs);
        }
    }

    void tracingOverflowIsCounted()
    {
        LoopbackTransport a;
        NS_VERIFY_OK(a.open("overflow", {.directory = tmp_.path().toStdString()}));
        const std::string file = path("overflow.log");
        TraceStats s;
        {
            // A writer that sleeps for 10 s between rounds and a 16-entry ring: pushing 100 frames
            // at once must overflow; only close() drains again.
            TracingOptions o;
            o.ringCapacity = 16;
            o.flushInterval = std::chrono::milliseconds(10000);
            const auto t = ns::test::valueOf(TracingTransport::create(a, file, o));
            for (int i = 0; i < 100; ++i)
                QCOMPARE(t->send(CanFrame::make(0x181, {std::uint8_t(i)})), SendResult::Ok);
            QCOMPARE(a.stats().txFrames, 100u); // the frames themselves all went out
            t->close();
            s = t->traceStats();
        }
        QCOMPARE(s.traced + s.overflow, 100u);
        QVERIFY2(s.overflow >= 100 - 2 * 16, std::to_string(s.overflow).c_str());
        QCOMPARE(s.written, s.traced);
        QCOMPARE(ns::test::readTrace(file).size(), std::size_t(s.written));
    }

    void tracingToAFileThatCannotBeCreatedIsAnError()
    {
        LoopbackTransport a;
        NS_VERIFY_OK(a.open("uncreatable", {.directory = tmp_.path().toStdString()}));
        const std::string file = path("no-such-folder/trace.log");
        std::optional<ns::Result<std::unique_ptr<TracingTransport>>> t;
        QVERIFY_THROWS_NO_EXCEPTION(t.emplace(TracingTransport::create(a, file)));
        QVERIFY(!*t);
        QCOMPARE(t->error().what, "CAN trace " + file);
        QCOMPARE(t->error().why, std::string("cannot create it: No such file or directory"));
        QCOMPARE(a.send(CanFrame::make(0x100, {1})), SendResult::Ok); // the inner transport is untouched
    }

    void tracingIsArmedAndDisarmedAtRunTime()
    {
        LoopbackTransport a;
        NS_VERIFY_OK(a.open("armable", {.directory = tmp_.path().toStdString()}));
        const std::string first = path("first.log"), second = path("second.log");
        TracingTransport t(a); // in the chain, unarmed
        QVERIFY(!t.armed());
        for (int i = 0; i < 10; ++i)
            QCOMPARE(t.send(CanFrame::make(0x100, {std::uint8_t(i)})), SendResult::Ok);
        QCOMPARE(t.traceStats().traced, 0u); // nothing queued while unarmed
        NS_VERIFY_OK(t.arm(first));
        QVERIFY(t.armed() && t.traceStats().armed);
        for (int i = 0; i < 20; ++i)
            QCOMPARE(t.send(CanFrame::make(0x200, {std::uint8_t(i)})), SendResult::Ok);
        t.disarm();
        QVERIFY(!t.armed());
        QCOMPARE(t.traceStats().written, 20u);
        for (int i = 0; i < 5; ++i) // not traced: between the two traces
            QCOMPARE(t.send(CanFrame::make(0x300, {std::uint8_t(i)})), SendResult::Ok);
        NS_VERIFY_OK(t.arm(second));
        for (int i = 0; i < 7; ++i)
            QCOMPARE(t.send(CanFrame::make(0x400, {std::uint8_t(i)})), SendResult::Ok);
        NS_VERIFY_OK(t.arm(second + ".again")); // arming again finishes the trace first
        t.close();
        const auto one = ns::test::readTrace(first);
        const auto two = ns::test::readTrace(second);
        QCOMPARE(one.size(), std::size_t(20));
        QCOMPARE(two.size(), std::size_t(7));
        for (std::size_t i = 0; i < one.size(); ++i)
            QVERIFY(one[i].frame == CanFrame::make(0x200, {std::uint8_t(i)}));
        for (const auto& r : two)
            QCOMPARE(r.frame.id, 0x400u);
        QCOMPARE(ns::test::readTrace(second + ".again").size(), std::size_t(0));
        QCOMPARE(t.traceStats().overflow, 0u);
        // A file that cannot be created is refused with its name; the transport stays unarmed.
        const std::string e = ns::test::statusText(t.arm("/nonexistent-dir/x.log"));
        QVERIFY2(e.find("/nonexistent-dir/x.log") != std::string::npos, e.c_str());
        QVERIFY(!t.armed());
        QCOMPARE(t.send(CanFrame::make(0x500, {1})), SendResult::Ok);
    }

    void replay()
    {
        LoopbackOptions lo{.directory = tmp_.path().toStdString()};
        LoopbackTransport player, listener;
        NS_VERIFY_OK(player.open("replay", lo));
        NS_VERIFY_OK(listener.open("replay", lo));
        listener.setErrorMask(err::kAllClasses);
        const auto frames = sampleFrames(5, 90);
        const std::string file = writeTrace(path("replay.log"), frames, "can0"); // even: T, odd: R
        const auto records = ns::test::readTrace(file);

        ReplayResult r = replayTrace(records, player);
        // Error frames are skipped unless asked for.
        std::vector<CanFrame> expected;
        for (const auto& f : frames)
            if (!f.error) expected.push_back(f);
        QCOMPARE(r.sent, expected.size());
        QCOMPARE(r.skipped, frames.size() - expected.size());
        QCOMPARE(r.failed, std::size_t(0));
        CanFrame got;
        for (const auto& e : expected) {
            QVERIFY(receiveWithin(listener, got));
            QVERIFY(got == e);
        }

        // Only the received frames of one interface, with their original timing: three frames
        // 15 ms apart take at least 30 ms (a lower bound only).
        std::vector<TraceRecord> timed;
        for (int i = 0; i < 4; ++i) {
            TraceRecord rec;
            rec.frame = CanFrame::make(0x181 + i, {std::uint8_t(i)});
            rec.frame.timestampNs = kT + i * 15000000LL;
            rec.interface = i == 3 ? "can1" : "can0";
            rec.direction = TraceDirection::Rx;
            timed.push_back(rec);
        }
        timed.insert(timed.begin() + 1, timed[0]);
        timed[1].direction = TraceDirection::Tx;
        r = replayTrace(timed, player, {.originalTiming = true, .only = TraceDirection::Rx, .interface = "can0"});
        QCOMPARE(r.sent, std::size_t(3));
        QCOMPARE(r.skipped, std::size_t(2));
        QVERIFY2(r.elapsedS >= 0.030, std::to_string(r.elapsedS).c_str());
        for (int i = 0; i < 3; ++i) {
            QVERIFY(receiveWithin(listener, got));
            QCOMPARE(got.id, 0x181u + i);
        }
        QVERIFY(!listener.receive(got));
    }
};

QTEST_GUILESS_MAIN(TestCanCandump)
#include "tst_can_candump.moc"
