#include "ui/force_plot.hpp"

#include <QContextMenuEvent>
#include <QElapsedTimer>
#include <QMenu>
#include <QPaintEvent>
#include <QPainter>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>

namespace ns::ui {

namespace {

const QColor kForceColour(32, 104, 214);
const QColor kDepthColour(226, 124, 18);
const QColor kLimitColour(214, 38, 38);
const QColor kPunctureColour(176, 40, 166);
const QColor kFaultColour(214, 38, 38);
const QColor kGridColour(226, 229, 234);
const QColor kTextColour(52, 56, 64);

double niceStep(double raw)
{
    if (!(raw > 0)) return 1.0;
    const double e = std::pow(10.0, std::floor(std::log10(raw)));
    const double f = raw / e;
    const double n = f < 1.5 ? 1.0 : f < 3.0 ? 2.0 : f < 7.0 ? 5.0 : 10.0;
    return n * e;
}

QString number(double v, double step)
{
    const int decimals = step >= 1.0 ? 0 : std::min(3, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
    return QString::number(v, 'f', decimals);
}

} // namespace

ForcePlot::ForcePlot(QWidget* parent, std::size_t capacity) : QWidget(parent), series_(capacity)
{
    setAttribute(Qt::WA_OpaquePaintEvent);
    setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Expanding);
    setToolTip(tr("Wheel: change the time window; right click: window presets"));
}

void ForcePlot::appendSample(double time, double force, double depth)
{
    series_.append(time, {static_cast<float>(force), static_cast<float>(depth)});
    update();
}

void ForcePlot::appendSamples(const ControlSample* samples, std::size_t count)
{
    for (std::size_t i = 0; i < count; ++i) {
        series_.append(samples[i].time,
                       {static_cast<float>(samples[i].forceFiltered), static_cast<float>(samples[i].needleDepth)});
    }
    if (count > 0) update();
}

void ForcePlot::addEvent(const SessionEvent& event)
{
    if (event.kind != SessionEventKind::Puncture && event.kind != SessionEventKind::Fault) return;
    markers_[(markerHead_ + markerCount_) % kMarkerCapacity] =
        Marker{event.time, event.kind, event.value[0], event.value[1]};
    if (markerCount_ < kMarkerCapacity) {
        ++markerCount_;
    } else {
        markerHead_ = (markerHead_ + 1) % kMarkerCapacity;
    }
    update();
}

void ForcePlot::clear()
{
    series_.clear();
    markerHead_ = markerCount_ = 0;
    update();
}

void ForcePlot::setForceLimit(double newtons)
{
    if (newtons == forceLimit_) return;
    forceLimit_ = newtons;
    update();
}

void ForcePlot::setWindowSeconds(double seconds)
{
    const double w = std::clamp(seconds, 1.0, 600.0);
    if (w == window_) return;
    window_ = w;
    update();
    emit windowSecondsChanged(window_);
}

void ForcePlot::setDepthAxisMax(double metres)
{
    depthMax_ = std::max(1e-3, metres);
    update();
}

void ForcePlot::paintEvent(QPaintEvent*)
{
    QElapsedTimer timer;
    timer.start();
    QPainter p(this);
    render(p, QRectF(rect()));
    ++paints_;
    paintSeconds_ += static_cast<double>(timer.nsecsElapsed()) * 1e-9;
}

void ForcePlot::wheelEvent(QWheelEvent* event)
{
    const int delta = event->angleDelta().y();
    if (delta != 0) setWindowSeconds(delta > 0 ? window_ / 1.25 : window_ * 1.25);
    event->accept();
}

void ForcePlot::contextMenuEvent(QContextMenuEvent* event)
{
    QMenu menu(this);
    for (const double seconds : {5.0, 10.0, 30.0, 60.0, 300.0}) {
        QAction* a = menu.addAction(tr("Show the last %1 s").arg(seconds));
        a->setCheckable(true);
        a->setChecked(seconds == window_);
        connect(a, &QAction::triggered, this, [this, seconds] { setWindowSeconds(seconds); });
    }
    menu.addSeparator();
    menu.addAction(tr("Clear"), this, &ForcePlot::clear);
    menu.exec(event->globalPos());
}

void ForcePlot::render(QPainter& p, const QRectF& rect)
{
    p.save();
    p.setRenderHint(QPainter::Antialiasing, true);
    p.setClipRect(rect);
    p.fillRect(rect, Qt::white);

    const QFontMetricsF fm(p.font(), p.device());
    const double em = fm.height();
    const double left = fm.horizontalAdvance(QStringLiteral("-88.8")) + 1.2 * em;
    const double right = fm.horizontalAdvance(QStringLiteral("888")) + 1.6 * em;
    const QRectF plot = rect.adjusted(left, 1.7 * em, -right, -2.0 * em);
    plotArea_ = plot;
    if (plot.width() < 4 || plot.height() < 4) {
        p.restore();
        return;
    }

    // Time window: the newest window_ seconds; while there is less data, from the first sample.
    double t1 = series_.lastTime();
    double t0 = t1 - window_;
    if (series_.empty()) {
        t0 = 0;
        t1 = window_;
    } else if (series_.firstTime() > t0) {
        t0 = series_.firstTime();
        t1 = t0 + window_;
    }
    const std::size_t columns = static_cast<std::size_t>(std::max(1.0, std::floor(plot.width())));
    if (columns_.size() < columns) columns_.resize(columns);
    const std::span<MinMaxSeries::Column> cols(columns_.data(), columns);
    series_.decimate(t0, t1 + 1e-12, cols);

    // Force axis: from 0 (or below, if the data go negative) to above the limit and the data.
    double dataMin = 0, dataMax = 0;
    for (const auto& c : cols) {
        if (c.count == 0) continue;
        dataMin = std::min<double>(dataMin, c.min[0]);
        dataMax = std::max<double>(dataMax, c.max[0]);
    }
    forceMin_ = dataMin < 0 ? dataMin * 1.1 : 0.0;
    forceMax_ = std::max({forceLimit_ > 0 ? forceLimit_ * 1.15 : 0.0, dataMax * 1.1, 0.5});
    const auto yForce = [&](double f) {
        return plot.bottom() - (f - forceMin_) / (forceMax_ - forceMin_) * plot.height();
    };
    const auto yDepth = [&](double d) { return plot.bottom() - d / depthMax_ * plot.height(); };
    const auto xTime = [&](double t) { return plot.left() + (t - t0) / (t1 - t0) * plot.width(); };

    // Grid and axes.
    p.fillRect(plot, QColor(251, 252, 253));
    p.setPen(QPen(kGridColour, 0));
    const double fStep = niceStep((forceMax_ - forceMin_) / 5.0);
    p.setPen(kTextColour);
    for (double f = std::ceil(forceMin_ / fStep) * fStep; f <= forceMax_ + 1e-9; f += fStep) {
        const double y = yForce(f);
        p.setPen(QPen(kGridColour, 0));
        p.drawLine(QPointF(plot.left(), y), QPointF(plot.right(), y));
        p.setPen(kForceColour.darker(130));
        p.drawText(QRectF(rect.left(), y - em / 2, left - 0.4 * em, em), Qt::AlignRight | Qt::AlignVCenter,
                   number(f, fStep));
    }
    const double depthMm = depthMax_ * 1e3;
    const double dStep = niceStep(depthMm / 4.0);
    p.setPen(kDepthColour.darker(120));
    for (double d = 0; d <= depthMm + 1e-9; d += dStep) {
        const double y = yDepth(d * 1e-3);
        p.drawText(QRectF(plot.right() + 0.4 * em, y - em / 2, right - 0.4 * em, em), Qt::AlignLeft | Qt::AlignVCenter,
                   number(d, dStep));
    }
    const double tStep = niceStep(window_ / 6.0);
    for (double t = std::ceil(t0 / tStep) * tStep; t <= t1 + 1e-9; t += tStep) {
        const double x = xTime(t);
        p.setPen(QPen(kGridColour, 0));
        p.drawLine(QPointF(x, plot.top()), QPointF(x, plot.bottom()));
        p.setPen(kTextColour);
        p.drawText(QRectF(x - 3 * em, plot.bottom() + 0.2 * em, 6 * em, em), Qt::AlignHCenter | Qt::AlignTop,
                   number(t, tStep));
    }
    p.setPen(kTextColour);
    p.drawText(QRectF(plot.left(), plot.bottom() + 1.0 * em, plot.width(), em), Qt::AlignHCenter | Qt::AlignTop,
               tr("time (s)"));
    p.setPen(QPen(QColor(150, 155, 165), 0));
    p.setBrush(Qt::NoBrush);
    p.drawRect(plot);

    // Curves: two points per column (min and max), ordered to continue from the previous one;
    // a gap of empty columns breaks the line.
    p.setClipRect(plot.adjusted(-1, -1, 1, 1));
    const auto drawCurve = [&](QPolygonF& line, int channel, const QColor& colour, const auto& y) {
        line.clear();
        p.setPen(QPen(colour, 1.6));
        qsizetype segmentStart = 0;
        std::size_t lastColumn = 0;
        double lastY = 0;
        for (std::size_t c = 0; c < columns; ++c) {
            const auto& col = cols[c];
            if (col.count == 0) continue;
            if (line.size() > segmentStart && c > lastColumn + 2) {
                p.drawPolyline(line.constData() + segmentStart, static_cast<int>(line.size() - segmentStart));
                segmentStart = line.size();
            }
            const double x = plot.left() + static_cast<double>(c) + 0.5;
            const double yMin = y(col.min[channel]);
            const double yMax = y(col.max[channel]);
            const bool minFirst = line.size() == segmentStart || std::abs(lastY - yMin) <= std::abs(lastY - yMax);
            line.append(QPointF(x, minFirst ? yMin : yMax));
            line.append(QPointF(x, minFirst ? yMax : yMin));
            lastY = minFirst ? yMax : yMin;
            lastColumn = c;
        }
        if (line.size() > segmentStart) {
            p.drawPolyline(line.constData() + segmentStart, static_cast<int>(line.size() - segmentStart));
        }
    };
    drawCurve(depthLine_, 1, kDepthColour, yDepth);
    drawCurve(forceLine_, 0, kForceColour, yForce);

    // Force limit.
    if (forceLimit_ > 0) {
        const double y = yForce(forceLimit_);
        p.setPen(QPen(kLimitColour, 1.5, Qt::DashLine));
        p.drawLine(QPointF(plot.left(), y), QPointF(plot.right(), y));
        p.setPen(kLimitColour);
        p.drawText(QRectF(plot.left() + 0.4 * em, y - 1.1 * em, plot.width(), em), Qt::AlignLeft | Qt::AlignBottom,
                   tr("limit %1 N").arg(forceLimit_, 0, 'f', 1));
    }

    // Event markers, labels staggered over two rows.
    int row = 0;
    for (std::size_t i = 0; i < markerCount_; ++i) {
        const Marker& m = markers_[(markerHead_ + i) % kMarkerCapacity];
        if (m.time < t0 || m.time > t1) continue;
        const double x = xTime(m.time);
        const bool puncture = m.kind == SessionEventKind::Puncture;
        const QColor colour = puncture ? kPunctureColour : kFaultColour;
        p.setPen(QPen(colour, 1.2, puncture ? Qt::DashDotLine : Qt::SolidLine));
        p.drawLine(QPointF(x, plot.top()), QPointF(x, plot.bottom()));
        const QString label = puncture ? tr("puncture %1 N").arg(m.force, 0, 'f', 2) : tr("fault");
        p.setPen(colour);
        const double y = plot.top() + (0.2 + 1.1 * (row % 2)) * em;
        const double w = fm.horizontalAdvance(label) + 0.5 * em;
        const bool leftOfMarker = x + 0.3 * em + w > plot.right(); // keep the label inside the plot
        p.drawText(QRectF(leftOfMarker ? x - 0.3 * em - w : x + 0.3 * em, y, w, em),
                   (leftOfMarker ? Qt::AlignRight : Qt::AlignLeft) | Qt::AlignTop, label);
        ++row;
    }

    // Legend and axis units above the plot.
    p.setClipRect(rect);
    const double ly = rect.top() + 0.35 * em;
    double lx = plot.left();
    const auto legend = [&](const QColor& colour, const QString& text, Qt::PenStyle style) {
        p.setPen(QPen(colour, 2.0, style));
        p.drawLine(QPointF(lx, ly + em / 2), QPointF(lx + 1.6 * em, ly + em / 2));
        p.setPen(kTextColour);
        const double w = fm.horizontalAdvance(text);
        p.drawText(QRectF(lx + 2.0 * em, ly, w + em, em), Qt::AlignLeft | Qt::AlignVCenter, text);
        lx += 2.0 * em + w + 1.5 * em;
    };
    legend(kForceColour, tr("needle force (N)"), Qt::SolidLine);
    legend(kDepthColour, tr("insertion depth (mm)"), Qt::SolidLine);
    if (forceLimit_ > 0) legend(kLimitColour, tr("force limit"), Qt::DashLine);
    legend(kPunctureColour, tr("puncture"), Qt::DashDotLine);
    p.restore();
}

} // namespace ns::ui
