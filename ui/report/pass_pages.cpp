// The report's section for one insertion pass (see ui/report/writer.hpp).
#include "core/session/session_reader.hpp"
#include "ui/report/pages.hpp"

#include <algorithm>

namespace ns::ui::report {

namespace {

QString mm3(const std::array<double, 3>& v)
{
    return QString("(%1, %2, %3) mm").arg(num(1e3 * v[0], 1), num(1e3 * v[1], 1), num(1e3 * v[2], 1));
}

QString tipLine(const TipAtSample& t)
{
    return QString("%1 mm from the target, %2 mm from the planned line; depth %3 mm at t = %4 s; tip at %5")
        .arg(num(1e3 * t.toTarget, 2), num(1e3 * t.lineDeviation, 2), num(1e3 * t.sample.needleDepth, 1),
             num(t.sample.time, 2), mm3(t.sample.tipPosition));
}

// What the verdict means, in a sentence that uses the same figures.
QString verdictExplanation(const InsertionPass& p)
{
    const QString r = num(1e3 * p.plan.targetRadius, 1);
    switch (p.verdict) {
    case PassVerdict::NotInserted: return "The needle did not enter the tissue under this plan.";
    case PassVerdict::Reached:
        return QString("At the deepest point the tip was %1 mm from the target centre, within the %2 mm acceptance "
                       "radius.")
            .arg(num(1e3 * p.deepest.toTarget, 2), r);
    case PassVerdict::ReachedThenPassed:
        return QString("The tip came within the %1 mm acceptance radius (closest %2 mm at t = %3 s) but went on: at "
                       "the deepest point it was %4 mm from the target centre, outside the radius.")
            .arg(r, num(1e3 * p.closest.toTarget, 2), num(p.closest.sample.time, 2), num(1e3 * p.deepest.toTarget, 2));
    case PassVerdict::NotReached:
        return QString("The tip never came within the %1 mm acceptance radius: closest %2 mm at t = %3 s.")
            .arg(r, num(1e3 * p.closest.toTarget, 2), num(p.closest.sample.time, 2));
    }
    return {};
}

std::vector<std::pair<QString, QString>> passRows(const InsertionPass& p)
{
    std::vector<std::pair<QString, QString>> rows;
    rows.push_back(
        {"Plan set",
         QString("t = %1 s; pass until t = %2 s (%3 samples)").arg(num(p.start, 2), num(p.end, 2)).arg(p.samples)});
    if (p.plan.valid) {
        rows.push_back({"Planned line", QString("entry %1 to target %2%3")
                                            .arg(mm3(p.plan.entry), mm3(p.plan.target))
                                            .arg(p.planRounded ? "; target as logged, to 0.1 mm" : "")});
        rows.push_back({"Acceptance radius", num(1e3 * p.plan.targetRadius, 1) + " mm"});
    }
    if (p.inserted) {
        rows.push_back({"Tip at the deepest point", tipLine(p.deepest)});
        rows.push_back({"Tip closest to the target", tipLine(p.closest)});
    }
    rows.push_back(
        {"Procedure", p.procedureReachedAt
                          ? QString("announced the target reached at t = %1 s").arg(num(*p.procedureReachedAt, 2))
                          : QString("did not announce the target reached")});
    return rows;
}

void trajectoryPlots(Doc& doc, const InsertionPass& pass, const PassTrajectory& s)
{
    const SessionPlan& plan = pass.plan;
    const double lineLen = plan.valid ? s.frame.project(plan.target)[0] : 0;
    Range along, lat;
    along.add(0);
    along.add(lineLen);
    lat.add(0);
    for (const auto& q : s.tip) {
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
    const auto deepest = s.frame.project(pass.deepest.sample.tipPosition);
    for (int k = 0; k < 2; ++k) {
        doc.ensure(62);
        Plot plot(doc, kLeft, doc.y, kContentW, 58, ar, lr, titles[k], "distance along the planned line (mm)",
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
        pts.reserve(s.tip.size());
        for (const auto& q : s.tip)
            pts.emplace_back(q[0], q[1 + k]);
        plot.line(pts, QPen(QColor(0xc0, 0x39, 0x2b), doc.mm(0.35)));
        if (pass.inserted) plot.marker(deepest[0], deepest[1 + k], "deepest point", QColor(0xc0, 0x39, 0x2b));
        plot.clip(false);
        doc.y += 60;
    }
    doc.paragraph("Green dashed: this pass's planned line from the entry point to the target centre; green disc: the "
                  "acceptance radius around the target; red: the measured needle tip during the pass. x' is the base "
                  "x axis made orthogonal to the line, y' completes the right-handed frame. Lateral axes are "
                  "magnified.",
                  7.5);
}

void snapshotBlock(Doc& doc, const InsertionPass& pass, const ReportSnapshot& shot)
{
    doc.heading(QString("3D view at the deepest point of pass %1").arg(pass.number), 11);
    if (shot.image.isNull()) {
        if (!shot.unavailable.isEmpty()) {
            doc.paragraph("The 3D snapshot is not available: " + shot.unavailable + ".", 8.5);
        } else {
            doc.paragraph("No 3D snapshot in this report: the 3D view is rendered with VTK, which needs an X display "
                          "(for example Xvfb) on this system. Pass a rendered image (needlesteer report --snapshot "
                          "PNG) to include it.",
                          8.5);
        }
        return;
    }
    if (kPageH - kBottom - doc.y < 70) doc.newPage();
    const double maxH = kPageH - kBottom - doc.y - 14;
    const double aspect = static_cast<double>(shot.image.height()) / std::max(1, shot.image.width());
    double w = kContentW, h = w * aspect;
    if (h > maxH) {
        h = maxH;
        w = h / aspect;
    }
    doc.painter().drawImage(doc.rect(kLeft + (kContentW - w) / 2, doc.y, w, h), shot.image);
    doc.y += h + 2;
    doc.paragraph("3D snapshot: " +
                      (shot.caption.isEmpty() ? QStringLiteral("the 3D view given with --snapshot.") : shot.caption),
                  7.5);
}

} // namespace

QColor verdictColor(PassVerdict v)
{
    switch (v) {
    case PassVerdict::Reached: return QColor(0x1e, 0x84, 0x49);
    case PassVerdict::ReachedThenPassed: return QColor(0xb9, 0x77, 0x0e);
    case PassVerdict::NotReached: return QColor(0xc0, 0x39, 0x2b);
    case PassVerdict::NotInserted: break;
    }
    return QColor(0x88, 0x88, 0x88);
}

void verdictBox(Doc& doc, const InsertionPass& p, const QString& title, const QString& body, const VerdictBoxStyle& st)
{
    QPainter& painter = doc.painter();
    const QColor c = p.plan.valid ? verdictColor(p.verdict) : QColor(0x88, 0x88, 0x88);
    painter.setPen(QPen(c, doc.mm(st.pen)));
    painter.setBrush(QColor(c.red(), c.green(), c.blue(), 25));
    painter.drawRoundedRect(doc.rect(kLeft, doc.y, kContentW, st.height), doc.mm(st.corner), doc.mm(st.corner));
    painter.setBrush(Qt::NoBrush);
    doc.font(st.titlePt, true);
    painter.setPen(c);
    const double w = kContentW - 2 * st.inset;
    painter.drawText(doc.rect(kLeft + st.inset, doc.y + st.titleY, w, st.titleH), Qt::AlignLeft | Qt::AlignVCenter,
                     p.plan.valid ? title : QString("No plan recorded: no verdict"));
    doc.font(st.bodyPt);
    painter.setPen(Qt::black);
    // Wrapped: the text never runs out of the box.
    painter.drawText(doc.rect(kLeft + st.inset, doc.y + st.bodyY, w, st.bodyH),
                     Qt::AlignLeft | Qt::AlignTop | Qt::TextWordWrap, body);
    doc.y += st.advance;
}

QString verdictFigures(const InsertionPass& p)
{
    if (!p.plan.valid) return QStringLiteral("no plan recorded");
    const QString r = QString("acceptance radius %1 mm").arg(num(1e3 * p.plan.targetRadius, 1));
    if (!p.inserted) return QString("no insertion under this plan; %1").arg(r);
    return QString("tip %1 mm from the target at the deepest point (%2 mm, t = %3 s), closest %4 mm; %5")
        .arg(num(1e3 * p.deepest.toTarget, 2), num(1e3 * p.deepest.sample.needleDepth, 1),
             num(p.deepest.sample.time, 2), num(1e3 * p.closest.toTarget, 2), r);
}

void passSection(Doc& doc, const InsertionPass& pass, int passCount, const PassTrajectory& trajectory,
                 const ReportSnapshot& snapshot)
{
    doc.newPage();
    doc.heading(
        pass.plan.valid
            ? QString("Insertion pass %1 of %2: target %3").arg(pass.number).arg(passCount).arg(mm3(pass.plan.target))
            : QString("Needle tip trajectory (no plan recorded)"));
    verdictBox(doc, pass, toString(pass.verdict),
               pass.plan.valid ? verdictExplanation(pass) : QString("Positions are shown along the base z axis."),
               {22, 0.6, 2, 14, 9, 5, 2, 9, 11, 10, 26});
    doc.keyValues(passRows(pass), 48, 8.5);
    trajectoryPlots(doc, pass, trajectory);
    snapshotBlock(doc, pass, snapshot);
}

} // namespace ns::ui::report
