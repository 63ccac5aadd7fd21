// The arithmetic of `needlesteer-console --measure-fps` (app/console/console_measurement): CPU
// share, nearest-rank percentiles, the loop's statistics over a window of the run, VmRSS parsing,
// the latency probe on a fake clock, and the report's text and JSON. No timing is asserted.
#include "app/console/console_measurement.hpp"

#include <QJsonDocument>
#include <QJsonObject>
#include <QtTest>
#include <clocale>
#include <cmath>

using namespace ns;
using namespace ns::app;

class TestMeasurement : public QObject {
    Q_OBJECT
private slots:
    void cpuPercent()
    {
        QCOMPARE(cpuPercentOfCore(0.5, 10.0), 5.0);
        QCOMPARE(cpuPercentOfCore(3.0, 2.0), 150.0); // two threads busy: more than a core
        QCOMPARE(cpuPercentOfCore(1.0, 0.0), 0.0);
    }

    void percentilesByNearestRank()
    {
        const SampleSummary none = summarizeSamples({});
        QCOMPARE(none.count, std::size_t{0});
        QCOMPARE(none.p99, 0.0);
        std::vector<double> v;
        for (int i = 100; i >= 1; --i)
            v.push_back(i * 1e-3); // 1..100 ms, unsorted
        const SampleSummary s = summarizeSamples(v);
        QCOMPARE(s.count, std::size_t{100});
        QCOMPARE(s.p50, 50e-3);
        QCOMPARE(s.p99, 99e-3);
        QCOMPARE(s.max, 100e-3);
        const SampleSummary few = summarizeSamples({0.030, 0.010, 0.020});
        QCOMPARE(few.p50, 0.020);
        QCOMPARE(few.p99, 0.030); // with three samples p99 is the largest
    }

    void loopWindowFromTwoTotals()
    {
        LoopStatsSummary before;
        before.cycles = 1000;
        before.deadlineMisses = 2;
        before.periodError.count = 1000;
        before.periodError.mean = 10e-6;
        before.periodErrorBins.count[1] = 1000; // all in [5, 10) us
        LoopStatsSummary after = before;
        after.cycles = 3000;
        after.deadlineMisses = 5;
        after.periodError.count = 3000;
        after.periodError.mean = (1000 * 10e-6 + 2000 * 40e-6) / 3000; // the window's mean is 40 us
        after.periodErrorBins.count[1] += 1900;                        // [5, 10) us
        after.periodErrorBins.count[3] += 90;                          // [20, 50) us
        after.periodErrorBins.count[5] += 10;                          // [100, 200) us
        const LoopWindow w = loopWindow(before, after);
        QCOMPARE(w.cycles, std::uint64_t{2000});
        QCOMPARE(w.deadlineMisses, std::uint64_t{3});
        QVERIFY(std::abs(w.meanPeriodError - 40e-6) < 1e-12);
        QCOMPARE(w.p50PeriodErrorBelow, 10e-6); // 1900 of 2000 below 10 us
        QCOMPARE(w.p99PeriodErrorBelow, 50e-6); // 1990 of 2000 below 50 us
        QCOMPARE(binQuantileUpperEdge(before.periodErrorBins, after.periodErrorBins, 1.0), 200e-6);
        TimingBins late;
        late.count[kTimingBins - 1] = 5; // beyond the last edge: unbounded
        QVERIFY(std::isinf(binQuantileUpperEdge(TimingBins{}, late, 0.5)));
        QCOMPARE(binQuantileUpperEdge(before.periodErrorBins, before.periodErrorBins, 0.5), 0.0); // empty window
        const LoopWindow empty = loopWindow(after, after);
        QCOMPARE(empty.cycles, std::uint64_t{0});
        QCOMPARE(empty.meanPeriodError, 0.0);
    }

