#include "ui/report_writer.hpp"

#include "core/config/json_reader.hpp"
#include "core/session/session_reader.hpp"
#include "core/session/session_summary.hpp"

#include <QFileInfo>
#include <QFontMetricsF>
#include <QPageLayout>
#include <QPageSize>
#include <QPainter>
#include <QPainterPath>
#include <QPdfWriter>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ns::ui {
namespace {

constexpr double kPageW = 210, kPageH = 297;                       // mm, A4
constexpr double kLeft = 18, kRight = 18, kTop = 22, kBottom = 20; // mm
constexpr double kContentW = kPageW - kLeft - kRight;
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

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

// "Nice" tick step for a range.
double tickStep(double range, int wanted)
{
    if (!(range > 0)) return 1;
    const double raw = range / wanted;
    const double p = std::pow(10.0, std::floor(std::log10(raw)));
    const double f = raw / p;
    return p * (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10);
}

struct Range {
    double lo = std::numeric_limits<double>::infinity();
    double hi = -std::numeric_limits<double>::infinity();
    void add(double v)
    {
        if (!std::isfinite(v)) return;
        lo = std::min(lo, v);
        hi = std::max(hi, v);
    }
    bool valid() const { return lo <= hi; }
    // Padded to nice ticks; a degenerate range gets some width.
    Range padded(double minWidth) const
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
};

// The page flow: a cursor in millimetres from the top, new pages with header and footer.
class Doc {
public:
    Doc(QPdfWriter& writer, QPainter& painter, QString header) : w_(writer), p_(painter), header_(std::move(header))
    {
        scale_ = writer.resolution() / 25.4;
        decorate();
    }
    double mm(double v) const { return v * scale_; }
    QRectF rect(double x, double y, double w, double h) const { return QRectF(mm(x), mm(y), mm(w), mm(h)); }
    QPainter& painter() { return p_; }
    int pages() const { return page_; }
    double y = kTop;

