#pragma once
// The PDF report of a recorded session (A4, vector): cover with one verdict per insertion pass
// (core/session/session_summary: each plan the operator set and the insertion under it) and the
// loop-timing warnings, procedure timeline, force against time and depth with punctures, then one
// section per pass (the verdict and the figures it follows from: the tip at the deepest point and
// at the closest approach to the target, the trajectory against that pass's planned line in two
// projections, the 3D view at the deepest point), events and faults, loop statistics with their
// limits, and the configuration used. Needs a QGuiApplication (the offscreen platform is enough).
// Target needlesteer_report (Qt Gui only: no widgets, no VTK). Units: layout (page flow, plot
// frames), data (the session reduced to what is plotted), pages: cover_pages.cpp (cover, timeline,
// force), pass_pages.cpp (one section per pass), tables.cpp (events, loop, configuration).
// The 3D view is not drawn here: it is passed in as an image (ui/report_snapshot renders it with
// VTK in the widget library); without one the pass says why.
#include "core/text/result.hpp"

#include <QImage>
#include <QString>
#include <vector>

namespace ns {
class SessionReader;
}

namespace ns::ui {

/// A 3D view for one insertion pass: the image and what it shows, or why there is none.
struct ReportSnapshot {
    QImage image;
    QString caption;
    QString unavailable;
};

struct ReportOptions {
    QString pdfPath;
    /// One per insertion pass, in order (ui/report_snapshot renderPassSnapshots: the slave at the
    /// pass's deepest point). A pass without an entry gets `snapshot` (the last pass only) or the
    /// `snapshotUnavailable` sentence (every other pass without an entry).
    std::vector<ReportSnapshot> passSnapshots;
    /// A 3D view given from elsewhere (needlesteer report --snapshot), shown in the last pass;
    /// when null the report says why there is none.
    QImage snapshot;
    /// With a snapshot: the line under it (what it shows). Without: why there is none (the
    /// report says "The 3D snapshot is not available: <this>"); empty: a generic sentence.
    QString snapshotCaption;
    QString snapshotUnavailable;
    QString title = QStringLiteral("NeedleSteer procedure report");
};

/// The 3D view that pass `index` (of `passCount`) shows: its entry in passSnapshots, else
/// `snapshot` for the last pass, else none with `snapshotUnavailable` as the reason.
ReportSnapshot snapshotForPass(const ReportOptions& options, std::size_t index, std::size_t passCount);

/// Writes the report; returns the number of pages, or the Error: the session is damaged (the
/// reader's message), the PDF cannot be written (what: the PDF's path).
Result<int> writeSessionReport(const SessionReader& reader, const ReportOptions& options);

} // namespace ns::ui
