// The report's first pages (see ui/report/writer.hpp): the cover with one verdict line per pass and
// the loop-timing warnings, the procedure timeline, force against time and depth.
#include "core/session/session_reader.hpp"
#include "ui/report/pages.hpp"

#include <QFileInfo>
#include <algorithm>

namespace ns::ui::report {

namespace {

// One line per pass: its verdict in its colour, then the figures the verdict follows from.
void passVerdictLines(Doc& doc, const std::vector<InsertionPass>& passes)
{
    for (const InsertionPass& pass : passes) {
        doc.ensure(19);
        const QString title = passes.size() > 1 ? QString("Pass %1: %2").arg(pass.number).arg(toString(pass.verdict))
                                                : QString(toString(pass.verdict));
        verdictBox(doc, pass, title, verdictFigures(pass), {17, 0.5, 1.5, 12, 8, 4, 1, 7, 7.5, 9, 19});
    }
}

void loopWarningSummary(Doc& doc, const SessionSummary& sum)
{
    if (sum.loopWarnings.empty()) return;
    QString text = "Warning: loop timing outside its limits (see Loop statistics):";
    for (const LoopWarning& w : sum.loopWarnings)
        text += QString::fromStdString("\n- " + w.what);
    doc.font(8.5);
    const QRectF box =
        doc.painter().boundingRect(doc.rect(kLeft + 4, doc.y, kContentW - 8, 1000), Qt::TextWordWrap, text);
    const double h = box.height() / doc.mm(1) + 4;
    doc.ensure(h + 2);
    doc.painter().fillRect(doc.rect(kLeft, doc.y, kContentW, h), QColor(0xfd, 0xeb, 0xc8));
    doc.painter().setPen(QColor(0x8a, 0x4b, 0x00));
    doc.painter().drawText(doc.rect(kLeft + 4, doc.y + 2, kContentW - 8, h), Qt::TextWordWrap, text);
    doc.painter().setPen(Qt::black);
    doc.y += h + 3;
}

std::vector<std::pair<QString, QString>> sessionRows(const SessionReader& reader, const SessionSummary& sum)
{
    const SessionInfo& info = reader.info();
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
        {"Insertion passes", sum.passes.size() == 1 && !sum.passes[0].plan.valid
                                 ? QString("no plan recorded")
                                 : QString("%1 (one per target set)").arg(sum.passes.size())},
        {"Peak force", QString("%1 N (filtered); deepest %2 mm").arg(num(sum.maxForce, 2), num(1e3 * sum.maxDepth, 1))},
        {"End of the session", QString("needle depth %1 mm at t = %2 s")
                                   .arg(num(1e3 * sum.finalSample.needleDepth, 1), num(sum.finalSample.time, 2))},
        {"Operator notes", info.operatorNotes.empty() ? QString("(none)") : QString::fromStdString(info.operatorNotes)},
    };
    return rows;
}

// Where each insertion pass's plan was set: a dashed line and "pass N".
void passStarts(Doc& doc, Plot& plot, const SessionSummary& sum, double t0, const Range& yr)
{
    if (sum.passes.size() < 2) return;
    for (const InsertionPass& pass : sum.passes) {
        const QPointF top = plot.map(pass.start - t0, yr.hi), bottom = plot.map(pass.start - t0, yr.lo);
        doc.painter().setPen(QPen(QColor(0x1e, 0x84, 0x49), doc.mm(0.25), Qt::DashLine));
        doc.painter().drawLine(top, bottom);
        doc.font(6.5);
        doc.painter().drawText(QRectF(top.x() + doc.mm(0.8), top.y() + doc.mm(0.5), doc.mm(20), doc.mm(3.5)),
                               Qt::AlignLeft, QString("pass %1").arg(pass.number));
    }
}

// Force against time: raw envelope, filtered mean, step bands, plan starts, punctures.
void forceTimePlot(Doc& doc, const SessionReader& reader, const SessionSummary& sum, const Series& s)
{
    Range fr;
    for (const Bucket& b : s.force) {
        if (b.n == 0) continue;
        fr.add(b.rawMin);
        fr.add(b.rawMax);
    }
    fr.add(0);
    const Range yr = fr.padded(0.5);
    const Range xr{0, s.t1 - s.t0};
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
    passStarts(doc, plot, sum, s.t0, yr);
    for (const SessionEvent& e : reader.events()) {
        if (e.kind == SessionEventKind::Puncture) {
            plot.marker(e.time - s.t0, e.value[0], QString("puncture %1 N").arg(num(e.value[0], 2)),
                        QColor(0xc0, 0x39, 0x2b));
        }
    }
    plot.clip(false);
    doc.y += 94;
}

// Filtered force against needle depth, with the punctures.
void forceDepthPlot(Doc& doc, const SessionReader& reader, const Series& s)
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

} // namespace

void coverPage(Doc& doc, const SessionReader& reader, const SessionSummary& sum,
               const std::vector<InsertionPass>& passes, const ReportOptions& options)
{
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
    passVerdictLines(doc, passes);
    loopWarningSummary(doc, sum);
    doc.keyValues(sessionRows(reader, sum));
}

void timeline(Doc& doc, const SessionReader& reader, const SessionSummary& sum)
{
    const SessionInfo& info = reader.info();
    QPainter& p = doc.painter();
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
    forceTimePlot(doc, reader, sum, s);
    doc.paragraph("Grey: raw sensor force (minimum to maximum per plotted column); blue: filtered force (tare and "
                  "low-pass) as reflected to the handle. Background colours: procedure steps as on the timeline. "
                  "Triangles: punctures detected (peak force before the drop). Green dashed: a new plan set (the "
                  "start of an insertion pass).",
                  7.5);
    forceDepthPlot(doc, reader, s);
}

} // namespace ns::ui::report