    void newPage()
    {
        w_.newPage();
        ++page_;
        y = kTop;
        decorate();
    }
    void ensure(double heightMm)
    {
        if (y + heightMm > kPageH - kBottom) newPage();
    }
    void font(double pt, bool bold = false, bool mono = false)
    {
        QFont f(mono ? "DejaVu Sans Mono" : "DejaVu Sans");
        f.setStyleHint(mono ? QFont::Monospace : QFont::SansSerif);
        f.setPointSizeF(pt);
        f.setBold(bold);
        // No ligatures: text copied or extracted from the PDF ("final", "fi") stays plain letters.
        f.setStyleStrategy(QFont::PreferNoShaping);
        p_.setFont(f);
    }
    void heading(const QString& text, double pt = 13)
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
    // Word-wrapped text; returns its height (mm).
    double paragraph(const QString& text, double pt = 9, double x = kLeft, double width = kContentW)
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
    void keyValues(const std::vector<std::pair<QString, QString>>& rows, double keyWidth = 48, double pt = 9.5)
    {
        for (const auto& [k, v] : rows) {
            font(pt);
            const QRectF box =
                p_.boundingRect(rect(kLeft + keyWidth, y, kContentW - keyWidth, 1000), Qt::TextWordWrap, v);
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

private:
    void decorate()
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

    QPdfWriter& w_;
    QPainter& p_;
    QString header_;
    double scale_ = 1;
    int page_ = 1;
};

// A plot frame in millimetres: axes with nice ticks, a title, a clip for the data.
class Plot {
public:
    Plot(Doc& doc, double x, double y, double w, double h, Range xr, Range yr, QString title, QString xLabel,
         QString yLabel)
        : doc_(doc), xr_(xr), yr_(yr)
    {
        QPainter& p = doc.painter();
        area_ = doc.rect(x + 14, y + 7, w - 17, h - 17);
        doc.font(9, true);
        p.setPen(Qt::black);
        p.drawText(doc.rect(x, y, w, 6), Qt::AlignLeft | Qt::AlignVCenter, title);
        doc.font(7);
        p.setPen(QPen(QColor(0xe3, 0xe3, 0xe3), doc.mm(0.15)));
        const double xs = tickStep(xr.hi - xr.lo, 6), ys = tickStep(yr.hi - yr.lo, 5);
        for (double t = std::ceil(xr.lo / xs) * xs; t <= xr.hi + 1e-9 * xs; t += xs) {
            const double px = map(t, yr.lo).x();
            p.setPen(QPen(QColor(0xe3, 0xe3, 0xe3), doc.mm(0.15)));
            p.drawLine(QPointF(px, area_.top()), QPointF(px, area_.bottom()));
            p.setPen(Qt::black);
            p.drawText(QRectF(px - doc.mm(10), area_.bottom() + doc.mm(0.8), doc.mm(20), doc.mm(4)),
                       Qt::AlignHCenter | Qt::AlignTop, label(t, xs));
        }
        for (double t = std::ceil(yr.lo / ys) * ys; t <= yr.hi + 1e-9 * ys; t += ys) {
            const double py = map(xr.lo, t).y();
            p.setPen(QPen(QColor(0xe3, 0xe3, 0xe3), doc.mm(0.15)));
            p.drawLine(QPointF(area_.left(), py), QPointF(area_.right(), py));
            p.setPen(Qt::black);
            p.drawText(QRectF(area_.left() - doc.mm(13), py - doc.mm(2), doc.mm(12), doc.mm(4)),
                       Qt::AlignRight | Qt::AlignVCenter, label(t, ys));
        }
        p.setPen(QPen(Qt::black, doc.mm(0.25)));
        p.setBrush(Qt::NoBrush);
        p.drawRect(area_);
        p.drawText(QRectF(area_.left(), area_.bottom() + doc.mm(4.5), area_.width(), doc.mm(4)), Qt::AlignHCenter,
                   xLabel);
        p.save();
        p.translate(doc.mm(x + 1), area_.center().y());
        p.rotate(-90);
        p.drawText(QRectF(-area_.height() / 2, 0, area_.height(), doc.mm(4)), Qt::AlignHCenter | Qt::AlignTop, yLabel);
        p.restore();
    }
    QPointF map(double x, double y) const
    {
        return {area_.left() + (x - xr_.lo) / (xr_.hi - xr_.lo) * area_.width(),
                area_.bottom() - (y - yr_.lo) / (yr_.hi - yr_.lo) * area_.height()};
    }
    const QRectF& area() const { return area_; }
    void clip(bool on)
    {
        if (on) {
            doc_.painter().save();
            doc_.painter().setClipRect(area_);
        } else {
            doc_.painter().restore();
        }
    }
    void band(double x0, double x1, QColor c)
    {
        c.setAlpha(60);
        const QPointF a = map(x0, yr_.hi), b = map(x1, yr_.lo);
        doc_.painter().fillRect(QRectF(a, b), c);
    }
    void line(const std::vector<QPointF>& pts, const QPen& pen)
    {
        if (pts.size() < 2) return;
        QPainterPath path(map(pts[0].x(), pts[0].y()));
        for (std::size_t i = 1; i < pts.size(); ++i)
            path.lineTo(map(pts[i].x(), pts[i].y()));
        doc_.painter().strokePath(path, pen);
    }
    void marker(double x, double y, const QString& text, QColor c)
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

private:
    static QString label(double v, double step)
    {
        const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
        return QString::number(std::fabs(v) < 1e-12 * step ? 0.0 : v, 'f', decimals);
    }
    Doc& doc_;
    Range xr_, yr_;
    QRectF area_;
};

struct Bucket {
    double rawMin = std::numeric_limits<double>::infinity(), rawMax = -std::numeric_limits<double>::infinity();
    double filtSum = 0;
    std::size_t n = 0;
};

struct Series {
    std::vector<Bucket> force; // per time bucket
    double t0 = 0, t1 = 1;
    std::vector<QPointF> forceDepth;            // mm, N
    std::vector<std::array<double, 3>> tipLine; // along, lateral 1, lateral 2 (mm)
    std::vector<QPointF> depthTime;             // s, mm
};

Series collect(const SessionReader& reader)
{
    Series s;
    const SessionInfo& info = reader.info();
    s.t0 = info.firstSampleTime;
    s.t1 = std::max(info.lastSampleTime, s.t0 + 1e-3);
    s.force.resize(900);
    const std::uint64_t n = std::max<std::uint64_t>(info.sampleCount, 1);
    const std::uint64_t stride = std::max<std::uint64_t>(1, n / 4000);
    const SessionPlan& plan = info.plan;
    std::array<double, 3> u{0, 0, -1}, e1{1, 0, 0}, e2{0, 1, 0};
    std::array<double, 3> origin = plan.valid ? plan.entry : std::array<double, 3>{0, 0, 0};
    if (plan.valid) {
        u = {plan.target[0] - origin[0], plan.target[1] - origin[1], plan.target[2] - origin[2]};
        const double len = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
        if (len > 0)
            for (double& x : u)
                x /= len;
        // e1: the base x axis made orthogonal to the line; e2 = u x e1.
        const double d = u[0];
        e1 = {1 - d * u[0], -d * u[1], -d * u[2]};
        const double l1 = std::sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
        for (double& x : e1)
            x /= l1;
        e2 = {u[1] * e1[2] - u[2] * e1[1], u[2] * e1[0] - u[0] * e1[2], u[0] * e1[1] - u[1] * e1[0]};
    }
    std::uint64_t i = 0;
    reader.forEachBlock([&](std::span<const ControlSample> block) {
        for (const ControlSample& c : block) {
            const auto b = static_cast<std::size_t>(
                std::clamp((c.time - s.t0) / (s.t1 - s.t0) * static_cast<double>(s.force.size()), 0.0,
                           static_cast<double>(s.force.size() - 1)));
            Bucket& k = s.force[b];
            k.rawMin = std::min(k.rawMin, c.forceRaw);
            k.rawMax = std::max(k.rawMax, c.forceRaw);
            k.filtSum += c.forceFiltered;
            ++k.n;
            if (i % stride == 0) {
                s.depthTime.emplace_back(c.time, 1e3 * c.needleDepth);
                if (c.needleDepth > 1e-5) {
                    s.forceDepth.emplace_back(1e3 * c.needleDepth, c.forceFiltered);
                    const std::array<double, 3> d{c.tipPosition[0] - origin[0], c.tipPosition[1] - origin[1],
                                                  c.tipPosition[2] - origin[2]};
                    s.tipLine.push_back({1e3 * (d[0] * u[0] + d[1] * u[1] + d[2] * u[2]),
                                         1e3 * (d[0] * e1[0] + d[1] * e1[1] + d[2] * e1[2]),
                                         1e3 * (d[0] * e2[0] + d[1] * e2[1] + d[2] * e2[2])});
                }
            }
            ++i;
        }
    });
    return s;
}

void coverPage(Doc& doc, const SessionReader& reader, const SessionSummary& sum, const ReportOptions& options)
{
    const SessionInfo& info = reader.info();
    QPainter& p = doc.painter();
    doc.font(20, true);
    p.setPen(QColor(0x1f, 0x3a, 0x5f));
    p.drawText(doc.rect(kLeft, doc.y, kContentW, 12), Qt::AlignLeft | Qt::AlignVCenter, options.title);
    doc.y += 13;
    doc.font(9);
    p.setPen(QColor(0x55, 0x55, 0x55));
    p.drawText(doc.rect(kLeft, doc.y, kContentW, 5), Qt::AlignLeft,
               QFileInfo(QString::fromStdString(reader.path())).fileName());
    doc.y += 9;

    // The result, first and large.
    const bool known = info.result.valid;
    const bool reached = known && info.result.targetReached;
    const QColor c = !known ? QColor(0x88, 0x88, 0x88) : reached ? QColor(0x1e, 0x84, 0x49) : QColor(0xc0, 0x39, 0x2b);
    p.setPen(QPen(c, doc.mm(0.6)));
    p.setBrush(QColor(c.red(), c.green(), c.blue(), 25));
    p.drawRoundedRect(doc.rect(kLeft, doc.y, kContentW, 24), doc.mm(2), doc.mm(2));
    p.setBrush(Qt::NoBrush);
    doc.font(15, true);
    p.setPen(c);
    p.drawText(doc.rect(kLeft + 5, doc.y + 2, kContentW - 10, 10), Qt::AlignLeft | Qt::AlignVCenter,
               !known    ? "Result not recorded"
               : reached ? "Target reached"
                         : "Target NOT reached");
    doc.font(10);
    p.setPen(Qt::black);
    QString detail;
    const double dist = known ? info.result.tipToTargetDistance : sum.finalTipToTarget.value_or(-1);
    if (dist >= 0) detail += QString("Final tip-to-target distance: %1 mm").arg(num(1e3 * dist, 2));
    if (info.plan.valid) detail += QString("   (acceptance radius %1 mm)").arg(num(1e3 * info.plan.targetRadius, 1));
    if (sum.finalLineDeviation)
        detail += QString("\nFinal deviation from the planned line: %1 mm").arg(num(1e3 * *sum.finalLineDeviation, 2));
    detail += QString("   Final depth: %1 mm")
                  .arg(num(1e3 * (known ? info.result.finalDepth : sum.finalSample.needleDepth), 1));
    p.drawText(doc.rect(kLeft + 5, doc.y + 12, kContentW - 10, 11), Qt::AlignLeft | Qt::AlignTop, detail);
    doc.y += 30;

    std::vector<std::pair<QString, QString>> rows = {
        {"Date (UTC)", QString::fromStdString(info.startTimeUtc).replace('T', ' ')},
        {"Duration", duration(info.duration())},
        {"Rig", QString::fromStdString(info.rigName)},
        {"Software version", QString("NeedleSteer %1 (session schema %2)")
                                 .arg(QString::fromStdString(info.softwareVersion))
                                 .arg(info.schemaVersion)},
        {"Recording", QString("%1 samples at %2 Hz, %3 events, %4 faults, %5 punctures%6")
                          .arg(info.sampleCount)
                          .arg(num(info.nominalRateHz, 0))
                          .arg(info.eventCount)
                          .arg(sum.faults)
                          .arg(sum.punctures)
                          .arg(info.endState == "closed"
                                   ? QString()
                                   : QString("; file not closed (%1)").arg(QString::fromStdString(info.endState)))},
    };
    if (info.plan.valid) {
        rows.push_back({"Planned line", QString("entry (%1, %2, %3) mm to target (%4, %5, %6) mm")
                                            .arg(num(1e3 * info.plan.entry[0], 1), num(1e3 * info.plan.entry[1], 1),
                                                 num(1e3 * info.plan.entry[2], 1))
                                            .arg(num(1e3 * info.plan.target[0], 1), num(1e3 * info.plan.target[1], 1),
                                                 num(1e3 * info.plan.target[2], 1))});
    }
    rows.push_back({"Peak force",
                    QString("%1 N (filtered); deepest %2 mm").arg(num(sum.maxForce, 2), num(1e3 * sum.maxDepth, 1))});
    rows.push_back({"Operator notes",
                    info.operatorNotes.empty() ? QString("(none)") : QString::fromStdString(info.operatorNotes)});
    doc.keyValues(rows);

    // Procedure timeline: a bar of the steps and their durations.
    doc.heading("Procedure timeline");
    const double total = std::max(info.duration(), 1e-6);
    const double barY = doc.y;
    for (const StepInterval& s : sum.steps) {
        const double x0 = kLeft + kContentW * (s.start - info.firstSampleTime) / total;
        const double x1 = kLeft + kContentW * (s.end - info.firstSampleTime) / total;
        p.fillRect(doc.rect(x0, barY, std::max(x1 - x0, 0.2), 9), stepColor(s.step));
        if (x1 - x0 > 12) {
            doc.font(7, true);
            p.setPen(Qt::black);
            p.drawText(doc.rect(x0, barY, x1 - x0, 9), Qt::AlignCenter, toString(s.step));
        }
    }
    p.setPen(QPen(Qt::black, doc.mm(0.2)));
    p.drawRect(doc.rect(kLeft, barY, kContentW, 9));
    for (const SessionEvent& e : reader.events()) {
        if (e.kind != SessionEventKind::Fault && e.kind != SessionEventKind::Puncture) continue;
        const double x = kLeft + kContentW * (e.time - info.firstSampleTime) / total;
        const QColor mc = e.kind == SessionEventKind::Fault ? QColor(0xc0, 0x39, 0x2b) : QColor(0x1f, 0x3a, 0x5f);
        p.setPen(QPen(mc, doc.mm(0.5)));
        p.drawLine(QPointF(doc.mm(x), doc.mm(barY - 1.5)), QPointF(doc.mm(x), doc.mm(barY + 10.5)));
    }
    doc.y += 11;
    doc.font(7);
    p.setPen(QColor(0x55, 0x55, 0x55));
    p.drawText(doc.rect(kLeft, doc.y, kContentW, 4), Qt::AlignLeft, "0 s");
    p.drawText(doc.rect(kLeft, doc.y, kContentW, 4), Qt::AlignRight, num(total, 1) + " s");
    p.drawText(doc.rect(kLeft, doc.y, kContentW, 4), Qt::AlignHCenter, "marks: blue = puncture, red = fault");
    doc.y += 6;
    // The steps as a table.
    doc.font(8.5, true);
    p.setPen(Qt::black);
    const double cx[] = {kLeft, kLeft + 40, kLeft + 75, kLeft + 110};
    p.drawText(doc.rect(cx[0] + 5, doc.y, 35, 5), Qt::AlignLeft, "Step");
    p.drawText(doc.rect(cx[1], doc.y, 30, 5), Qt::AlignRight, "Start (s)");
    p.drawText(doc.rect(cx[2], doc.y, 30, 5), Qt::AlignRight, "Duration (s)");
    p.drawText(doc.rect(cx[3], doc.y, 30, 5), Qt::AlignRight, "Share");
    doc.y += 5.5;
    doc.font(8.5);
    for (const StepInterval& s : sum.steps) {
        doc.ensure(5);
        p.fillRect(doc.rect(cx[0], doc.y + 0.8, 3.2, 3.2), stepColor(s.step));
        p.setPen(Qt::black);
        p.drawText(doc.rect(cx[0] + 5, doc.y, 35, 5), Qt::AlignLeft, toString(s.step));
        p.drawText(doc.rect(cx[1], doc.y, 30, 5), Qt::AlignRight, num(s.start - info.firstSampleTime, 2));
        p.drawText(doc.rect(cx[2], doc.y, 30, 5), Qt::AlignRight, num(s.duration(), 2));
        p.drawText(doc.rect(cx[3], doc.y, 30, 5), Qt::AlignRight, num(100 * s.duration() / total, 1) + " %");
        doc.y += 5;
    }
}

void forcePage(Doc& doc, const SessionReader& reader, const SessionSummary& sum, const Series& s)
{
    doc.newPage();
    doc.heading("Needle force");
    const SessionInfo& info = reader.info();
    Range fr;
    for (const Bucket& b : s.force) {
        if (b.n == 0) continue;
        fr.add(b.rawMin);
        fr.add(b.rawMax);
    }
    fr.add(0);
    const Range yr = fr.padded(0.5);
    const Range xr{0, s.t1 - s.t0};
    {
        Plot plot(doc, kLeft, doc.y, kContentW, 92, xr, yr, "Force against time", "time (s)", "force (N)");
        plot.clip(true);
        for (const StepInterval& st : sum.steps)
            plot.band(st.start - s.t0, st.end - s.t0, stepColor(st.step));
        std::vector<QPointF> lo, hi, mean;
        for (std::size_t i = 0; i < s.force.size(); ++i) {
            const Bucket& b = s.force[i];
            if (b.n == 0) continue;
            const double t = (static_cast<double>(i) + 0.5) / static_cast<double>(s.force.size()) * (s.t1 - s.t0);
            lo.emplace_back(t, b.rawMin);
            hi.emplace_back(t, b.rawMax);
            mean.emplace_back(t, b.filtSum / static_cast<double>(b.n));
        }
        QPainterPath env;
        if (!lo.empty()) {
            env.moveTo(plot.map(hi[0].x(), hi[0].y()));
            for (const QPointF& q : hi)
                env.lineTo(plot.map(q.x(), q.y()));
            for (auto it = lo.rbegin(); it != lo.rend(); ++it)
                env.lineTo(plot.map(it->x(), it->y()));
            env.closeSubpath();
            doc.painter().fillPath(env, QColor(0x9a, 0xa5, 0xb1, 150));
        }
        plot.line(mean, QPen(QColor(0x1f, 0x3a, 0x5f), doc.mm(0.35)));
        for (const SessionEvent& e : reader.events()) {
            if (e.kind == SessionEventKind::Puncture) {
                plot.marker(e.time - s.t0, e.value[0], QString("puncture %1 N").arg(num(e.value[0], 2)),
                            QColor(0xc0, 0x39, 0x2b));
            }
        }
        plot.clip(false);
        doc.y += 94;
    }
    doc.paragraph("Grey: raw sensor force (minimum to maximum per plotted column); blue: filtered force (tare and "
                  "low-pass) as reflected to the handle. Background colours: procedure steps as on the timeline. "
                  "Triangles: punctures detected (peak force before the drop).",
                  7.5);
    {
        Range dx, dy;
        for (const QPointF& q : s.forceDepth) {
            dx.add(q.x());
            dy.add(q.y());
        }
        dx.add(0);
        dy.add(0);
        Plot plot(doc, kLeft, doc.y, kContentW, 92, dx.padded(1), dy.padded(0.5), "Force against needle depth",
                  "needle depth (mm)", "filtered force (N)");
        plot.clip(true);
        plot.line(s.forceDepth, QPen(QColor(0x1f, 0x3a, 0x5f), doc.mm(0.3)));
        for (const SessionEvent& e : reader.events()) {
            if (e.kind == SessionEventKind::Puncture) {
                plot.marker(1e3 * e.value[1], e.value[0],
                            QString("%1 N at %2 mm").arg(num(e.value[0], 2), num(1e3 * e.value[1], 1)),
                            QColor(0xc0, 0x39, 0x2b));
            }
        }
        plot.clip(false);
        doc.y += 94;
    }
    (void)info;
}

void trajectoryPage(Doc& doc, const SessionReader& reader, const Series& s, const ReportOptions& options)
{
    doc.newPage();
    doc.heading("Needle tip trajectory relative to the planned line");
    const SessionPlan& plan = reader.info().plan;
    if (!plan.valid) {
        doc.paragraph("No planned line was recorded with this session: positions are shown along the base z axis.", 8);
    }
    double lineLen = 0;
    if (plan.valid) {
        const double dx = plan.target[0] - plan.entry[0], dy = plan.target[1] - plan.entry[1],
                     dz = plan.target[2] - plan.entry[2];
        lineLen = 1e3 * std::sqrt(dx * dx + dy * dy + dz * dz);
    }
    Range along, lat;
    along.add(0);
    along.add(lineLen);
    lat.add(0);
    for (const auto& q : s.tipLine) {
        along.add(q[0]);
        lat.add(q[1]);
        lat.add(q[2]);
    }
    const double radius = 1e3 * plan.targetRadius;
    lat.add(radius);
    lat.add(-radius);
    const Range ar = along.padded(5), lr = lat.padded(2);
    const char* names[] = {"lateral deviation x' (mm)", "lateral deviation y' (mm)"};
    const char* titles[] = {"Projection on the plane of the line and x'", "Projection on the plane of the line and y'"};
    for (int k = 0; k < 2; ++k) {
        Plot plot(doc, kLeft, doc.y, kContentW, 62, ar, lr, titles[k], "distance along the planned line (mm)",
                  names[k]);
        plot.clip(true);
        plot.line({QPointF(0, 0), QPointF(lineLen, 0)}, QPen(QColor(0x1e, 0x84, 0x49), doc.mm(0.3), Qt::DashLine));
        if (plan.valid && radius > 0) {
            const QPointF a = plot.map(lineLen - radius, radius), b = plot.map(lineLen + radius, -radius);
            doc.painter().setPen(QPen(QColor(0x1e, 0x84, 0x49), doc.mm(0.3)));
            doc.painter().setBrush(QColor(0x1e, 0x84, 0x49, 40));
            doc.painter().drawEllipse(QRectF(a, b));
            doc.painter().setBrush(Qt::NoBrush);
        }
        std::vector<QPointF> pts;
        pts.reserve(s.tipLine.size());
        for (const auto& q : s.tipLine)
            pts.emplace_back(q[0], q[1 + k]);
        plot.line(pts, QPen(QColor(0xc0, 0x39, 0x2b), doc.mm(0.35)));
        if (!pts.empty()) plot.marker(pts.back().x(), pts.back().y(), "final tip", QColor(0xc0, 0x39, 0x2b));
        plot.clip(false);
        doc.y += 64;
    }
    doc.paragraph("Green dashed: the planned line from the entry point to the target centre; green disc: the "
                  "acceptance radius around the target; red: the measured needle tip. x' is the base x axis made "
                  "orthogonal to the line, y' completes the right-handed frame. Lateral axes are magnified.",
                  7.5);
    doc.heading("3D view of the final pose", 11);
    if (options.snapshot.isNull()) {
        if (!options.snapshotUnavailable.isEmpty()) {
            doc.paragraph("The 3D snapshot is not available: " + options.snapshotUnavailable + ".", 8.5);
        } else {
            doc.paragraph(
                "No 3D snapshot in this report: the 3D view is rendered with VTK, which needs an X display "
                "(for example Xvfb) on this system. Pass a rendered image (needlesteer report --snapshot PNG) "
                "to include it.",
                8.5);
        }
    } else {
        if (kPageH - kBottom - doc.y < 70) doc.newPage();
        const double maxW = kContentW, maxH = kPageH - kBottom - doc.y - 14;
        const double aspect = static_cast<double>(options.snapshot.height()) / std::max(1, options.snapshot.width());
        double w = maxW, h = w * aspect;
        if (h > maxH) {
            h = maxH;
            w = h / aspect;
        }
        doc.painter().drawImage(doc.rect(kLeft + (kContentW - w) / 2, doc.y, w, h), options.snapshot);
        doc.y += h + 2;
        doc.paragraph("3D snapshot: " + (options.snapshotCaption.isEmpty()
                                             ? QStringLiteral("the 3D view given with --snapshot.")
                                             : options.snapshotCaption),
                      7.5);
    }
}

void eventsAndLoopPages(Doc& doc, const SessionReader& reader, const SessionSummary& sum)
{
    doc.newPage();
    doc.heading("Events and faults");
    QPainter& p = doc.painter();
    const double cx[] = {kLeft, kLeft + 17, kLeft + 38, kLeft + 76};
    const auto header = [&] {
        doc.font(7.5, true);
        p.setPen(Qt::black);
        p.drawText(doc.rect(cx[0], doc.y, 16, 4.5), Qt::AlignRight, "time (s)");
        p.drawText(doc.rect(cx[1] + 2, doc.y, 20, 4.5), Qt::AlignLeft, "kind");
        p.drawText(doc.rect(cx[2], doc.y, 38, 4.5), Qt::AlignLeft, "transition / value");
        p.drawText(doc.rect(cx[3], doc.y, kLeft + kContentW - cx[3], 4.5), Qt::AlignLeft, "reason");
        doc.y += 5;
    };
    header();
    int row = 0;
    for (const SessionEvent& e : reader.events()) {
        if (doc.y + 4.2 > kPageH - kBottom) {
            doc.newPage();
            header();
        }
        const bool fault = e.kind == SessionEventKind::Fault;
        if (fault) {
            p.fillRect(doc.rect(kLeft, doc.y - 0.2, kContentW, 4.2), QColor(0xf9, 0xd6, 0xd2));
        } else if (row % 2 == 1) {
            p.fillRect(doc.rect(kLeft, doc.y - 0.2, kContentW, 4.2), QColor(0xf2, 0xf4, 0xf6));
        }
        doc.font(7);
        p.setPen(fault ? QColor(0xa0, 0x20, 0x10) : QColor(Qt::black));
        p.drawText(doc.rect(cx[0], doc.y, 16, 4.2), Qt::AlignRight | Qt::AlignVCenter, num(e.time, 3));
        p.drawText(doc.rect(cx[1] + 2, doc.y, 20, 4.2), Qt::AlignLeft | Qt::AlignVCenter, toString(e.kind));
        p.drawText(doc.rect(cx[2], doc.y, 38, 4.2), Qt::AlignLeft | Qt::AlignVCenter, eventTransition(e));
        const QFontMetricsF fm(p.font(), p.device());
        const QString reason =
            fm.elidedText(QString::fromUtf8(e.reason), Qt::ElideRight, doc.mm(kLeft + kContentW - cx[3]));
        p.drawText(doc.rect(cx[3], doc.y, kLeft + kContentW - cx[3], 4.2), Qt::AlignLeft | Qt::AlignVCenter, reason);
        doc.y += 4.2;
        ++row;
    }
    if (reader.events().empty()) doc.paragraph("No events were recorded.", 8.5);
    doc.y += 4;

    doc.heading("Loop statistics");
    const LoopStatistics& l = sum.loop;
    const double nominal = reader.info().nominalRateHz > 0 ? 1e6 / reader.info().nominalRateHz : 0;
    doc.keyValues(
        {
            {"Cycles recorded", QString("%1 (mean period %2 us, nominal %3 us)")
                                    .arg(l.samples)
                                    .arg(num(1e6 * l.meanPeriod, 1), num(nominal, 0))},
            {"Period error (wake-up lateness)",
             QString("p50 %1 us   p90 %2 us   p99 %3 us   p99.9 %4 us   max %5 us")
                 .arg(num(1e6 * l.periodErrorP50, 1), num(1e6 * l.periodErrorP90, 1), num(1e6 * l.periodErrorP99, 1),
                      num(1e6 * l.periodErrorP999, 1), num(1e6 * l.periodErrorMax, 1))},
            {"Compute time (read to write)",
             QString("p50 %1 us   p99 %2 us   max %3 us")
                 .arg(num(1e6 * l.computeP50, 1), num(1e6 * l.computeP99, 1), num(1e6 * l.computeMax, 1))},
            {"Late cycles", QString("%1 with a period error above half a period").arg(l.lateCycles)},
            {"Gaps in the record", QString("%1 steps above 1.5 periods between samples").arg(l.gaps)},
            {"Master FK failures", QString("%1 cycles").arg(l.fkFailures)},
        },
        62, 8.5);
}

void configPages(Doc& doc, const SessionReader& reader)
{
    doc.newPage();
    doc.heading("Configuration used");
    std::string text = reader.configJson();
    // The text as stored keeps its author's order and layout; a one-line (minified) text is re-indented.
    if (text.find('\n') == std::string::npos ||
        text.size() / std::max<std::size_t>(1, std::count(text.begin(), text.end(), '\n')) > 400) {
        try {
            text = parseJsonText(text, "configuration").dump(2);
        } catch (const std::exception&) {
            // Shown as stored when it does not parse.
        }
    }
    if (text.empty()) text = "(no configuration stored)";
    QPainter& p = doc.painter();
    const QStringList lines = QString::fromStdString(text).split('\n');
    doc.font(6.3, false, true);
    p.setPen(QColor(0x22, 0x22, 0x22));
    const QFontMetricsF fm(p.font(), p.device());
    const int perLine = std::max(20, static_cast<int>(doc.mm(kContentW) / fm.horizontalAdvance('M')));
    const auto put = [&](const QString& piece) {
        if (doc.y + 2.9 > kPageH - kBottom) {
            doc.newPage();
            doc.font(6.3, false, true);
            p.setPen(QColor(0x22, 0x22, 0x22));
        }
        p.drawText(doc.rect(kLeft, doc.y, kContentW, 2.9), Qt::AlignLeft | Qt::AlignVCenter, piece);
        doc.y += 2.9;
    };
    for (QString line : lines) {
        line.replace('\t', "    ");
        if (line.endsWith('\r')) line.chop(1);
        // Long lines wrap with a continuation mark rather than being cut.
        put(line.left(perLine));
        for (int at = perLine; at < line.size(); at += perLine - 4)
            put(QStringLiteral("  > ") + line.mid(at, perLine - 4));
    }
}

} // namespace

int writeSessionReport(const SessionReader& reader, const ReportOptions& options)
{
    const SessionSummary sum = summarizeSession(reader);
    const Series series = collect(reader);
    QPdfWriter writer(options.pdfPath);
    writer.setPageSize(QPageSize(QPageSize::A4));
    writer.setPageMargins(QMarginsF(0, 0, 0, 0), QPageLayout::Millimeter);
    writer.setResolution(600);
    writer.setTitle(options.title);
    writer.setCreator(QString("NeedleSteer %1").arg(NEEDLESTEER_VERSION));
    QPainter painter;
    if (!painter.begin(&writer)) throw std::runtime_error(options.pdfPath.toStdString() + ": cannot write the PDF");
    painter.setRenderHint(QPainter::Antialiasing);
    Doc doc(
        writer, painter,
        QString("NeedleSteer session report  -  %1").arg(QFileInfo(QString::fromStdString(reader.path())).fileName()));
    coverPage(doc, reader, sum, options);
    forcePage(doc, reader, sum, series);
    trajectoryPage(doc, reader, series, options);
    eventsAndLoopPages(doc, reader, sum);
    configPages(doc, reader);
    const int pages = doc.pages();
    if (!painter.end()) throw std::runtime_error(options.pdfPath.toStdString() + ": writing the PDF failed");
    return pages;
}

} // namespace ns::ui
