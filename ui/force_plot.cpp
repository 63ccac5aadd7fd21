#include "ui/force_plot.hpp"

#include <QContextMenuEvent>
#include <QElapsedTimer>
#include <QMenu>
#include <QMouseEvent>
#include <QPaintEvent>
#include <QPainter>
#include <QScrollBar>
#include <QToolButton>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>
#include <cstring>

namespace ns::ui {

namespace {

const QColor kForceColour(32, 104, 214);
const QColor kDepthColour(226, 124, 18);
const QColor kLimitColour(214, 38, 38);
const QColor kPunctureColour(176, 40, 166);
const QColor kFaultColour(214, 38, 38);
const QColor kStopColour(150, 0, 0);
const QColor kStepColour(120, 128, 140);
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

QColor markerColour(ForcePlot::MarkerKind k)
{
    switch (k) {
    case ForcePlot::MarkerKind::Puncture: return kPunctureColour;
    case ForcePlot::MarkerKind::Fault: return kFaultColour;
    case ForcePlot::MarkerKind::EmergencyStop: return kStopColour;
    case ForcePlot::MarkerKind::Step: return kStepColour;
    }
    return kStepColour;
}

QString markerLabel(const ForcePlot::Marker& m)
{
    switch (m.kind) {
    case ForcePlot::MarkerKind::Puncture: return ForcePlot::tr("puncture %1 N").arg(m.force, 0, 'f', 2);
    case ForcePlot::MarkerKind::Fault: return ForcePlot::tr("fault");
    case ForcePlot::MarkerKind::EmergencyStop: return ForcePlot::tr("E-stop");
    case ForcePlot::MarkerKind::Step: return QString::fromUtf8(toString(m.step));
    }
    return {};
}

constexpr int kScrollHeight = 18;

} // namespace

struct ForcePlot::Frame {
    QRectF plot;
    double t0 = 0, t1 = 1, em = 10;
    double forceMin = 0, forceMax = 1, depthMax = 0.08;
    double x(double t) const { return plot.left() + (t - t0) / (t1 - t0) * plot.width(); }
    double yForce(double f) const { return plot.bottom() - (f - forceMin) / (forceMax - forceMin) * plot.height(); }
    double yDepth(double d) const { return plot.bottom() - d / depthMax * plot.height(); }
};

ForcePlot::ForcePlot(QWidget* parent, std::size_t capacity, std::size_t history)
    : QWidget(parent), series_(capacity, history)
{
    setAttribute(Qt::WA_OpaquePaintEvent);
    setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Expanding);
    setAccessibleName(tr("Needle force plot"));
    setToolTip(tr("Wheel: change the time window; drag or the scroll bar: scroll through the session; "
                  "Live: back to the newest data; right click: window presets"));
    scroll_ = new QScrollBar(Qt::Horizontal, this);
    // Opaque: its repaint at every sample's range change does not repaint the plot beneath it.
    scroll_->setAutoFillBackground(true);
    scroll_->setObjectName(QStringLiteral("forcePlotTime"));
    scroll_->setAccessibleName(tr("Force plot time"));
    scroll_->setToolTip(tr("Scroll through the whole session (time at the window's right edge)"));
    liveButton_ = new QToolButton(this);
    liveButton_->setObjectName(QStringLiteral("forcePlotLive"));
    liveButton_->setText(tr("Live"));
    liveButton_->setAccessibleName(tr("Force plot live"));
    liveButton_->setToolTip(tr("Return the force plot to the newest data"));
    liveButton_->setCheckable(true);
    liveButton_->setChecked(true);
    connect(liveButton_, &QToolButton::clicked, this, [this] { goLive(); });
    connect(scroll_, &QScrollBar::valueChanged, this, &ForcePlot::onScrolled);
    quietRepaint_.setSingleShot(true);
    quietRepaint_.setInterval(kQuietRepaintMs);
    connect(&quietRepaint_, &QTimer::timeout, this, qOverload<>(&QWidget::update));
    syncScrollBar();
}

