#include "ui/report/layout.hpp"

#include <algorithm>
#include <cmath>

namespace ns::ui::report {

QColor stepColor(ProcedureStep s)
{
    switch (s) {
    case ProcedureStep::SetTargetAndEntry: return QColor(0xb0, 0xb7, 0xc3);
    case ProcedureStep::Align: return QColor(0x7f, 0xb3, 0xd5);
    case ProcedureStep::Insert: return QColor(0xf5, 0xb0, 0x41);
    case ProcedureStep::Check: return QColor(0xc3, 0x9b, 0xd3);
    case ProcedureStep::Steer: return QColor(0x82, 0xc9, 0x8f);
    case ProcedureStep::Retract: return QColor(0xe5, 0x98, 0x66);
    case ProcedureStep::Done: return QColor(0x5d, 0x6d, 0x7e);
    case ProcedureStep::Count: break;
    }
    return Qt::gray;
}

QString num(double v, int decimals)
{
    return QString::number(v, 'f', decimals);
}

QString duration(double s)
{
    if (s < 60) return num(s, 1) + " s";
    const int m = static_cast<int>(s / 60);
    return QString("%1 min %2 s (%3 s)").arg(m).arg(num(s - 60 * m, 1)).arg(num(s, 1));
}

QString eventTransition(const SessionEvent& e)
{
    if (e.kind == SessionEventKind::StateTransition) {
        return QString("%1 -> %2")
            .arg(toString(static_cast<SafetyState>(e.from)), toString(static_cast<SafetyState>(e.to)));
    }
    if (e.kind == SessionEventKind::ProcedureStep) {
        return QString("%1 -> %2")
            .arg(toString(static_cast<ProcedureStep>(e.from)), toString(static_cast<ProcedureStep>(e.to)));
    }
    if (e.kind == SessionEventKind::Puncture)
        return QString("%1 N, %2 mm").arg(num(e.value[0], 2), num(1e3 * e.value[1], 1));
    return QString();
}

double tickStep(double range, int wanted)
{
    if (!(range > 0)) return 1;
    const double raw = range / wanted;
    const double p = std::pow(10.0, std::floor(std::log10(raw)));
    const double f = raw / p;
    return p * (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10);
}

void Range::add(double v)
{
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
}

Range Range::padded(double minWidth) const
{
    Range r = *this;
    if (!r.valid()) r = {0, 1};
    if (r.hi - r.lo < minWidth) {
        const double c = 0.5 * (r.lo + r.hi);
        r.lo = c - 0.5 * minWidth;
        r.hi = c + 0.5 * minWidth;
    }
    const double pad = 0.05 * (r.hi - r.lo);
    const double step = tickStep(r.hi - r.lo + 2 * pad, 5);
    // A range that starts (or ends) at zero stays there: times and depths do not go negative.
    r.lo = r.lo == 0 ? 0.0 : std::floor((r.lo - pad) / step) * step;
    r.hi = r.hi == 0 ? 0.0 : std::ceil((r.hi + pad) / step) * step;
    return r;
}

Doc::Doc(QPdfWriter& writer, QPainter& painter, QString header)
    : w_(writer), p_(painter), header_(std::move(header)), scale_(writer.resolution() / 25.4)
{
    decorate();
}

void Doc::newPage()
{
    w_.newPage();
    ++page_;
    y = kTop;
    decorate();
}

void Doc::ensure(double heightMm)
{
    if (y + heightMm > kPageH - kBottom) newPage();
}

void Doc::font(double pt, bool bold, bool mono)
{
    QFont f(mono ? "DejaVu Sans Mono" : "DejaVu Sans");
    f.setStyleHint(mono ? QFont::Monospace : QFont::SansSerif);
    f.setPointSizeF(pt);
    f.setBold(bold);
    // No ligatures: text copied or extracted from the PDF ("final", "fi") stays plain letters.
    f.setStyleStrategy(QFont::PreferNoShaping);
    p_.setFont(f);
}

void Doc::heading(const QString& text, double pt)
{
    ensure(14);
    y += 2;
    font(pt, true);
    p_.setPen(QColor(0x1f, 0x3a, 0x5f));
    p_.drawText(rect(kLeft, y, kContentW, 8), Qt::AlignLeft | Qt::AlignVCenter, text);
    y += 8;
    p_.setPen(QPen(QColor(0x1f, 0x3a, 0x5f), mm(0.3)));
    p_.drawLine(QPointF(mm(kLeft), mm(y)), QPointF(mm(kLeft + kContentW), mm(y)));
    y += 3;
    p_.setPen(Qt::black);
}

double Doc::paragraph(const QString& text, double pt, double x, double width)
{
    font(pt);
    const QRectF box = p_.boundingRect(rect(x, y, width, 1000), Qt::TextWordWrap, text);
    const double h = box.height() / scale_;
    ensure(h);
    p_.setPen(Qt::black);
    p_.drawText(rect(x, y, width, h + 1), Qt::TextWordWrap, text);
    y += h + 1.5;
    return h;
}

void Doc::keyValues(const std::vector<std::pair<QString, QString>>& rows, double keyWidth, double pt)
{
    for (const auto& [k, v] : rows) {
        font(pt);
        const QRectF box = p_.boundingRect(rect(kLeft + keyWidth, y, kContentW - keyWidth, 1000), Qt::TextWordWrap, v);
        const double h = std::max(5.5, box.height() / scale_ + 1.2);
        ensure(h);
        font(pt, true);
        p_.setPen(QColor(0x44, 0x44, 0x44));
        p_.drawText(rect(kLeft, y, keyWidth, h), Qt::AlignLeft | Qt::AlignTop, k);
        font(pt);
        p_.setPen(Qt::black);
        p_.drawText(rect(kLeft + keyWidth, y, kContentW - keyWidth, h), Qt::TextWordWrap | Qt::AlignTop, v);
        y += h;
    }
    y += 2;
}

void Doc::decorate()
{
    font(7.5);
    p_.setPen(QColor(0x66, 0x66, 0x66));
    p_.drawText(rect(kLeft, 9, kContentW, 5), Qt::AlignLeft | Qt::AlignVCenter, header_);
    p_.drawText(rect(kLeft, kPageH - 13, kContentW, 5), Qt::AlignRight | Qt::AlignVCenter,
                QString("page %1").arg(page_));
    p_.setPen(QPen(QColor(0xcc, 0xcc, 0xcc), mm(0.2)));
    p_.drawLine(QPointF(mm(kLeft), mm(15)), QPointF(mm(kLeft + kContentW), mm(15)));
    p_.setPen(Qt::black);
}

Plot::Plot(Doc& doc, double x, double y, double w, double h, Range xr, Range yr, QString title, QString xLabel,
           QString yLabel)
    : doc_(doc), xr_(xr), yr_(yr)
{
    QPainter& p = doc.painter();
    area_ = doc.rect(x + 14, y + 7, w - 17, h - 17);
    doc.font(9, true);
    p.setPen(Qt::black);
    p.drawText(doc.rect(x, y, w, 6), Qt::AlignLeft | Qt::AlignVCenter, title);
    ticks();
    p.setPen(QPen(Qt::black, doc.mm(0.25)));
    p.setBrush(Qt::NoBrush);
    p.drawRect(area_);
    p.drawText(QRectF(area_.left(), area_.bottom() + doc.mm(4.5), area_.width(), doc.mm(4)), Qt::AlignHCenter, xLabel);
    p.save();
    p.translate(doc.mm(x + 1), area_.center().y());
    p.rotate(-90);
    p.drawText(QRectF(-area_.height() / 2, 0, area_.height(), doc.mm(4)), Qt::AlignHCenter | Qt::AlignTop, yLabel);
    p.restore();
}

// Grid lines and tick labels on both axes.
void Plot::ticks()
{
    QPainter& p = doc_.painter();
    doc_.font(7);
    const QPen grid(QColor(0xe3, 0xe3, 0xe3), doc_.mm(0.15));
    const double xs = tickStep(xr_.hi - xr_.lo, 6), ys = tickStep(yr_.hi - yr_.lo, 5);
    for (double t = std::ceil(xr_.lo / xs) * xs; t <= xr_.hi + 1e-9 * xs; t += xs) {
        const double px = map(t, yr_.lo).x();
        p.setPen(grid);
        p.drawLine(QPointF(px, area_.top()), QPointF(px, area_.bottom()));
        p.setPen(Qt::black);
        p.drawText(QRectF(px - doc_.mm(10), area_.bottom() + doc_.mm(0.8), doc_.mm(20), doc_.mm(4)),
                   Qt::AlignHCenter | Qt::AlignTop, label(t, xs));
    }
    for (double t = std::ceil(yr_.lo / ys) * ys; t <= yr_.hi + 1e-9 * ys; t += ys) {
        const double py = map(xr_.lo, t).y();
        p.setPen(grid);
        p.drawLine(QPointF(area_.left(), py), QPointF(area_.right(), py));
        p.setPen(Qt::black);
        p.drawText(QRectF(area_.left() - doc_.mm(13), py - doc_.mm(2), doc_.mm(12), doc_.mm(4)),
                   Qt::AlignRight | Qt::AlignVCenter, label(t, ys));
    }
}

QPointF Plot::map(double x, double y) const
{
    return {area_.left() + (x - xr_.lo) / (xr_.hi - xr_.lo) * area_.width(),
            area_.bottom() - (y - yr_.lo) / (yr_.hi - yr_.lo) * area_.height()};
}

void Plot::clip(bool on)
{
    if (on) {
        doc_.painter().save();
        doc_.painter().setClipRect(area_);
    } else {
        doc_.painter().restore();
    }
}

void Plot::band(double x0, double x1, QColor c)
{
    c.setAlpha(60);
    const QPointF a = map(x0, yr_.hi), b = map(x1, yr_.lo);
    doc_.painter().fillRect(QRectF(a, b), c);
}

void Plot::line(const std::vector<QPointF>& pts, const QPen& pen)
{
    if (pts.size() < 2) return;
    QPainterPath path(map(pts[0].x(), pts[0].y()));
    for (std::size_t i = 1; i < pts.size(); ++i)
        path.lineTo(map(pts[i].x(), pts[i].y()));
    doc_.painter().strokePath(path, pen);
}

void Plot::marker(double x, double y, const QString& text, QColor c)
{
    QPainter& p = doc_.painter();
    const QPointF q = map(x, y);
    const double r = doc_.mm(1.2);
    QPainterPath tri;
    tri.moveTo(q.x(), q.y() - r);
    tri.lineTo(q.x() - r, q.y() - 2.6 * r);
    tri.lineTo(q.x() + r, q.y() - 2.6 * r);
    tri.closeSubpath();
    p.fillPath(tri, c);
    doc_.font(6.5);
    p.setPen(c.darker(140));
    p.drawText(QRectF(q.x() + doc_.mm(1.5), q.y() - doc_.mm(6.5), doc_.mm(40), doc_.mm(3.5)), Qt::AlignLeft, text);
}

QString Plot::label(double v, double step)
{
    const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
    return QString::number(std::fabs(v) < 1e-12 * step ? 0.0 : v, 'f', decimals);
}

} // namespace ns::ui::report
