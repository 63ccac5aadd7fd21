// Force plot (offscreen): min/max decimation is exact and bounded by the width, the ring drops
// the oldest samples, and the drawing shows the curve, the limit line and puncture markers. The
// whole session stays scrollable (history summaries beyond the raw ring), the markers are kept
// for the whole session, the cost of a frame does not grow with the session's length (30 min at
// 1 kHz), the legend and the axis titles fit at a narrow width, the accessible names.
#include "ui/force_plot.hpp"
#include "ui/min_max_series.hpp"

#include <QBuffer>
#include <QElapsedTimer>
#include <QImage>
#include <QPainter>
#include <QPdfWriter>
#include <QScrollBar>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QToolButton>
#include <QtTest>
#include <functional>
#include <random>

using namespace ns;
using namespace ns::ui;

namespace {

#ifdef NDEBUG
constexpr int kMany = 400000;
#else
constexpr int kMany = 60000; // sanitizer / debug builds
#endif

/// Column-by-column reference: every sample folded individually.
std::vector<MinMaxSeries::Column> bruteForce(const std::vector<double>& t, const std::vector<MinMaxSeries::Values>& v,
                                             double t0, double t1, std::size_t columns)
{
    std::vector<MinMaxSeries::Column> out(columns);
    for (std::size_t i = 0; i < t.size(); ++i) {
        if (t[i] < t0 || t[i] >= t1) continue;
        auto& c = out[MinMaxSeries::columnOf(t[i], t0, t1, columns)];
        for (int k = 0; k < MinMaxSeries::kChannels; ++k) {
            c.min[k] = c.count == 0 ? v[i][k] : std::min(c.min[k], v[i][k]);
            c.max[k] = c.count == 0 ? v[i][k] : std::max(c.max[k], v[i][k]);
        }
        ++c.count;
    }
    return out;
}

int countPixels(const QImage& img, const QRect& area, const std::function<bool(QColor)>& match)
{
    int n = 0;
    for (int y = std::max(0, area.top()); y <= std::min(img.height() - 1, area.bottom()); ++y) {
        for (int x = std::max(0, area.left()); x <= std::min(img.width() - 1, area.right()); ++x) {
            if (match(img.pixelColor(x, y))) ++n;
        }
    }
    return n;
}

bool isForceBlue(QColor c)
{
    return c.blue() > 150 && c.red() < 120 && c.green() < 160;
}
bool isLimitRed(QColor c)
{
    return c.red() > 170 && c.green() < 110 && c.blue() < 110;
}
bool isPunctureMagenta(QColor c)
{
    return c.red() > 120 && c.blue() > 110 && c.green() < 110;
}

} // namespace

class TestUiForcePlot : public QObject {
    Q_OBJECT
private slots:
    void decimationEqualsSampleBySample()
    {
        std::mt19937 rng(7);
        std::normal_distribution<double> jitter(0.0, 0.0002);
        std::normal_distribution<double> step(0.0, 0.02);
        MinMaxSeries series(kMany + 10);
        std::vector<double> t;
        std::vector<MinMaxSeries::Values> v;
        double time = 0, f = 0, d = 0;
        for (int i = 0; i < kMany; ++i) {
            time += 0.001 + std::abs(jitter(rng)); // 1 kHz with wake-up jitter
            f += step(rng);
            d += 0.00001;
            t.push_back(time);
            v.push_back({static_cast<float>(f), static_cast<float>(d)});
            series.append(time, v.back());
        }
        QCOMPARE(series.size(), static_cast<std::size_t>(kMany));
        const double span = time;
        for (const auto& [a, b, columns] : std::vector<std::tuple<double, double, std::size_t>>{
                 {0.0, span, 800}, {span * 0.25, span * 0.6, 317}, {span - 10.0, span + 1.0, 1200}, {1.0, 1.05, 50}}) {
            std::vector<MinMaxSeries::Column> out(columns);
            const std::size_t valid = series.decimate(a, b, out);
            const auto ref = bruteForce(t, v, a, b, columns);
            std::size_t refValid = 0;
            for (std::size_t c = 0; c < columns; ++c) {
                QCOMPARE(out[c].count, ref[c].count);
                if (ref[c].count == 0) continue;
                ++refValid;
                for (int k = 0; k < MinMaxSeries::kChannels; ++k) {
                    QCOMPARE(out[c].min[k], ref[c].min[k]);
                    QCOMPARE(out[c].max[k], ref[c].max[k]);
                }
            }
            QCOMPARE(valid, refValid);
            QVERIFY(valid <= columns);
        }
    }