void ForcePlot::appendSample(double time, double force, double depth)
{
    series_.append(time, {static_cast<float>(force), static_cast<float>(depth)});
    samplesAppended(drawsDifferently(force, depth), force, depth);
}

void ForcePlot::appendSamples(const ControlSample* samples, std::size_t count)
{
    bool different = false;
    for (std::size_t i = 0; i < count; ++i) {
        series_.append(samples[i].time,
                       {static_cast<float>(samples[i].forceFiltered), static_cast<float>(samples[i].needleDepth)});
        different = different || drawsDifferently(samples[i].forceFiltered, samples[i].needleDepth);
    }
    if (count == 0) return;
    samplesAppended(different, samples[count - 1].forceFiltered, samples[count - 1].needleDepth);
}

bool ForcePlot::drawsDifferently(double force, double depth) const
{
    if (!haveShown_) return true;
    // Before the first render the axes are unknown: any change counts.
    const double h = plotArea_.height() >= 4 ? plotArea_.height() : 0.0;
    const double forceTolerance = h > 0 ? 0.5 * (forceMax_ - forceMin_) / h : 0.0;
    const double depthTolerance = h > 0 ? 0.5 * depthMax_ / h : 0.0;
    return std::abs(force - shownForce_) > forceTolerance || std::abs(depth - shownDepth_) > depthTolerance;
}

void ForcePlot::samplesAppended(bool different, double newestForce, double newestDepth)
{
    syncScrollBar(true); // its range is the data's, whatever is drawn
    if (!different) {
        // The curves are flat where they were: only the time axis scrolls, at the quiet rate.
        if (!quietRepaint_.isActive()) quietRepaint_.start();
        return;
    }
    shownForce_ = newestForce;
    shownDepth_ = newestDepth;
    haveShown_ = true;
    quietRepaint_.stop();
    update();
}

void ForcePlot::addEvent(const SessionEvent& event)
{
    Marker m{event.time, MarkerKind::Puncture, event.value[0], event.value[1], ProcedureStep::SetTargetAndEntry};
    switch (event.kind) {
    case SessionEventKind::Puncture: break;
    case SessionEventKind::Fault: m.kind = MarkerKind::Fault; break;
    case SessionEventKind::OperatorAction:
        if (std::strncmp(event.reason, "emergency stop pressed", 22) != 0) return;
        m.kind = MarkerKind::EmergencyStop;
        break;
    case SessionEventKind::ProcedureStep:
        if (event.from == event.to || event.to >= static_cast<std::uint8_t>(ProcedureStep::Count)) return;
        m.kind = MarkerKind::Step;
        m.step = static_cast<ProcedureStep>(event.to);
        break;
    default: return;
    }
    // Events come in time order; one out of order (a replay seek) is put in its place.
    const auto at = std::upper_bound(markers_.begin(), markers_.end(), m.time,
                                     [](double t, const Marker& k) { return t < k.time; });
    markers_.insert(at, m);
    update();
}

void ForcePlot::clear()
{
    haveShown_ = false;
    series_.clear();
    markers_.clear();
    syncScrollBar();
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
    const double w = std::clamp(seconds, 1.0, kMaxWindowSeconds);
    if (w == window_) return;
    window_ = w;
    syncScrollBar();
    update();
    emit windowSecondsChanged(window_);
}

void ForcePlot::setDepthAxisMax(double metres)
{
    depthMax_ = std::max(1e-3, metres);
    update();
}

void ForcePlot::setLive(bool live)
{
    liveButton_->setChecked(live);
    if (live == live_) return;
    live_ = live;
    emit liveChanged(live_);
}

void ForcePlot::goLive()
{
    setLive(true);
    syncScrollBar();
    update();
}

void ForcePlot::scrollTo(double endTime)
{
    const bool atEnd = series_.empty() || endTime >= series_.lastTime();
    viewEnd_ = endTime;
    setLive(atEnd);
    syncScrollBar();
    update();
}

