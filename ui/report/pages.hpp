#pragma once
// The report's pages (internal to ui/report/): each function draws one page or section into the
// page flow (ui/report/layout.hpp) from the session and its reduction (ui/report/data.hpp).
#include "core/session/session_summary.hpp"
#include "ui/report/data.hpp"
#include "ui/report/layout.hpp"
#include "ui/report/writer.hpp"

namespace ns::ui::report {

/// The colour of a verdict: green reached, amber reached then passed, red not reached, grey none.
QColor verdictColor(PassVerdict v);
/// One line with the figures behind a pass's verdict (mm), e.g. "tip 0.62 mm from the target at
/// the deepest point (21.4 mm, t = 31.20 s); acceptance radius 1.0 mm".
QString verdictFigures(const InsertionPass& p);

/// The cover: title, one verdict line per pass, the loop-timing warnings, the session's key figures.
void coverPage(Doc& doc, const SessionReader& reader, const SessionSummary& sum,
               const std::vector<InsertionPass>& passes, const ReportOptions& options);
/// The procedure timeline (steps as a bar with faults and punctures marked, then as a table).
void timeline(Doc& doc, const SessionReader& reader, const SessionSummary& sum);
/// Force against time (raw envelope, filtered mean, steps, punctures) and against depth.
void forcePage(Doc& doc, const SessionReader& reader, const SessionSummary& sum, const Series& s);
/// The geometry of a verdict box (mm, pt): the cover's line per pass and a pass section's box.
struct VerdictBoxStyle {
    double height, pen, corner, titlePt, bodyPt, inset, titleY, titleH, bodyY, bodyH, advance;
};
/// A rounded box in the verdict's colour: the title (the verdict; "No plan recorded: no verdict"
/// without a plan) and the wrapped text under it; moves the cursor down by `advance`.
void verdictBox(Doc& doc, const InsertionPass& p, const QString& title, const QString& body, const VerdictBoxStyle& st);

/// A pass's section: verdict and figures, trajectory against its plan, the 3D view at the deepest point.
void passSection(Doc& doc, const InsertionPass& pass, int passCount, const PassTrajectory& trajectory,
                 const ReportSnapshot& snapshot);
/// Events and faults, then the loop statistics with their warnings.
void eventsAndLoopPages(Doc& doc, const SessionReader& reader, const SessionSummary& sum);
/// The plans received over OpenIGTLink and the clinician's decisions (nothing when there were none).
void navigationLinkSection(Doc& doc, const SessionReader& reader);
/// The plan made on the image and the registration's quality (nothing when neither was recorded).
void imagePlanSection(Doc& doc, const SessionReader& reader);
/// The configuration text used.
void configPages(Doc& doc, const SessionReader& reader);

} // namespace ns::ui::report
