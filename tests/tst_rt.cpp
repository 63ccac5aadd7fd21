// The real-time building blocks: latency histogram, loop statistics, the seqlock snapshot,
// the SPSC ring, the periodic runner (real and simulated time) and the bare timer-loop baseline.
#include "core/rt/bare_timer_loop.hpp"
#include "core/rt/latency_histogram.hpp"
#include "core/rt/loop_stats.hpp"
#include "core/rt/periodic_thread.hpp"
#include "core/rt/snapshot_buffer.hpp"
#include "core/rt/spsc_ring.hpp"
#include "support/verify_ok.hpp"

#include <QtTest>
#include <atomic>
#include <fstream>
#include <limits>
#include <pthread.h>
#include <random>
#include <sched.h>
#include <sys/mman.h>
#include <thread>
#include <vector>

using namespace ns;

namespace {

struct Payload {
    std::uint64_t sequence = 0;
    std::array<double, 37> values{}; // odd size: exercises the partial last word
    std::uint32_t tag = 0;
};

long vmLockedKb()
{
    std::ifstream in("/proc/self/status");
    std::string key;
    while (in >> key) {
        if (key == "VmLck:") {
            long kb = 0;
            in >> kb;
            return kb;
        }
    }
    return -1;
}

} // namespace

class TestRt : public QObject {
    Q_OBJECT
private slots:
    void histogramBinsBoundTheValue()
    {
        std::mt19937_64 rng(7);
        for (int i = 0; i < 200000; ++i) {
            const std::int64_t v = static_cast<std::int64_t>(rng() >> (rng() % 35 + 25));
            const std::size_t b = LatencyHistogram::binOf(v);
            QVERIFY(b < LatencyHistogram::kBins);
            const std::int64_t upper = LatencyHistogram::binUpperEdge(b);
            QVERIFY2(upper >= v, qPrintable(QString("v=%1 upper=%2").arg(v).arg(upper)));
            QVERIFY(static_cast<double>(upper - v) <= static_cast<double>(v) / 64.0 + 1.0);
            if (b > 0) QVERIFY(LatencyHistogram::binUpperEdge(b - 1) < v);
        }
        for (std::size_t b = 1; b < LatencyHistogram::kBins; ++b)
            QVERIFY(LatencyHistogram::binUpperEdge(b) > LatencyHistogram::binUpperEdge(b - 1));
    }
    void histogramPercentilesOfAKnownSet()
    {
        LatencyHistogram h;
        for (std::int64_t v = 1; v <= 100000; ++v)
            h.record(v * 10); // 10 ns .. 1 ms
        const Percentiles p = h.percentiles();
        QCOMPARE(p.count, std::uint64_t{100000});
        QVERIFY(std::abs(p.p50 - 500e-6) <= 500e-6 / 64);
        QVERIFY(p.p50 >= 500e-6);
        QVERIFY(std::abs(p.p99 - 990e-6) <= 990e-6 / 64);
        QVERIFY(std::abs(p.p999 - 999e-6) <= 999e-6 / 64);
        QCOMPARE(p.max, 1e-3);
        QVERIFY(std::abs(p.mean - 500.005e-6) < 1e-9);
        QCOMPARE(h.quantileNs(0.5), static_cast<std::int64_t>(std::clamp(p.p50 * 1e9, 0.0, 1e12) + 0.5));
        h.record(-5);
        QCOMPARE(h.negatives(), std::uint64_t{1});
        QCOMPARE(h.minNs(), std::int64_t{0});
        LatencyHistogram other;
        other.record(5'000'000);
        h.merge(other);
        QCOMPARE(h.maxNs(), std::int64_t{5'000'000});
        QCOMPARE(h.count(), std::uint64_t{100002});
        LatencyHistogram empty;
        QCOMPARE(empty.percentiles().p99, 0.0);
    }
    void loopStatsMissesStreaksAndIterations()
    {
        LoopStats s;
        const std::int64_t T = 1'000'000;
        std::int64_t deadline = 0;
        // 10 on-time cycles (wake 20 us late, 100 us of work), 3 overruns, then on time again.
        for (int i = 0; i < 16; ++i) {
            const bool overrun = i >= 10 && i < 13;
            const std::int64_t wake = deadline + 20'000;
            const std::int64_t end = wake + (overrun ? 1'200'000 : 100'000);
            s.recordCycle({deadline, wake, end, T, i % 3});
            deadline += T;
        }
        const LoopStatsSummary sum = s.summary();
        QCOMPARE(sum.cycles, std::uint64_t{16});
        QCOMPARE(sum.deadlineMisses, std::uint64_t{3});
        QCOMPARE(sum.maxOverrunStreak, 3u);
        QCOMPARE(sum.overrunStreak, 0u);
        QVERIFY(std::abs(sum.periodError.p50 - 20e-6) < 20e-6 / 64 + 1e-9);
        QVERIFY(std::abs(sum.computeTime.max - 1.2e-3) < 1e-12);
        QCOMPARE(sum.periodJitter.max, 0.0); // wakes exactly one period apart
        QCOMPARE(sum.fkIterations.count, std::uint64_t{16});
        QCOMPARE(sum.fkIterations.max, 2);
        QCOMPARE(sum.fkIterations.p50, 1);
        s.recordCycle({deadline, deadline, deadline + 2 * T, T, -1});
        QCOMPARE(s.overrunStreak(), 1u);
        QCOMPARE(s.summary().fkIterations.count, std::uint64_t{16}); // -1: not reported
    }
    // A window of the statistics (a phase of a run): restarted, it counts only the cycles after it,
    // with its own percentiles; the totals go on.
    void loopStatsWindowRestartsAndTotalsGoOn()
    {
        LoopStats s;
        const std::int64_t T = 1'000'000;
        std::int64_t deadline = 0;
        const auto run = [&](int cycles, std::int64_t late, std::int64_t work) {
            for (int i = 0; i < cycles; ++i) {
                s.recordCycle({deadline, deadline + late, deadline + late + work, T, -1});
                deadline += T;
            }
        };
        run(100, 300'000, 100'000);                              // a bad phase: 300 us late
        QCOMPARE(s.summary().window.cycles, std::uint64_t{100}); // the first window: since the start
        s.restartWindow(7);
        run(50, 20'000, 1'200'000); // a good phase's wake-ups, all overruns
        const LoopStatsSummary sum = s.summary();
        QCOMPARE(sum.cycles, std::uint64_t{150});
        QCOMPARE(sum.window.epoch, std::uint64_t{7});
        QCOMPARE(sum.window.cycles, std::uint64_t{50});
        QCOMPARE(sum.window.deadlineMisses, std::uint64_t{50});
        QCOMPARE(sum.deadlineMisses, std::uint64_t{50});
        QVERIFY2(std::abs(sum.window.periodError.p99 - 20e-6) < 20e-6 / 64 + 1e-9,
                 qPrintable(QString::number(sum.window.periodError.p99)));
        QVERIFY(std::abs(sum.window.periodError.max - 20e-6) < 1e-12); // the bad phase is not in it
        QVERIFY(std::abs(sum.periodError.max - 300e-6) < 1e-12);       // but in the totals
        QVERIFY(std::abs(sum.window.computeTime.p50 - 1.2e-3) < 1.2e-3 / 64);
        s.recordSkipped(3);
        QCOMPARE(s.summary().window.skippedPeriods, std::uint64_t{3});
        s.restartWindow(8);
        QCOMPARE(s.summary().window.cycles, std::uint64_t{0});
        QCOMPARE(s.summary().window.periodError.count, std::uint64_t{0});
    }

    // Asked from another thread, the runner restarts the window before its next cycle and
    // publishes the epoch with it.
    void runnerRestartsTheWindowWhenAsked()
    {
        PeriodicThreadOptions o;
        o.realTime.schedFifo = false;
        o.realTime.lockMemory = false;
        o.statsPublishEvery = 10;
        std::atomic<std::uint64_t> seen{0};
        PeriodicThread t([&](const CycleInfo&, CycleResult&) { ++seen; }, o);
        t.start();
        while (seen.load() < 50)
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
        const std::uint64_t epoch = t.restartStatsWindow();
        QCOMPARE(epoch, std::uint64_t{1});
        const std::uint64_t atRestart = seen.load();
        QTRY_VERIFY_WITH_TIMEOUT(t.statsSnapshot().window.epoch == epoch && t.statsSnapshot().window.cycles >= 20,
                                 5000);
        const LoopStatsSummary sum = t.statsSnapshot();
        t.requestStop();
        t.join();
        QVERIFY2(sum.window.cycles + atRestart <= sum.cycles + 1,
                 qPrintable(QStringLiteral("window %1, total %2, at restart %3")
                                .arg(sum.window.cycles)
                                .arg(sum.cycles)
                                .arg(atRestart)));
        QVERIFY(sum.window.periodError.count == sum.window.cycles);
    }

    void snapshotRoundTripAndVersion()
    {
        SnapshotBuffer<Payload> buf;
        const std::uint64_t v0 = buf.version();
        Payload p;
        p.sequence = 42;
        p.values[36] = 3.5;
        p.tag = 0xABCD;
        buf.write(p);
        QCOMPARE(buf.version(), v0 + 1);
        Payload q;
        QVERIFY(buf.tryRead(q));
        QCOMPARE(q.sequence, std::uint64_t{42});
        QCOMPARE(q.values[36], 3.5);
        QCOMPARE(q.tag, 0xABCDu);
    }
    void snapshotReadersNeverSeeATornValue()
    {
        SnapshotBuffer<Payload> buf;
        std::atomic<bool> done{false};
        const std::uint64_t writes = 200000;
        std::thread writer([&] {
            Payload p;
            for (std::uint64_t k = 1; k <= writes; ++k) {
                p.sequence = k;
                p.values.fill(static_cast<double>(k));
                p.tag = static_cast<std::uint32_t>(k * 2654435761u);
                buf.write(p);
            }
            done = true;
        });
        std::uint64_t reads = 0, torn = 0, last = 0, backwards = 0;
        while (!done.load() || reads < 1000) {
            Payload q = buf.read();
            ++reads;
            for (double v : q.values)
                if (v != static_cast<double>(q.sequence)) ++torn;
            if (q.tag != static_cast<std::uint32_t>(q.sequence * 2654435761u)) ++torn;
            if (q.sequence < last) ++backwards;
            last = q.sequence;
        }
        writer.join();
        QCOMPARE(torn, std::uint64_t{0});
        QCOMPARE(backwards, std::uint64_t{0});
        QCOMPARE(buf.read().sequence, writes);
    }
    void ringOrderFullAndOverflowCounted()
    {
        SpscRing<int, 8> ring;
        QVERIFY(ring.empty());
        for (int i = 0; i < 8; ++i)
            QVERIFY(ring.push(i));
        QVERIFY(!ring.push(99));
        QVERIFY(!ring.push(100));
        QCOMPARE(ring.overflowCount(), std::uint64_t{2});
        QCOMPARE(ring.size(), std::size_t{8});
        int v = -1;
        for (int i = 0; i < 3; ++i) {
            QVERIFY(ring.pop(v));
            QCOMPARE(v, i);
        }
        QVERIFY(ring.push(8));
        std::array<int, 16> out{};
        QCOMPARE(ring.popBatch(out.data(), out.size()), std::size_t{6});
        for (int i = 0; i < 6; ++i)
            QCOMPARE(out[i], i + 3);
        QVERIFY(!ring.pop(v));
        QCOMPARE(ring.pushedCount(), std::uint64_t{9});
    }
    void ringConcurrentNothingLostSilently()
    {
        SpscRing<std::uint64_t, 256> ring;
        const std::uint64_t attempts = 300000;
        std::atomic<bool> done{false};
        std::uint64_t accepted = 0;
        std::thread producer([&] {
            for (std::uint64_t k = 0; k < attempts; ++k)
                if (ring.push(k)) ++accepted;
            done = true;
        });
        std::uint64_t received = 0, last = 0, disorder = 0;
        bool first = true;
        std::array<std::uint64_t, 64> batch{};
        while (!done.load() || !ring.empty()) {
            const std::size_t n = ring.popBatch(batch.data(), batch.size());
            for (std::size_t i = 0; i < n; ++i) {
                if (!first && batch[i] <= last) ++disorder;
                last = batch[i];
                first = false;
            }
            received += n;
        }
        producer.join();
        QCOMPARE(disorder, std::uint64_t{0});
        QCOMPARE(received, accepted);
        QCOMPARE(accepted + ring.overflowCount(), attempts); // every refusal counted
    }
    void runnerOptionsAreValidatedByName()
    {
        auto noop = [](const CycleInfo&, CycleResult&) {};
        // The message of validate's Error (called directly: a throw would fail the test).
        const auto refused = [](const PeriodicThreadOptions& o) -> std::string {
            const Status s = validate(o);
            return s ? std::string("accepted") : s.error().message();
        };
        PeriodicThreadOptions o;
        o.rateHz = 5000;
        QCOMPARE(refused(o), std::string("rate: 5000 Hz is out of range (0, 4000] Hz"));
        o.rateHz = 0;
        QCOMPARE(refused(o), std::string("rate: 0 Hz is out of range (0, 4000] Hz"));
        o.rateHz = std::numeric_limits<double>::quiet_NaN();
        QCOMPARE(refused(o), std::string("rate: nan Hz is out of range (0, 4000] Hz"));
        o.rateHz = 1000;
        o.spinMargin = 1e-3;
        QCOMPARE(refused(o), std::string("spin margin: 1000 us is out of range [0, 1000) us (the loop's period)"));
        o.spinMargin = -1e-6;
        QCOMPARE(refused(o), std::string("spin margin: -1 us is out of range [0, 1000) us (the loop's period)"));
        o.spinMargin = 0;
        o.rateHz = PeriodicThreadOptions::kMaxRateHz;
        NS_VERIFY_OK(validate(o)); // the maximum is allowed
        o.spinMargin = 200e-6;
        NS_VERIFY_OK(validate(o));
        PeriodicThread ok(noop, o);
        QCOMPARE(ok.options().period(), 250e-6);
    }
    void simulatedTimeAdvancesByThePeriod()
    {
        std::vector<double> times(5000, -1.0);
        PeriodicThreadOptions o;
        o.rateHz = 4000;
        o.timeMode = LoopTimeMode::Simulated;
        o.maxCycles = times.size();
        PeriodicThread t(
            [&](const CycleInfo& info, CycleResult& r) {
                times[info.index] = info.time;
                r.fkIterations = 2;
            },
            o);
        const RtSetupStatus st = t.start();
        QVERIFY(st.ok()); // nothing requested in simulated time
        t.join();
        QVERIFY(!t.running());
        for (std::size_t i = 0; i < times.size(); ++i)
            QCOMPARE(times[i], static_cast<double>(i) * 250e-6);
        QCOMPARE(t.stats().cycles(), std::uint64_t{5000});
        QCOMPARE(t.statsSnapshot().cycles, std::uint64_t{5000});
        QCOMPARE(t.statsSnapshot().fkIterations.p99, 2);
    }
    void cycleCanStopTheLoopAndStopRequestWorks()
    {
        PeriodicThreadOptions o;
        o.timeMode = LoopTimeMode::Simulated;
        PeriodicThread t([](const CycleInfo& info, CycleResult& r) { r.stop = info.index == 99; }, o);
        t.start();
        t.join();
        QCOMPARE(t.stats().cycles(), std::uint64_t{100});

        std::atomic<std::uint64_t> seen{0};
        PeriodicThreadOptions rt;
        rt.realTime.schedFifo = false;
        rt.realTime.lockMemory = false;
        PeriodicThread u([&](const CycleInfo&, CycleResult&) { ++seen; }, rt);
        u.start();
        while (seen.load() < 20)
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
        u.requestStop();
        u.join();
        QVERIFY(!u.running());
        QVERIFY(u.stats().cycles() >= 20);
        QCOMPARE(u.stats().cycles(), seen.load());
    }
    void realTimeDeadlinesOnAGridAndNeverEarly()
    {
        for (double spin : {0.0, 100e-6}) {
            const int n = 300;
            std::vector<std::int64_t> deadline(n), wake(n);
            PeriodicThreadOptions o;
            o.rateHz = 2000;
            o.spinMargin = spin;
            o.maxCycles = n;
            o.realTime.lockMemory = false;
            PeriodicThread t(
                [&](const CycleInfo& info, CycleResult&) {
                    deadline[info.index] = info.deadlineNs;
                    wake[info.index] = info.wakeNs;
                },
                o);
            t.start();
            t.join();
            const std::int64_t T = 500'000;
            for (int i = 0; i < n; ++i) {
                QVERIFY2(wake[i] >= deadline[i], "woke before its absolute deadline");
                QCOMPARE((deadline[i] - deadline[0]) % T, std::int64_t{0}); // absolute grid, no drift
                if (i) QVERIFY(deadline[i] > deadline[i - 1]);
            }
            const LoopStatsSummary s = t.stats().summary();
            QCOMPARE(s.cycles, std::uint64_t{n});
            QVERIFY(s.periodError.p50 <= s.periodError.p99 && s.periodError.p99 <= s.periodError.max);
            // Periods are accounted for: cycles + skipped periods span the whole run.
            QCOMPARE(static_cast<std::uint64_t>((deadline[n - 1] - deadline[0]) / T) + 1, n + s.skippedPeriods);
        }
    }
    void lateCycleSkipsWholePeriodsAndKeepsPhase()
    {
        std::vector<std::int64_t> deadline(20);
        PeriodicThreadOptions o;
        o.maxCycles = deadline.size();
        o.realTime.schedFifo = false;
        o.realTime.lockMemory = false;
        PeriodicThread t(
            [&](const CycleInfo& info, CycleResult&) {
                deadline[info.index] = info.deadlineNs;
                if (info.index == 5) std::this_thread::sleep_for(std::chrono::microseconds(5500));
            },
            o);
        t.start();
        t.join();
        const LoopStatsSummary s = t.stats().summary();
        QVERIFY(s.deadlineMisses >= 1);
        QVERIFY2(s.skippedPeriods >= 4, qPrintable(QString::number(s.skippedPeriods)));
        for (std::size_t i = 0; i < deadline.size(); ++i)
            QCOMPARE((deadline[i] - deadline[0]) % 1'000'000, std::int64_t{0});
        QVERIFY(deadline[6] - deadline[5] >= 5'000'000);
    }
    void schedulingStatusTellsTheTruth()
    {
        int policy = -1;
        PeriodicThreadOptions o;
        o.maxCycles = 3;
        o.realTime.schedFifo = true;
        o.realTime.fifoPriority = 10;
        o.realTime.lockMemory = false;
        PeriodicThread t(
            [&](const CycleInfo&, CycleResult&) {
                sched_param p{};
                pthread_getschedparam(pthread_self(), &policy, &p);
            },
            o);
        const RtSetupStatus st = t.start();
        t.join();
        QVERIFY(st.schedFifoRequested);
        QCOMPARE(policy == SCHED_FIFO, st.schedFifoGranted);
        // One clear warning exactly when something was refused.
        QCOMPARE(st.ok(), st.schedFifoGranted);
        if (!st.ok()) QVERIFY(std::string(st.message()).find("SCHED_FIFO") != std::string::npos);
    }
    void memoryLockStatusTellsTheTruth()
    {
        if (sanitizerBuild()) {
            const RtSetupStatus st = applyRealTimeSettings({false, 0, true, -1});
            QVERIFY(!st.memoryLocked);
            QVERIFY(std::string(st.message()).find("sanitizer") != std::string::npos);
            return;
        }
        const RtSetupStatus st = applyRealTimeSettings({false, 0, true, -1});
        QVERIFY(st.lockMemoryRequested);
        if (st.memoryLocked) {
            QVERIFY(st.ok());
            QVERIFY(vmLockedKb() > 0);
        } else {
            QVERIFY(std::string(st.message()).find("mlockall") != std::string::npos);
        }
        munlockall();
    }
    void bareTimerLoopBaseline()
    {
        const BareTimerLoopResult r = measureBareTimerLoop(1e-3, 0.2, 0.0, {false, 0, false, -1});
        QVERIFY(r.setup.ok());
        QCOMPARE(r.stats.cycles, std::uint64_t{200});
        QVERIFY(r.stats.periodError.count == 200);
        QVERIFY(r.stats.periodError.p50 >= 0);
        QVERIFY(r.stats.periodError.p50 <= r.stats.periodError.p99);
        QVERIFY(r.stats.periodError.p99 <= r.stats.periodError.p999);
        QVERIFY(r.stats.periodError.p999 <= r.stats.periodError.max);
        QVERIFY_THROWS_EXCEPTION(std::invalid_argument, measureBareTimerLoop(1e-3, 1.0, 2e-3));
        // A spin margin ends the wait by polling: never early either.
        const BareTimerLoopResult s = measureBareTimerLoop(1e-3, 0.05, 300e-6, {false, 0, false, -1});
        QCOMPARE(s.stats.periodError.count, std::uint64_t{50});
    }
};

QTEST_GUILESS_MAIN(TestRt)
#include "tst_rt.moc"