std::pair<double, double> ForcePlot::visibleRange() const
{
    if (series_.empty()) return {0, window_};
    const double first = series_.firstTime(), last = series_.lastTime();
    // Live: the newest window_ seconds; while there is less data, from the first sample.
    double t1 = live_ ? last : std::clamp(viewEnd_, first + window_, std::max(last, first + window_));
    double t0 = t1 - window_;
    if (first > t0) {
        t0 = first;
        t1 = t0 + window_;
    }
    return {t0, t1};
}

// The scroll bar in milliseconds: its value is the window's right edge.
void ForcePlot::syncScrollBar(bool onlyIfVisible)
{
    const double first = series_.empty() ? 0 : series_.firstTime();
    const double last = series_.empty() ? 0 : series_.lastTime();
    const auto ms = [](double t) { return static_cast<int>(std::llround(std::clamp(t * 1e3, -2e9, 2e9))); };
    const int lo = ms(first + window_), hi = std::max(lo, ms(last));
    if (onlyIfVisible && live_ && lo == scroll_->minimum() && hi >= scroll_->maximum() && scroll_->isEnabled()) {
        // Live, the handle sits at the right end; its length, page / (range + page) of the bar,
        // shrinks by page * width / (range + page)^2 px per ms of range.
        const double page = std::max(1, ms(window_));
        const double total = static_cast<double>(hi - lo) + page;
        const double pxPerMs = page * std::max(1, scroll_->width()) / (total * total);
        if (static_cast<double>(hi - scroll_->maximum()) * pxPerMs < 0.5) return;
    }
    syncing_ = true;
    scroll_->setRange(lo, hi);
    scroll_->setPageStep(std::max(1, ms(window_)));
    scroll_->setSingleStep(std::max(1, ms(window_ / 10)));
    scroll_->setValue(live_ ? hi : std::clamp(ms(viewEnd_), lo, hi));
    scroll_->setEnabled(hi > lo);
    syncing_ = false;
}

void ForcePlot::onScrolled(int value)
{
    if (syncing_) return;
    if (value >= scroll_->maximum()) {
        goLive();
        return;
    }
    viewEnd_ = value * 1e-3;
    setLive(false);
    update();
}

QRectF ForcePlot::plotRect() const
{
    return QRectF(0, 0, width(), std::max(0, height() - kScrollHeight));
}

void ForcePlot::paintEvent(QPaintEvent*)
{
    QElapsedTimer timer;
    timer.start();
    QPainter p(this);
    render(p, plotRect());
    ++paints_;
    paintSeconds_ += static_cast<double>(timer.nsecsElapsed()) * 1e-9;
}

void ForcePlot::resizeEvent(QResizeEvent*)
{
    const int buttonW = std::max(liveButton_->sizeHint().width(), 44);
    scroll_->setGeometry(0, height() - kScrollHeight, std::max(0, width() - buttonW), kScrollHeight);
    liveButton_->setGeometry(width() - buttonW, height() - kScrollHeight, buttonW, kScrollHeight);
}

void ForcePlot::wheelEvent(QWheelEvent* event)
{
    const int delta = event->angleDelta().y() != 0 ? event->angleDelta().y() : event->angleDelta().x();
    if (delta != 0 && (event->modifiers() & Qt::ShiftModifier)) {
        const auto [t0, t1] = visibleRange();
        scrollTo(t1 + (delta > 0 ? -0.2 : 0.2) * window_);
        (void)t0;
    } else if (delta != 0) {
        setWindowSeconds(delta > 0 ? window_ / 1.25 : window_ * 1.25);
    }
    event->accept();
}

void ForcePlot::mousePressEvent(QMouseEvent* event)
{
    if (event->button() != Qt::LeftButton) return QWidget::mousePressEvent(event);
    dragX_ = event->position().x();
    dragEnd_ = visibleRange().second;
    event->accept();
}

