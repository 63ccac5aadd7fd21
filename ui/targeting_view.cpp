#include "ui/targeting_view.hpp"

#include <QLabel>
#include <QPainter>
#include <QPainterPath>
#include <QVBoxLayout>
#include <algorithm>
#include <array>
#include <cmath>

namespace ns::ui {

namespace {

constexpr double kBarWidth = 12;
constexpr double kBarMargin = 38; ///< px right of the plot for the depth gauge and its text

QColor color(unsigned argb)
{
    return QColor::fromRgba(argb);
}

/// The smallest 1-2-5 range (mm) that holds the offset with a margin and shows the tolerance circle.
double rangeFor(double lateralMm, double toleranceMm)
{
    static constexpr std::array<double, 9> kRanges{1, 2, 5, 10, 20, 50, 100, 200, 500};
    const double need = std::max(1.25 * lateralMm, 2.5 * toleranceMm);
    for (double r : kRanges)
        if (r >= need) return r;
    return kRanges.back();
}

QString deg(double rad)
{
    return QString::number(rad2deg(rad), 'f', 1) + QChar(0x00b0);
}

QString modeWord(const GuidanceViewState& s)
{
    switch (s.mode) {
    case GuidanceMode::NoTarget: return QStringLiteral("No target set");
    case GuidanceMode::NotEngaged: return QStringLiteral("Engage to align");
    case GuidanceMode::Aligning: return s.guidance.aligned ? QStringLiteral("ALIGNED") : QStringLiteral("ALIGNING");
    case GuidanceMode::Locked: return QStringLiteral("Orientation locked");
    case GuidanceMode::Clutch: return QStringLiteral("Clutch held");
    case GuidanceMode::Stopped: return QStringLiteral("Stopped");
    }
    return {};
}

void drawArrow(QPainter& p, QPointF from, QPointF to)
{
    const QPointF d = to - from;
    const double len = std::hypot(d.x(), d.y());
    if (len < 4) return;
    const QPointF u = d / len;
    const QPointF n(-u.y(), u.x());
    const double head = std::min(10.0, 0.4 * len);
    p.setPen(QPen(color(targeting_colors::kArrow), 3, Qt::SolidLine, Qt::RoundCap));
    p.drawLine(from, to - u * head * 0.8);
    QPolygonF tip;
    tip << to << to - u * head + n * head * 0.55 << to - u * head - n * head * 0.55;
    p.setPen(Qt::NoPen);
    p.setBrush(color(targeting_colors::kArrow));
    p.drawPolygon(tip);
}

void drawPlot(QPainter& p, const GuidanceViewState& s, const TargetingLayout& l)
{
    p.setPen(QPen(QColor(90, 96, 106), 1));
    p.setBrush(QColor(40, 45, 52));
    p.drawEllipse(l.centre, l.radius, l.radius);
    p.setPen(QPen(QColor(200, 204, 210), 1));
    p.drawLine(l.centre - QPointF(l.radius, 0), l.centre + QPointF(l.radius, 0));
    p.drawLine(l.centre - QPointF(0, l.radius), l.centre + QPointF(0, l.radius));
    p.setPen(QColor(200, 204, 210));
    const QFontMetricsF fm(p.font());
    p.drawText(QPointF(l.forwardLabel.left(), l.forwardLabel.top() + fm.ascent()), QStringLiteral("fwd"));
    p.drawText(QPointF(l.plot.right() - fm.horizontalAdvance(QStringLiteral("right")), l.centre.y() - 3),
               QStringLiteral("right"));
    if (!l.showTarget) return;
    p.setPen(QPen(color(targeting_colors::kTolerance), 1.5, Qt::DashLine));
    p.setBrush(Qt::NoBrush);
    p.drawEllipse(l.centre, l.toleranceRadius, l.toleranceRadius);
    const QPointF toDot = l.dot - l.centre;
    const double toDotLength = std::hypot(toDot.x(), toDot.y());
    if (l.showArrow && toDotLength > 10) drawArrow(p, l.centre, l.dot - toDot / toDotLength * 8); // to the dot's rim
    const bool aligned = s.guidance.aligned;
    p.setPen(QPen(Qt::white, 1.5));
    p.setBrush(color(aligned ? targeting_colors::kTargetAligned : targeting_colors::kTargetFar));
    p.drawEllipse(l.dot, 6, 6);
    if (l.showArrow && toDotLength > 10) { // the tilt's size beside the arrow's middle, off its line
        const Guidance& g = s.guidance;
        const QString amount = deg(std::hypot(g.right, g.forward)) + QStringLiteral(" tilt");
        QPointF n(-toDot.y() / toDotLength, toDot.x() / toDotLength);
        if (n.y() < 0) n = -n; // below the arrow
        const QPointF at = (l.centre + l.dot) / 2 + n * (6 + fm.height() / 2);
        const QRectF box(at.x() - fm.horizontalAdvance(amount) / 2, at.y() - fm.height() / 2,
                         fm.horizontalAdvance(amount), fm.height());
        p.setPen(color(targeting_colors::kArrow));
        p.drawText(box, Qt::AlignCenter, amount);
    }
}

void drawDepth(QPainter& p, const GuidanceViewState& s, const TargetingLayout& l)
{
    p.setPen(QPen(QColor(150, 155, 162), 1));
    p.setBrush(QColor(40, 45, 52));
    p.drawRect(l.depthBar);
    QRectF fill = l.depthBar;
    fill.setHeight(l.depthBar.height() * l.depthFraction);
    p.setPen(Qt::NoPen);
    p.setBrush(color(targeting_colors::kDepth));
    p.drawRect(fill);
    p.setPen(QColor(220, 224, 230));
    const QFontMetricsF fm(p.font());
    const QString depth = QString::number(s.depth * 1e3, 'f', 0);
    const QString total = l.showTarget ? QString::number(s.guidance.axialDistance * 1e3, 'f', 0) : QStringLiteral("-");
    const double cx = l.depthBar.center().x();
    p.drawText(QPointF(cx - fm.horizontalAdvance(depth) / 2, l.depthBar.top() - 3), depth);
    p.drawText(QPointF(cx - fm.horizontalAdvance(total) / 2, l.depthBar.bottom() + fm.ascent() + 2), total);
}

} // namespace

TargetingLayout targetingLayout(const GuidanceViewState& s, const QSize& size, const QFont& font)
{
    TargetingLayout l;
    const double w = size.width(), h = size.height();
    const double side = std::max(20.0, std::min(w - kBarMargin - 8, h - 8));
    l.plot = QRectF(4 + std::max(0.0, (w - kBarMargin - 8 - side) / 2), (h - side) / 2, side, side);
    l.centre = l.plot.center();
    l.radius = side / 2 - 2;
    l.depthBar = QRectF(w - kBarMargin / 2 - kBarWidth / 2 - 4, 20, kBarWidth, std::max(10.0, h - 40));
    const Guidance& g = s.guidance;
    l.showTarget = s.mode != GuidanceMode::NoTarget && g.valid;
    const double lateralMm = g.lateralOffset * 1e3;
    l.rangeMm = rangeFor(lateralMm, g.toleranceRadius * 1e3);
    l.toleranceRadius = g.toleranceRadius * 1e3 / l.rangeMm * l.radius;
    double dx = g.dirRight, dy = g.dirForward;
    if (dx == 0 && dy == 0 && g.lateralOffset > 0) { // no tilt solution: the needle frame's axes
        dx = g.offsetNeedle.x() / g.lateralOffset;
        dy = g.offsetNeedle.y() / g.lateralOffset;
    }
    const double r = std::min(1.0, lateralMm / l.rangeMm);
    l.dotOutside = lateralMm > l.rangeMm;
    l.dot = l.centre + QPointF(dx, -dy) * (r * l.radius);
    l.showArrow = l.showTarget && s.mode == GuidanceMode::Aligning && g.solved && !g.aligned;
    l.depthFraction = l.showTarget && g.axialDistance > 0 ? std::clamp(s.depth / g.axialDistance, 0.0, 1.0) : 0.0;
    QFont bold = font;
    bold.setBold(true);
    const QFontMetricsF fm(font), fmBold(bold);
    l.caption = QRectF(6, 4, fmBold.horizontalAdvance(modeWord(s)), fmBold.height());
    l.forwardLabel = QRectF(l.centre.x() + 3, l.plot.top(), fm.horizontalAdvance(QStringLiteral("fwd")), fm.height());
    if (l.forwardLabel.intersects(l.caption)) l.forwardLabel.moveTop(l.caption.bottom() + 1);
    return l;
}

void paintTargeting(QPainter& p, const GuidanceViewState& s, const QSize& size)
{
    p.save();
    p.setRenderHint(QPainter::Antialiasing);
    p.fillRect(QRect(QPoint(0, 0), size), color(targeting_colors::kBackground));
    const TargetingLayout l = targetingLayout(s, size, p.font());
    drawPlot(p, s, l);
    drawDepth(p, s, l);
    const bool good = s.mode == GuidanceMode::Aligning && s.guidance.aligned;
    p.setPen(good ? color(targeting_colors::kTargetAligned) : QColor(235, 238, 242));
    const QFont normal = p.font();
    QFont bold = normal;
    bold.setBold(true);
    p.setFont(bold);
    p.drawText(QPointF(l.caption.left(), l.caption.top() + QFontMetricsF(bold).ascent()), modeWord(s));
    p.setFont(normal);
    p.setPen(QColor(200, 204, 210));
    if (l.showTarget) {
        const QString scale = QString::fromUtf8("\u00b1%1 mm").arg(l.rangeMm, 0, 'f', 0);
        p.drawText(QPointF(6, size.height() - 4), scale + QStringLiteral(", tol. ") + deg(s.guidance.tolerance));
    }
    p.restore();
}

TargetingView::TargetingView(QWidget* parent) : QWidget(parent)
{
    setObjectName(QStringLiteral("targetingView"));
    setAccessibleName(tr("Targeting view"));
    setAttribute(Qt::WA_OpaquePaintEvent);
    setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Expanding);
}

