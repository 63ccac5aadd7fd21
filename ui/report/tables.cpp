// The report's tables: events and faults, loop statistics and their warnings, the configuration.
#include "core/config/json_reader.hpp"
#include "core/session/session_reader.hpp"
#include "ui/report/config_table.hpp"
#include "ui/report/pages.hpp"

#include <QFontMetricsF>
#include <algorithm>
#include <string_view>

namespace ns::ui::report {

namespace {

void loopWarningBlock(Doc& doc, const SessionSummary& sum)
{
    const LoopLimits lim = LoopLimits::forNominalPeriod(sum.nominalPeriod);
    if (sum.loopWarnings.empty()) {
        doc.paragraph(
            QString("Loop timing within its limits (worst period error %1 ms, no gaps, late cycles at most "
                    "%2 %, compute time at most %3 ms).")
                .arg(num(1e3 * lim.maxPeriodError, 1), num(100 * lim.maxLateFraction, 2), num(1e3 * lim.maxCompute, 2)),
            8.5);
        return;
    }
    doc.heading("Warning: loop timing outside its limits", 11);
    for (const LoopWarning& w : sum.loopWarnings)
        doc.paragraph(QString::fromStdString("- " + w.what + ": " + w.meaning + "."), 8.5);
    doc.paragraph("The figures above are those of the recorded samples; the control loop's own supervisor decides "
                  "on faults during the run.",
                  7.5);
}

} // namespace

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
    loopWarningBlock(doc, sum);
}

void navigationLinkSection(Doc& doc, const SessionReader& reader)
{
    // The notes app/console's SessionRecording::recordNavigation wrote: each plan received over
    // OpenIGTLink (held, or refused with the reason) and the clinician's decision on it.
    std::vector<const SessionEvent*> notes;
    for (const SessionEvent& e : reader.events())
        if (e.kind == SessionEventKind::Note && std::string_view(e.reason).starts_with("navigation link "))
            notes.push_back(&e);
    if (notes.empty()) return;
    doc.y += 4;
    doc.heading("Navigation link");
    doc.paragraph("Plans received over OpenIGTLink and what the clinician did with them (a plan is applied only by "
                  "the clinician, in step Set the target; nothing received moves the robot).",
                  8);
    for (const SessionEvent* e : notes)
        doc.paragraph(QString("%1 s   %2").arg(num(e->time, 3), QString::fromUtf8(e->reason + 16)), 8);
}

void imagePlanSection(Doc& doc, const SessionReader& reader)
{
    // The console's records (app/window/image_guidance through SessionRecording): JSON notes.
    const ImageGuidanceRecord record = imageGuidanceOf(reader.events());
    const std::vector<std::pair<QString, QString>> rows = imagePlanRows(record);
    if (rows.empty()) return;
    doc.y += 4;
    doc.heading("Image plan");
    doc.paragraph(record.plan ? QString("The plan made on the image at %1 s (%2 made in all) and the registration "
                                        "it used, image to robot.")
                                    .arg(num(record.planTime, 3))
                                    .arg(record.plans)
                              : QStringLiteral("The image was registered; no plan was made on it."),
                  8);
    doc.keyValues(rows, 48, 8.5);
}

void configPages(Doc& doc, const SessionReader& reader)
{
    doc.newPage();
    doc.heading("Configuration used");
    if (!reader.configProblem().empty()) {
        // Stored, but the reader refused it (issue 16): say so, and why, instead of "none stored".
        doc.paragraph(
            QString::fromStdString("The session stores a configuration, but it was refused and is not shown: " +
                                   reader.configProblem()),
            8.5);
        return;
    }
    const std::vector<ConfigRow> rows = configRows(reader.configJson());
    if (rows.empty()) {
        doc.paragraph(reader.configJson().empty() ? QStringLiteral("(no configuration stored)")
                                                  : QStringLiteral("(the stored configuration is not a JSON object)"),
                      8.5);
        return;
    }
    doc.paragraph("The configuration the session was recorded with, by section (key, value and unit; the "
                  "engineer PIN's section is never recorded).",
                  8);
    std::string section;
    std::vector<std::pair<QString, QString>> block;
    const auto flush = [&] {
        if (block.empty()) return;
        doc.ensure(12);
        doc.heading(QString::fromStdString(section), 10);
        doc.keyValues(block, 70, 7.5);
        block.clear();
    };
    for (const ConfigRow& r : rows) {
        if (r.section != section) {
            flush();
            section = r.section;
        }
        block.emplace_back(QString::fromStdString(r.key),
                           QString::fromStdString(r.unit.empty() ? r.value : r.value + " " + r.unit));
    }
    flush();
}

} // namespace ns::ui::report