void ForcePlot::mouseMoveEvent(QMouseEvent* event)
{
    if (!(event->buttons() & Qt::LeftButton) || plotArea_.width() <= 0) return QWidget::mouseMoveEvent(event);
    const double dt = (event->position().x() - dragX_) / plotArea_.width() * window_;
    if (std::abs(event->position().x() - dragX_) >= 2) scrollTo(dragEnd_ - dt);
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
    menu.addAction(tr("Show the whole session"), this, [this] {
        if (!series_.empty()) setWindowSeconds(std::max(1.0, series_.lastTime() - series_.firstTime()));
    });
    menu.addAction(tr("Live"), this, &ForcePlot::goLive);
    menu.addSeparator();
    menu.addAction(tr("Clear"), this, &ForcePlot::clear);
    menu.exec(event->globalPos());
}

// The legend, in rows that wrap at the rect's width. Returns its height; draws when asked.
double ForcePlot::layoutLegend(QPainter& p, const QRectF& rect, bool draw)
{
    const QFontMetricsF fm(p.font(), p.device());
    const double em = fm.height();
    struct Entry {
        QColor colour;
        QString text;
        Qt::PenStyle style;
    };
    std::vector<Entry> entries = {{kForceColour, tr("needle force (N)"), Qt::SolidLine},
                                  {kDepthColour, tr("insertion depth (mm)"), Qt::SolidLine}};
    if (forceLimit_ > 0) entries.push_back({kLimitColour, tr("force limit"), Qt::DashLine});
    entries.push_back({kPunctureColour, tr("puncture"), Qt::DashDotLine});
    entries.push_back({kFaultColour, tr("fault / E-stop"), Qt::SolidLine});
    entries.push_back({kStepColour, tr("step"), Qt::DotLine});
    if (draw) legendRects_.clear();
    double x = rect.left() + 0.5 * em, y = rect.top() + 0.3 * em;
    for (const Entry& e : entries) {
        const double w = 2.0 * em + fm.horizontalAdvance(e.text) + 0.3 * em;
        if (x + w > rect.right() && x > rect.left() + 0.5 * em) {
            x = rect.left() + 0.5 * em;
            y += 1.15 * em;
        }
        if (draw) {
            p.setPen(QPen(e.colour, 2.0, e.style));
            p.drawLine(QPointF(x, y + em / 2), QPointF(x + 1.6 * em, y + em / 2));
            p.setPen(kTextColour);
            const QRectF box(x + 2.0 * em, y, w - 2.0 * em, em);
            p.drawText(box, Qt::AlignLeft | Qt::AlignVCenter, e.text);
            legendRects_.push_back(QRectF(x, y, w, em));
        }
        x += w + 1.2 * em;
    }
    return y + 1.15 * em - rect.top();
}