    void spikeSurvivesDecimation()
    {
        MinMaxSeries series(kMany);
        const int spikeAt = kMany / 3 + 17;
        for (int i = 0; i < kMany; ++i) {
            const float f = i == spikeAt ? 7.25f : (i == spikeAt + 1000 ? -1.5f : 0.5f);
            series.append(i * 0.001, {f, 0.01f});
        }
        std::vector<MinMaxSeries::Column> out(200);
        series.decimate(0.0, kMany * 0.001, out);
        float hi = -1e9f, lo = 1e9f;
        for (const auto& c : out) {
            if (c.count == 0) continue;
            hi = std::max(hi, c.max[0]);
            lo = std::min(lo, c.min[0]);
        }
        QCOMPARE(hi, 7.25f);
        QCOMPARE(lo, -1.5f);
        const std::size_t column = MinMaxSeries::columnOf(spikeAt * 0.001, 0.0, kMany * 0.001, 200);
        QCOMPARE(out[column].max[0], 7.25f);
    }

    void ringDropsTheOldestAndRefusesTimeGoingBack()
    {
        MinMaxSeries series(1000);
        for (int i = 0; i < 2500; ++i)
            series.append(i * 0.001, {float(i), 0.f});
        QCOMPARE(series.size(), std::size_t(1000));
        QCOMPARE(series.firstTime(), 1.5);
        QCOMPARE(series.lastTime(), 2.499);
        std::vector<MinMaxSeries::Column> out(10);
        QCOMPARE(series.decimate(0.0, 1.4, out), std::size_t(0)); // overwritten samples are gone
        QCOMPARE(series.decimate(0.0, 3.0, out), std::size_t(4)); // 1.5-1.8, -2.1, -2.4, -2.499
        float lo = 1e9f;
        for (const auto& c : out) {
            if (c.count) lo = std::min(lo, c.min[0]);
        }
        QCOMPARE(lo, 1500.f); // block summaries never leak evicted values
        series.append(1.0, {0.f, 0.f});
        QCOMPARE(series.droppedOutOfOrder(), std::uint64_t(1));
        QCOMPARE(series.size(), std::size_t(1000));
    }

    void drawnPointsAreBoundedByTheWidth()
    {
        ForcePlot plot(nullptr, kMany + 10);
        plot.setWindowSeconds(600);
        QImage image(700, 260, QImage::Format_ARGB32);
        const auto renderCount = [&] {
            image.fill(Qt::black);
            QPainter p(&image);
            plot.render(p, QRectF(0, 0, image.width(), image.height()));
            return plot.lastForcePointCount();
        };
        for (int i = 0; i < 1000; ++i)
            plot.appendSample(i * 0.001, std::sin(i * 0.01), 0.01);
        const std::size_t few = renderCount();
        const double width = plot.lastPlotArea().width();
        QVERIFY(few > 0);
        QVERIFY2(few <= 2 * static_cast<std::size_t>(std::floor(width)), qPrintable(QString::number(few)));
        for (int i = 1000; i < kMany; ++i)
            plot.appendSample(i * 0.001, std::sin(i * 0.01), 0.01);
        plot.setWindowSeconds(kMany * 0.001); // the window holds every sample
        const std::size_t many = renderCount();
        QVERIFY2(many <= 2 * static_cast<std::size_t>(std::floor(width)), qPrintable(QString::number(many)));
        QVERIFY(many >= static_cast<std::size_t>(width)); // every column holds data
        QCOMPARE(plot.lastDepthPointCount(), many);
        QVERIFY(countPixels(image, plot.lastPlotArea().toRect(), isForceBlue) > 200);
    }

