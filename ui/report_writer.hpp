#pragma once
// The PDF report of a recorded session (A4, vector): cover with one verdict per insertion pass
// (core/session/session_summary: each plan the operator set and the insertion under it) and the
// loop-timing warnings, procedure timeline, force against time and depth with punctures, then one
// section per pass (the verdict and the figures it follows from: the tip at the deepest point and
// at the closest approach to the target, the trajectory against that pass's planned line in two
// projections, the 3D view at the deepest point), events and faults, loop statistics with their
// limits, and the configuration used. Needs a QGuiApplication (the offscreen platform is enough).
// Units: layout ui/report_layout.hpp, data ui/report_data, pages report_writer.cpp (cover, force),
// report_pass_pages.cpp (passes), report_tables.cpp (events, loop, configuration).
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
    /// `snapshotUnavailable` sentence.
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

/// Writes the report; returns the number of pages. Throws SessionError when the session is
/// damaged and std::runtime_error when the PDF cannot be written.
int writeSessionReport(const SessionReader& reader, const ReportOptions& options);

} // namespace ns::ui