void ForcePlot::renderAxes(QPainter& p, const QRectF& rect, const Frame& f)
{
    const double em = f.em;
    const QRectF& plot = f.plot;
    p.fillRect(plot, QColor(251, 252, 253));
    const double fStep = niceStep((f.forceMax - f.forceMin) / 5.0);
    for (double v = std::ceil(f.forceMin / fStep) * fStep; v <= f.forceMax + 1e-9; v += fStep) {
        const double y = f.yForce(v);
        p.setPen(QPen(kGridColour, 0));
        p.drawLine(QPointF(plot.left(), y), QPointF(plot.right(), y));
        p.setPen(kForceColour.darker(130));
        p.drawText(QRectF(rect.left() + 1.2 * em, y - em / 2, plot.left() - rect.left() - 1.6 * em, em),
                   Qt::AlignRight | Qt::AlignVCenter, number(v, fStep));
    }
    const double depthMm = f.depthMax * 1e3;
    const double dStep = niceStep(depthMm / 4.0);
    p.setPen(kDepthColour.darker(120));
    for (double d = 0; d <= depthMm + 1e-9; d += dStep) {
        const double y = f.yDepth(d * 1e-3);
        p.drawText(QRectF(plot.right() + 0.4 * em, y - em / 2, rect.right() - plot.right() - 1.6 * em, em),
                   Qt::AlignLeft | Qt::AlignVCenter, number(d, dStep));
    }
    const double tStep = niceStep((f.t1 - f.t0) / 6.0);
    for (double t = std::ceil(f.t0 / tStep) * tStep; t <= f.t1 + 1e-9; t += tStep) {
        const double x = f.x(t);
        p.setPen(QPen(kGridColour, 0));
        p.drawLine(QPointF(x, plot.top()), QPointF(x, plot.bottom()));
        p.setPen(kTextColour);
        p.drawText(QRectF(x - 3 * em, plot.bottom() + 0.2 * em, 6 * em, em), Qt::AlignHCenter | Qt::AlignTop,
                   number(t, tStep));
    }
    // Axis titles: time under the ticks, force and depth rotated beside their axes.
    p.setPen(kTextColour);
    axisTitleRects_[2] = QRectF(plot.left(), plot.bottom() + 1.1 * em, plot.width(), em);
    p.drawText(axisTitleRects_[2], Qt::AlignHCenter | Qt::AlignTop, live_ ? tr("time (s), live") : tr("time (s)"));
    const auto vertical = [&](double x, const QColor& colour, const QString& text, int slot) {
        p.save();
        p.translate(x, plot.center().y());
        p.rotate(-90);
        p.setPen(colour);
        const QRectF box(-plot.height() / 2, 0, plot.height(), em);
        p.drawText(box, Qt::AlignHCenter | Qt::AlignTop, text);
        p.restore();
        axisTitleRects_[static_cast<std::size_t>(slot)] = QRectF(x, plot.top(), em, plot.height());
    };
    vertical(rect.left() + 0.1 * em, kForceColour.darker(130), tr("force (N)"), 0);
    vertical(rect.right() - 1.1 * em, kDepthColour.darker(120), tr("depth (mm)"), 1);
    p.setPen(QPen(QColor(150, 155, 165), 0));
    p.setBrush(Qt::NoBrush);
    p.drawRect(plot);
}

// Curves: two points per column (min and max), ordered to continue from the previous one; a gap
// of empty columns breaks the line.
void ForcePlot::renderCurves(QPainter& p, const Frame& f, std::span<const MinMaxSeries::Column> cols)
{
    p.setClipRect(f.plot.adjusted(-1, -1, 1, 1));
    const auto drawCurve = [&](QPolygonF& line, int channel, const QColor& colour, auto y) {
        line.clear();
        p.setPen(QPen(colour, 1.6));
        qsizetype segmentStart = 0;
        std::size_t lastColumn = 0;
        double lastY = 0;
        for (std::size_t c = 0; c < cols.size(); ++c) {
            const auto& col = cols[c];
            if (col.count == 0) continue;
            if (line.size() > segmentStart && c > lastColumn + 2) {
                p.drawPolyline(line.constData() + segmentStart, static_cast<int>(line.size() - segmentStart));
                segmentStart = line.size();
            }
            const double x = f.plot.left() + static_cast<double>(c) + 0.5;
            const double yMin = y(col.min[channel]), yMax = y(col.max[channel]);
            const bool minFirst = line.size() == segmentStart || std::abs(lastY - yMin) <= std::abs(lastY - yMax);
            line.append(QPointF(x, minFirst ? yMin : yMax));
            line.append(QPointF(x, minFirst ? yMax : yMin));
            lastY = minFirst ? yMax : yMin;
            lastColumn = c;
        }
        if (line.size() > segmentStart)
            p.drawPolyline(line.constData() + segmentStart, static_cast<int>(line.size() - segmentStart));
    };
    drawCurve(depthLine_, 1, kDepthColour, [&](double d) { return f.yDepth(d); });
    drawCurve(forceLine_, 0, kForceColour, [&](double v) { return f.yForce(v); });
    if (forceLimit_ > 0) {
        const double y = f.yForce(forceLimit_);
        p.setPen(QPen(kLimitColour, 1.5, Qt::DashLine));
        p.drawLine(QPointF(f.plot.left(), y), QPointF(f.plot.right(), y));
        p.setPen(kLimitColour);
        p.drawText(QRectF(f.plot.left() + 0.4 * f.em, y - 1.1 * f.em, f.plot.width(), f.em),
                   Qt::AlignLeft | Qt::AlignBottom, tr("limit %1 N").arg(forceLimit_, 0, 'f', 1));
    }
}