    void limitLineAndPunctureMarkerAreDrawn()
    {
        ForcePlot plot;
        plot.setForceLimit(3.0);
        for (int i = 0; i <= 5000; ++i)
            plot.appendSample(i * 0.001, i < 2500 ? 0.4 * i * 0.001 : 0.5, i * 1e-5);
        SessionEvent e;
        e.kind = SessionEventKind::Puncture;
        e.time = 2.5;
        e.value = {1.6, 0.006};
        plot.addEvent(e);
        SessionEvent ignored;
        ignored.kind = SessionEventKind::OperatorAction;
        plot.addEvent(ignored);
        QCOMPARE(plot.markerCount(), std::size_t(1));

        QImage image(800, 300, QImage::Format_ARGB32);
        image.fill(Qt::black);
        {
            QPainter p(&image);
            plot.render(p, QRectF(0, 0, 800, 300));
        }
        const QRectF area = plot.lastPlotArea();
        QVERIFY(plot.lastForceAxisMax() > 3.0);
        const double yLimit = area.bottom() - (3.0 - plot.lastForceAxisMin()) /
                                                  (plot.lastForceAxisMax() - plot.lastForceAxisMin()) * area.height();
        const QRect limitRow(int(area.left()), int(std::round(yLimit)) - 1, int(area.width() * 0.5), 3);
        QVERIFY2(countPixels(image, limitRow, isLimitRed) > 60, "no dashed limit line at the limit's height");
        const double xEvent = area.left() + (2.5 - 0.0) / plot.windowSeconds() * area.width();
        const QRect markerColumn(int(std::round(xEvent)) - 1, int(area.top() + area.height() * 0.3), 3,
                                 int(area.height() * 0.6));
        QVERIFY2(countPixels(image, markerColumn, isPunctureMagenta) > 20, "no puncture marker at its time");
        // and none elsewhere
        const QRect elsewhere(int(area.left() + area.width() * 0.8), int(area.top() + area.height() * 0.3), 3,
                              int(area.height() * 0.6));
        QCOMPARE(countPixels(image, elsewhere, isPunctureMagenta), 0);
    }

    // Draw on change: samples whose curves stay within half a pixel of the last picture (idle in
    // Ready) repaint the scrolling time axis at the quiet rate only; a change repaints at once.
    void flatSamplesRepaintAtTheQuietRate()
    {
        ForcePlot plot;
        plot.resize(600, 240);
        plot.show();
        QVERIFY(QTest::qWaitForWindowExposed(&plot));
        std::vector<ControlSample> chunk(33);
        double t = 0;
        const auto feed = [&](const std::function<double(double)>& force, int polls) {
            for (int k = 0; k < polls; ++k) {
                for (auto& s : chunk) {
                    s.time = t;
                    s.forceFiltered = force(t);
                    s.needleDepth = 0.01;
                    t += 0.001;
                }
                plot.appendSamples(chunk.data(), chunk.size());
                QTest::qWait(33); // a display poll
            }
        };
        feed([](double) { return 0.2; }, 3);
        QTest::qWait(2 * ForcePlot::kQuietRepaintMs);
        const std::uint64_t before = plot.paintCount();
        QElapsedTimer clock;
        clock.start();
        feed([](double) { return 0.2; }, 45); // 1.5 s of a flat force: about 6 quiet repaints, not 45
        const double quietRepaints = static_cast<double>(clock.elapsed()) / ForcePlot::kQuietRepaintMs;
        const std::uint64_t flat = plot.paintCount() - before;
        QVERIFY2(flat >= 2 && static_cast<double>(flat) <= quietRepaints + 2,
                 qPrintable(QStringLiteral("%1 paints, quiet rate %2").arg(flat).arg(quietRepaints)));
        // The last flat samples are shown, if late: a repaint follows the last of them.
        for (auto& s : chunk) {
            s.time = t;
            t += 0.001;
        }
        plot.appendSamples(chunk.data(), chunk.size());
        const std::uint64_t afterLast = plot.paintCount();
        QTRY_VERIFY_WITH_TIMEOUT(plot.paintCount() > afterLast, 4 * ForcePlot::kQuietRepaintMs);
        // A force that moves beyond a pixel repaints every poll.
        const std::uint64_t beforeMoving = plot.paintCount();
        feed([](double time) { return 0.2 + 2.0 * std::sin(time * 6.0); }, 15);
        const std::uint64_t moving = plot.paintCount() - beforeMoving;
        QVERIFY2(moving >= 12, qPrintable(QString::number(moving)));
    }

