#pragma once
// The PDF report of a recorded session (A4, vector): cover with the result, procedure timeline,
// force against time and depth with punctures, the tip trajectory against the planned line in
// two orthogonal projections, an optional 3D snapshot, events and faults, loop statistics and
// the configuration used. Needs a QGuiApplication (the offscreen platform is enough).
#include <QImage>
#include <QString>

namespace ns {
class SessionReader;
}

namespace ns::ui {

struct ReportOptions {
    QString pdfPath;
    /// The 3D view of the final pose, rendered elsewhere (VTK offscreen needs an X display, e.g.
    /// Xvfb); when null the report says so instead.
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