// Markers in the window (binary search: markers are in time order), labels staggered over two
// rows at the top (events) or along the bottom (steps), kept inside the plot.
void ForcePlot::renderMarkers(QPainter& p, const Frame& f)
{
    const QFontMetricsF fm(p.font(), p.device());
    const double em = f.em;
    auto it =
        std::lower_bound(markers_.begin(), markers_.end(), f.t0, [](const Marker& k, double t) { return k.time < t; });
    markersDrawn_ = 0;
    int row = 0;
    for (; it != markers_.end() && it->time <= f.t1; ++it) {
        const Marker& m = *it;
        const double x = f.x(m.time);
        const QColor colour = markerColour(m.kind);
        const bool step = m.kind == MarkerKind::Step;
        p.setPen(QPen(colour, step ? 1.0 : 1.2,
                      m.kind == MarkerKind::Puncture ? Qt::DashDotLine
                      : step                         ? Qt::DotLine
                                                     : Qt::SolidLine));
        p.drawLine(QPointF(x, f.plot.top()), QPointF(x, f.plot.bottom()));
        ++markersDrawn_;
        const QString label = markerLabel(m);
        const double w = fm.horizontalAdvance(label) + 0.5 * em;
        const double y = step ? f.plot.bottom() - 1.1 * em : f.plot.top() + (0.2 + 1.1 * (row++ % 2)) * em;
        const bool leftOfMarker = x + 0.3 * em + w > f.plot.right();
        p.setPen(colour);
        p.drawText(QRectF(leftOfMarker ? x - 0.3 * em - w : x + 0.3 * em, y, w, em),
                   (leftOfMarker ? Qt::AlignRight : Qt::AlignLeft) | Qt::AlignTop, label);
    }
}

void ForcePlot::render(QPainter& p, const QRectF& rect)
{
    p.save();
    p.setRenderHint(QPainter::Antialiasing, true);
    p.setClipRect(rect);
    p.fillRect(rect, Qt::white);
    const QFontMetricsF fm(p.font(), p.device());
    Frame f;
    f.em = fm.height();
    const double left = fm.horizontalAdvance(QStringLiteral("-88.8")) + 2.2 * f.em;
    const double right = fm.horizontalAdvance(QStringLiteral("888")) + 2.6 * f.em;
    const double legendH = layoutLegend(p, rect, false);
    f.plot = rect.adjusted(left, legendH + 0.3 * f.em, -right, -2.3 * f.em);
    plotArea_ = f.plot;
    if (f.plot.width() < 4 || f.plot.height() < 4) {
        p.restore();
        return;
    }
    std::tie(f.t0, f.t1) = visibleRange();
    const auto columns = static_cast<std::size_t>(std::max(1.0, std::floor(f.plot.width())));
    if (columns_.size() < columns) columns_.resize(columns);
    const std::span<MinMaxSeries::Column> cols(columns_.data(), columns);
    series_.decimate(f.t0, f.t1 + 1e-12, cols);
    // Force axis: from 0 (or below, if the data go negative) to above the limit and the data.
    double dataMin = 0, dataMax = 0;
    for (const auto& c : cols) {
        if (c.count == 0) continue;
        dataMin = std::min<double>(dataMin, c.min[0]);
        dataMax = std::max<double>(dataMax, c.max[0]);
    }
    forceMin_ = f.forceMin = dataMin < 0 ? dataMin * 1.1 : 0.0;
    forceMax_ = f.forceMax = std::max({forceLimit_ > 0 ? forceLimit_ * 1.15 : 0.0, dataMax * 1.1, 0.5});
    f.depthMax = depthMax_;
    renderAxes(p, rect, f);
    renderCurves(p, f, cols);
    renderMarkers(p, f);
    p.setClipRect(rect);
    layoutLegend(p, rect, true);
    p.restore();
}

} // namespace ns::ui