    // Live, the scroll bar follows the data without a repaint at every poll: its range is moved
    // when the handle would move by half a pixel, and is exact again whenever the view changes.
    void liveScrollBarMovesOnlyWhenItsHandleWould()
    {
        ForcePlot plot;
        plot.resize(800, 240);
        plot.show();
        QVERIFY(QTest::qWaitForWindowExposed(&plot));
        QScrollBar* bar = plot.timeScrollBar();
        QSignalSpy ranges(bar, &QScrollBar::rangeChanged);
        std::vector<ControlSample> chunk(16); // 16 ms of samples per display poll
        double t = 0;
        constexpr int kPolls = 60 * 1000 / 16; // a minute
        for (int k = 0; k < kPolls; ++k) {
            for (auto& s : chunk) {
                s.time = t;
                s.forceFiltered = 0.2;
                s.needleDepth = 0.01;
                t += 0.001;
            }
            plot.appendSamples(chunk.data(), chunk.size());
        }
        QVERIFY(plot.isLive());
        // Every poll moved the range before (3750 times); the handle's length changes by a pixel
        // ever more rarely as the session grows (~930 times in this first minute, at 800 px).
        QVERIFY2(ranges.count() > 5 && ranges.count() < 1200, qPrintable(QString::number(ranges.count())));
        // Where the handle is drawn is where the exact range would put it, within half a pixel.
        const double hi = std::round((t - 0.001) * 1e3), lo = bar->minimum(), page = bar->pageStep();
        const double exactLength = page / (hi - lo + page) * bar->width();
        const double shownLength = page / (bar->maximum() - lo + page) * bar->width();
        QVERIFY2(std::abs(exactLength - shownLength) <= 0.5 + 1e-9,
                 qPrintable(QStringLiteral("handle %1 px, exact %2 px").arg(shownLength).arg(exactLength)));
        QCOMPARE(bar->value(), bar->maximum());
        // Scrolling back makes it exact at once.
        bar->setValue(bar->maximum() - 20000);
        QVERIFY(!plot.isLive());
        plot.liveButton()->click();
        QCOMPARE(bar->maximum(), static_cast<int>(hi));
        QCOMPARE(bar->value(), bar->maximum());
    }

    void windowIsAdjustable()
    {
        ForcePlot plot;
        QCOMPARE(plot.windowSeconds(), 10.0);
        QSignalSpy changed(&plot, &ForcePlot::windowSecondsChanged);
        plot.setWindowSeconds(30);
        QCOMPARE(plot.windowSeconds(), 30.0);
        plot.setWindowSeconds(0.01);
        QCOMPARE(plot.windowSeconds(), 1.0);
        QCOMPARE(changed.count(), 2);
        plot.resize(400, 200);
        QWheelEvent wheel(QPointF(100, 100), QPointF(100, 100), QPoint(), QPoint(0, -120), Qt::NoButton, Qt::NoModifier,
                          Qt::NoScrollPhase, false);
        QApplication::sendEvent(&plot, &wheel);
        QCOMPARE(plot.windowSeconds(), 1.25);
    }

    void rendersIntoAPdf()
    {
        ForcePlot plot;
        for (int i = 0; i < 3000; ++i)
            plot.appendSample(i * 0.001, 0.3 + 0.1 * std::sin(i * 0.02), i * 1e-5);
        QTemporaryDir dir;
        const QString file = dir.filePath(QStringLiteral("force.pdf"));
        {
            QPdfWriter pdf(file);
            pdf.setPageSize(QPageSize(QPageSize::A4));
            QPainter p(&pdf);
            plot.render(p, QRectF(0, 0, pdf.width(), pdf.height() / 3.0));
        }
        QFile f(file);
        QVERIFY(f.open(QIODevice::ReadOnly));
        QVERIFY(f.read(4) == "%PDF");
        QVERIFY(f.size() > 2000);
        QVERIFY(plot.lastForcePointCount() > 0);
    }

    // Past the raw ring the summaries keep the session drawable: the whole range has data, and the
    // extremes of the evicted part are those of the samples.
    void historyOutlivesTheRawRing()
    {
        MinMaxSeries series(1000, 100000);
        float lo = 1e9f, hi = -1e9f;
        for (int i = 0; i < 50000; ++i) {
            const float v = static_cast<float>(std::sin(i * 0.003) * (1 + i * 1e-4));
            series.append(i * 0.001, {v, 0});
            if (i < 49152) { // the evicted part and the rest of its last 256-sample block
                lo = std::min(lo, v);
                hi = std::max(hi, v);
            }
        }
        QCOMPARE(series.size(), std::size_t(1000));
        QCOMPARE(series.firstRawTime(), 49.0);
        QCOMPARE(series.firstTime(), 0.0);
        std::vector<MinMaxSeries::Column> out(500);
        // Over the history a column narrower than a 256-sample block may stay empty; over the raw
        // samples every column has data.
        QVERIFY(series.decimate(0.0, 50.0, out) >= 200);
        for (std::size_t c = 490; c < 500; ++c)
            QVERIFY2(out[c].count > 0, qPrintable(QString::number(c)));
        float dlo = 1e9f, dhi = -1e9f;
        for (std::size_t c = 0; c < 490; ++c) {
            dlo = std::min(dlo, out[c].min[0]);
            dhi = std::max(dhi, out[c].max[0]);
        }
        QCOMPARE(dlo, lo);
        QCOMPARE(dhi, hi);
        std::uint32_t total = 0;
        for (const auto& c : out)
            total += c.count;
        QVERIFY2(total >= 50000u && total <= 50000u + 256u, qPrintable(QString::number(total)));
        // A history shorter than the data forgets the oldest, like the raw ring.
        MinMaxSeries short_(1000, 10000);
        for (int i = 0; i < 50000; ++i)
            short_.append(i * 0.001, {1, 0});
        QVERIFY(short_.firstTime() >= 40.0 - 0.256 && short_.firstTime() <= 41.0);
    }

