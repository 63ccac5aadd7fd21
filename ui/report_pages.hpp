#pragma once
// The report's pages (internal to ui/report_*), each starting on a new page.
#include "core/session/session_summary.hpp"
#include "ui/report_data.hpp"
#include "ui/report_layout.hpp"
#include "ui/report_writer.hpp"

namespace ns::ui::report {

/// The colour of a verdict: green reached, amber reached then passed, red not reached, grey none.
QColor verdictColor(PassVerdict v);
/// One line with the figures behind a pass's verdict (mm), e.g. "tip 0.62 mm from the target at
/// the deepest point (21.4 mm, t = 31.20 s); acceptance radius 1.0 mm".
QString verdictFigures(const InsertionPass& p);

/// A pass's section: verdict and figures, trajectory against its plan, the 3D view at the deepest point.
void passSection(Doc& doc, const InsertionPass& pass, int passCount, const PassTrajectory& trajectory,
                 const ReportSnapshot& snapshot);
/// Events and faults, then the loop statistics with their warnings.
void eventsAndLoopPages(Doc& doc, const SessionReader& reader, const SessionSummary& sum);
/// The configuration text used.
void configPages(Doc& doc, const SessionReader& reader);

} // namespace ns::ui::report