void TargetingView::setState(const GuidanceViewState& state)
{
    const bool same = state.mode == state_.mode && state.line == state_.line && state.depth == state_.depth &&
                      state.guidance.lateralOffset == state_.guidance.lateralOffset &&
                      state.guidance.dirRight == state_.guidance.dirRight &&
                      state.guidance.dirForward == state_.guidance.dirForward;
    state_ = state;
    if (same) return;
    setAccessibleDescription(QString::fromStdString(state.line));
    update();
}

void TargetingView::paintEvent(QPaintEvent*)
{
    QPainter p(this);
    paintTargeting(p, state_, size());
}

TargetingPanel::TargetingPanel(QWidget* parent) : QWidget(parent)
{
    setObjectName(QStringLiteral("targetingPanel"));
    auto* layout = new QVBoxLayout(this);
    layout->setContentsMargins(2, 2, 2, 2);
    layout->setSpacing(2);
    view_ = new TargetingView(this);
    line_ = new QLabel(this);
    line_->setObjectName(QStringLiteral("alignmentGuidance"));
    line_->setAccessibleName(tr("Alignment guidance"));
    line_->setWordWrap(true);
    line_->setTextFormat(Qt::PlainText);
    QFont f = line_->font();
    f.setBold(true);
    line_->setFont(f);
    layout->addWidget(view_, 1);
    layout->addWidget(line_);
    liveLine_ = std::make_unique<LiveText>(line_);
}

void TargetingPanel::setState(const GuidanceViewState& state)
{
    liveLine_->set(QString::fromStdString(state.line));
    view_->setState(state);
}

} // namespace ns::ui