    // 30 min at 1 kHz: the decimation's work and the paint time of a frame do not grow with the
    // session's length, for the live window and for the whole session.
    void frameCostDoesNotGrowWithTheSession()
    {
        const auto fill = [](ForcePlot& plot, double minutes) {
            std::vector<ControlSample> chunk(1000);
            for (int s = 0; s < static_cast<int>(minutes * 60); ++s) {
                for (int i = 0; i < 1000; ++i) {
                    const double t = s + i * 0.001;
                    chunk[static_cast<std::size_t>(i)].time = t;
                    chunk[static_cast<std::size_t>(i)].forceFiltered = 1.5 + std::sin(t * 7) + 0.2 * std::sin(t * 130);
                    chunk[static_cast<std::size_t>(i)].needleDepth = 0.02 + 0.01 * std::sin(t * 0.1);
                }
                plot.appendSamples(chunk.data(), chunk.size());
            }
        };
        struct Cost {
            std::uint64_t liveSteps, wholeSteps;
            double liveMs, wholeMs;
            std::size_t wholePoints;
        };
        const auto measure = [](ForcePlot& plot) {
            QImage image(900, 300, QImage::Format_ARGB32);
            const auto frame = [&](int repeats) {
                QElapsedTimer t;
                t.start();
                for (int r = 0; r < repeats; ++r) {
                    QPainter p(&image);
                    plot.render(p, QRectF(0, 0, 900, 300));
                }
                return static_cast<double>(t.nsecsElapsed()) * 1e-6 / repeats;
            };
            Cost c{};
            plot.setWindowSeconds(10);
            c.liveMs = frame(20);
            c.liveSteps = plot.series().lastDecimateSteps();
            plot.setWindowSeconds(plot.series().lastTime() - plot.series().firstTime());
            c.wholeMs = frame(20);
            c.wholeSteps = plot.series().lastDecimateSteps();
            c.wholePoints = plot.lastForcePointCount();
            return c;
        };
        ForcePlot shortPlot, longPlot;
        fill(shortPlot, 1);
        fill(longPlot, 30);
        QCOMPARE(longPlot.series().firstTime(), 0.0); // the whole 30 min stay drawable
        const Cost a = measure(shortPlot), b = measure(longPlot);
        QVERIFY(a.wholePoints > 800 && b.wholePoints > 800); // every column drawn
        qInfo("1 min: live %.3f ms (%llu steps), whole %.3f ms (%llu steps); 30 min: live %.3f ms (%llu steps), "
              "whole %.3f ms (%llu steps)",
              a.liveMs, static_cast<unsigned long long>(a.liveSteps), a.wholeMs,
              static_cast<unsigned long long>(a.wholeSteps), b.liveMs, static_cast<unsigned long long>(b.liveSteps),
              b.wholeMs, static_cast<unsigned long long>(b.wholeSteps));
        // The work per frame is bounded by the columns, not the samples (30x more samples).
        const double columns = longPlot.lastPlotArea().width();
        QVERIFY2(b.wholeSteps < 200 * columns, qPrintable(QString::number(b.wholeSteps)));
        QVERIFY2(b.wholeSteps < 2 * a.wholeSteps + 1000,
                 qPrintable(QString("%1 %2").arg(b.wholeSteps).arg(a.wholeSteps)));
        QVERIFY2(b.liveSteps < 2 * a.liveSteps + 1000, qPrintable(QString("%1 %2").arg(b.liveSteps).arg(a.liveSteps)));
        // The times are printed, not asserted: on a shared machine a timed check flakes (it failed
        // 1 in 6 at load 4: 190 vs 41 ms), and the step counts above bound the work exactly.
    }