    // A phase's figures from the loop's own window: exact percentiles (to the histogram's 1.6 %),
    // printed and in the JSON without the coarse bins' "<".
    void loopWindowOfTheLoopsOwnWindow()
    {
        LoopStats stats;
        const std::int64_t T = 1'000'000;
        std::int64_t deadline = 0;
        for (int i = 0; i < 500; ++i, deadline += T) // before the phase: 400 us late
            stats.recordCycle({deadline, deadline + 400'000, deadline + 450'000, T, -1});
        stats.restartWindow(3);
        for (int i = 0; i < 1000; ++i, deadline += T) // the phase: 30 us late, one 250 us
            stats.recordCycle({deadline, deadline + (i == 500 ? 250'000 : 30'000), deadline + 300'000, T, -1});
        const LoopWindow w = loopWindowOf(stats.summary().window);
        QVERIFY(w.exact);
        QCOMPARE(w.cycles, std::uint64_t{1000});
        QVERIFY(std::abs(w.p50PeriodError - 30e-6) <= 30e-6 / 64);
        QVERIFY(std::abs(w.p99PeriodError - 30e-6) <= 30e-6 / 64);
        QVERIFY(std::abs(w.maxPeriodError - 250e-6) < 1e-12);
        QVERIFY(std::abs(w.meanPeriodError - (999 * 30e-6 + 250e-6) / 1000) < 1e-9);
        QVERIFY(std::abs(w.p99ComputeTime - 270e-6) <= 270e-6 / 64);
        MeasurementFigures f;
        f.loopBusy = w;
        const std::string text = measurementText(f);
        QVERIFY2(
            text.find("loop with the GUI drawing flat out: 1000 cycles, 0 deadline misses, period error mean 30 us, "
                      "p50 30 us, p99 30 us, max 250 us; compute p99 270 us") != std::string::npos,
            text.c_str());
        const QJsonObject busy = QJsonDocument::fromJson(QByteArray::fromStdString(measurementJson(f)))
                                     .object()
                                     .value("loop_busy")
                                     .toObject();
        QVERIFY(std::abs(busy.value("period_error_max_s").toDouble() - 250e-6) < 1e-12);
        QVERIFY(std::abs(busy.value("period_error_p99_s").toDouble() - 30e-6) <= 30e-6 / 64);
    }

    void procStatusFields()
    {
        const std::string status = "Name:\tneedlesteer-con\nVmPeak:\t 1200000 kB\nVmHWM:\t  612340 kB\n"
                                   "VmRSS:\t  498765 kB\nRssAnon:\t  300000 kB\nThreads:\t12\n";
        QCOMPARE(procStatusBytes(status, "VmRSS"), std::optional<std::uint64_t>(498765ull * 1024));
        QCOMPARE(procStatusBytes(status, "VmHWM"), std::optional<std::uint64_t>(612340ull * 1024));
        QVERIFY(!procStatusBytes(status, "VmSwap"));  // absent
        QVERIFY(!procStatusBytes(status, "Threads")); // no kB unit
        QVERIFY(!procStatusBytes(status, "Vm"));      // a prefix of a field is not the field
        QVERIFY(!procStatusBytes("VmRSS:\t  12x kB\n", "VmRSS"));
        QCOMPARE(procStatusBytes("VmRSS: 7 kB", "VmRSS"), std::optional<std::uint64_t>(7 * 1024)); // no newline
    }

    void latencyProbeOnAFakeClock()
    {
        double now = 0;
        LatencyProbe probe([&now] { return now; });
        probe.frame(true); // nothing posted: a frame is no sample
        QVERIFY(probe.latencies().empty());
        now = 1.000;
        QCOMPARE(probe.posted(), 1.000);
        QVERIFY(probe.waiting());
        now = 1.020;
        probe.frame(false); // drawn, but not yet showing the key
        now = 1.045;
        probe.frame(true);
        now = 1.080;
        probe.frame(true); // later frames do not count again
        QCOMPARE(probe.latencies().size(), std::size_t{1});
        QVERIFY(std::abs(probe.latencies()[0] - 0.045) < 1e-12);
        now = 2.0;
        probe.posted();
        now = 3.0;
        probe.giveUp();
        QCOMPARE(probe.missed(), std::size_t{1});
        QVERIFY(!probe.waiting());
        probe.frame(true);
        QCOMPARE(probe.latencies().size(), std::size_t{1});
    }

    void reportTextAndJson()
    {
        MeasurementFigures f;
        f.width = 1280;
        f.height = 800;
        f.mode = "real loop on the simulated rig";
        f.idleSeconds = 8;
        f.idleCpuPercent = 7.25;
        f.idleSlaveFrames = 3;
        f.latency = summarizeSamples({0.030, 0.040});
        f.movingSeconds = 8;
        f.slaveFps = 25.5;
        f.cpuPerFrame = 0.0184;
        f.rssBytes = 300ull * 1024 * 1024;
        LoopWindow idle;
        idle.cycles = 8000;
        idle.meanPeriodError = 12e-6;
        idle.p50PeriodErrorBelow = 20e-6;
        idle.p99PeriodErrorBelow = 50e-6;
        f.loopIdle = idle;
        LoopWindow busy = idle;
        busy.p99PeriodErrorBelow = std::numeric_limits<double>::infinity();
        f.loopBusy = busy;
        std::setlocale(LC_NUMERIC, "de_DE.UTF-8"); // a decimal comma where installed: the report keeps '.'
        const std::string text = measurementText(f);
        const std::string json = measurementJson(f);
        std::setlocale(LC_NUMERIC, "C");
        QVERIFY2(text.find("CPU 7.2 % of a core") != std::string::npos ||
                     text.find("CPU 7.3 % of a core") != std::string::npos,
                 text.c_str());
        QVERIFY2(text.find("p50 30.0 ms, p99 40.0 ms, max 40.0 ms over 2 presses") != std::string::npos, text.c_str());
        QVERIFY2(text.find("18.4 ms CPU per window frame") != std::string::npos, text.c_str());
        QVERIFY2(text.find("resident memory 300.0 MiB") != std::string::npos, text.c_str());
        QVERIFY2(
            text.find("loop with the GUI idle: 8000 cycles, 0 deadline misses, period error mean 12 us, p50 < 20 us, "
                      "p99 < 50 us") != std::string::npos,
            text.c_str());
        QVERIFY2(text.find("p99 < inf us") != std::string::npos, text.c_str());
        QJsonParseError error{};
        const QJsonDocument doc = QJsonDocument::fromJson(QByteArray::fromStdString(json), &error);
        QVERIFY2(error.error == QJsonParseError::NoError, json.c_str());
        const QJsonObject o = doc.object();
        QCOMPARE(o.value("idle_cpu_percent").toDouble(), 7.25);
        QCOMPARE(o.value("cpu_per_frame_s").toDouble(), 0.0184);
        QCOMPARE(o.value("latency").toObject().value("p99_s").toDouble(), 0.040);
        QCOMPARE(o.value("rss_bytes").toDouble(), 300.0 * 1024 * 1024);
        QVERIFY(o.value("peak_rss_bytes").isNull());
        QVERIFY(o.value("loop_busy").toObject().value("period_error_p99_below_s").isNull()); // inf: null
        QCOMPARE(o.value("loop_idle").toObject().value("cycles").toDouble(), 8000.0);
    }
};

QTEST_GUILESS_MAIN(TestMeasurement)
#include "tst_app_measurement.moc"
