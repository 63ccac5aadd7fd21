#include "ui/report/writer.hpp"

#include "core/session/session_reader.hpp"
#include "core/session/session_summary.hpp"
#include "ui/report/data.hpp"
#include "ui/report/layout.hpp"
#include "ui/report/pages.hpp"

#include <QFileInfo>
#include <QPageLayout>
#include <QPageSize>
#include <QPainter>
#include <QPdfWriter>

namespace ns::ui {

ReportSnapshot snapshotForPass(const ReportOptions& options, std::size_t index, std::size_t passCount)
{
    if (index < options.passSnapshots.size()) return options.passSnapshots[index];
    if (index + 1 == passCount) return {options.snapshot, options.snapshotCaption, options.snapshotUnavailable};
    return {QImage(), QString(), options.snapshotUnavailable};
}

Result<int> writeSessionReport(const SessionReader& reader, const ReportOptions& options)
{
    using namespace report;
    const Result<SessionSummary> summary = summarizeSession(reader);
    if (!summary) return summary.error();
    const SessionSummary& sum = *summary;
    const std::vector<InsertionPass>& passes = sum.passes;
    const Result<Series> collected = collect(reader, passes);
    if (!collected) return collected.error();
    const Series& series = *collected;
    QPdfWriter writer(options.pdfPath);
    writer.setPageSize(QPageSize(QPageSize::A4));
    writer.setPageMargins(QMarginsF(0, 0, 0, 0), QPageLayout::Millimeter);
    writer.setResolution(600);
    writer.setTitle(options.title);
    writer.setCreator(QString("NeedleSteer %1").arg(NEEDLESTEER_VERSION));
    QPainter painter;
    if (!painter.begin(&writer)) return Error{options.pdfPath.toStdString(), "cannot write the PDF"};
    painter.setRenderHint(QPainter::Antialiasing);
    Doc doc(
        writer, painter,
        QString("NeedleSteer session report  -  %1").arg(QFileInfo(QString::fromStdString(reader.path())).fileName()));
    coverPage(doc, reader, sum, passes, options);
    timeline(doc, reader, sum);
    forcePage(doc, reader, sum, series);
    for (std::size_t i = 0; i < passes.size(); ++i) {
        passSection(doc, passes[i], static_cast<int>(passes.size()), series.passes[i],
                    snapshotForPass(options, i, passes.size()));
    }
    eventsAndLoopPages(doc, reader, sum);
    navigationLinkSection(doc, reader);
    imagePlanSection(doc, reader);
    configPages(doc, reader);
    const int pages = doc.pages();
    if (!painter.end()) return Error{options.pdfPath.toStdString(), "writing the PDF failed"};
    return pages;
}

} // namespace ns::ui