    // Scrolled back, the plot shows the past with its markers; Live returns to the newest data.
    void scrollsBackThroughTheSessionWithItsMarkers()
    {
        ForcePlot plot;
        plot.resize(800, 260);
        for (int i = 0; i <= 120000; ++i)
            plot.appendSample(i * 0.001, 0.5, 0.01);
        SessionEvent fault;
        fault.kind = SessionEventKind::Fault;
        fault.time = 5.0;
        plot.addEvent(fault);
        for (int k = 0; k < 300; ++k) { // more than the old ring of 128 markers: none is lost
            SessionEvent step;
            step.kind = SessionEventKind::ProcedureStep;
            step.from = 1;
            step.to = 2;
            step.time = 10.0 + k * 0.3;
            plot.addEvent(step);
        }
        SessionEvent stop;
        stop.kind = SessionEventKind::OperatorAction;
        stop.setReason("emergency stop pressed");
        stop.time = 6.0;
        plot.addEvent(stop);
        QCOMPARE(plot.markerCount(), std::size_t(302));
        QImage image(800, 240, QImage::Format_ARGB32);
        const auto draw = [&] {
            QPainter p(&image);
            plot.render(p, QRectF(0, 0, 800, 240));
        };
        QVERIFY(plot.isLive());
        draw();
        QCOMPARE(plot.visibleRange().second, 120.0);
        QCOMPARE(plot.lastMarkersDrawn(), std::size_t(0)); // the fault is far behind the live window
        QScrollBar* bar = plot.timeScrollBar();
        QCOMPARE(bar->accessibleName(), QString("Force plot time"));
        QCOMPARE(bar->value(), bar->maximum());
        bar->setValue(12000); // the window ends at 12 s
        QVERIFY(!plot.isLive());
        QCOMPARE(plot.visibleRange().first, 2.0);
        image.fill(Qt::black);
        draw();
        QCOMPARE(plot.lastMarkersDrawn(), std::size_t(2 + 7)); // fault, E-stop, steps at 10.0 .. 11.8 s
        const QRectF area = plot.lastPlotArea();
        const double x = area.left() + (5.0 - 2.0) / 10.0 * area.width();
        const QRect column(int(std::round(x)) - 1, int(area.top() + area.height() * 0.3), 3, int(area.height() * 0.6));
        QVERIFY2(countPixels(image, column, isLimitRed) > 20, "no fault marker at 5 s");
        // New samples do not move a scrolled-back view.
        plot.appendSample(120.001, 0.5, 0.01);
        QCOMPARE(plot.visibleRange().first, 2.0);
        plot.liveButton()->click();
        QVERIFY(plot.isLive());
        QCOMPARE(bar->value(), bar->maximum());
        QCOMPARE(plot.visibleRange().second, 120.001);
        // Dragging the plot to the right goes back in time.
        plot.show();
        QTest::mousePress(&plot, Qt::LeftButton, {}, QPoint(400, 100));
        QTest::mouseMove(&plot, QPoint(600, 100));
        QTest::mouseRelease(&plot, Qt::LeftButton, {}, QPoint(600, 100));
        QVERIFY(!plot.isLive());
        QVERIFY(plot.visibleRange().second < 119.0);
    }

    // At a narrow width (the 1024x640 layout) the legend wraps instead of being cut, and the three
    // axes have their titles.
    void legendAndAxisTitlesFit()
    {
        ForcePlot plot;
        QCOMPARE(plot.accessibleName(), QString("Needle force plot"));
        for (int i = 0; i < 3000; ++i)
            plot.appendSample(i * 0.001, 0.3, 0.01);
        for (const int width : {420, 1200}) {
            QImage image(width, 260, QImage::Format_ARGB32);
            QPainter p(&image);
            const QRectF rect(0, 0, width, 260);
            plot.render(p, rect);
            QCOMPARE(plot.lastLegendRects().size(), std::size_t(6));
            for (const QRectF& r : plot.lastLegendRects()) {
                QVERIFY2(rect.contains(r), qPrintable(QString("legend entry outside at width %1").arg(width)));
                QVERIFY(!r.intersects(plot.lastPlotArea()));
            }
            for (const QRectF& r : plot.lastAxisTitleRects()) {
                QVERIFY(r.isValid());
                QVERIFY(rect.contains(r));
                QVERIFY(!r.intersects(plot.lastPlotArea()));
            }
            const bool wrapped = plot.lastLegendRects().back().top() > plot.lastLegendRects().front().top();
            QCOMPARE(wrapped, width < 800);
        }
    }
};

QTEST_MAIN(TestUiForcePlot)
#include "tst_ui_force_plot.moc"
