#pragma once
// The report's data (internal to ui/report/): one read of the samples into what the pages plot,
// the force per time column, force against depth, depth against time, and each insertion pass's
// tip trajectory in the frame of its own planned line. Millimetres and seconds, as plotted.
#include "core/session/session_notes.hpp"
#include "core/session/session_summary.hpp"

#include <QPointF>
#include <QString>
#include <array>
#include <limits>
#include <utility>
#include <vector>

namespace ns {
class SessionReader;
}

namespace ns::ui::report {

struct Bucket {
    double rawMin = std::numeric_limits<double>::infinity(), rawMax = -std::numeric_limits<double>::infinity();
    double filtSum = 0;
    std::size_t n = 0;
};

/// A frame on a planned line: origin at the entry, u along the line, e1 the base x axis made
/// orthogonal to it, e2 = u x e1 (the base z axis when there is no plan).
struct LineFrame {
    std::array<double, 3> origin{0, 0, 0}, u{0, 0, -1}, e1{1, 0, 0}, e2{0, 1, 0};
    static LineFrame of(const SessionPlan& plan);
    /// along, lateral x', lateral y' (mm) of a point in the base frame (m)
    std::array<double, 3> project(const std::array<double, 3>& p) const;
};

struct PassTrajectory {
    LineFrame frame;
    std::vector<std::array<double, 3>> tip; ///< along, x', y' (mm), inserted samples of the pass
};

struct Series {
    std::vector<Bucket> force; // per time bucket
    double t0 = 0, t1 = 1;
    std::vector<QPointF> forceDepth;    // mm, N
    std::vector<QPointF> depthTime;     // s, mm
    std::vector<PassTrajectory> passes; // one per SessionSummary::passes entry
};

/// Reads every block once (decimated to about 4000 points per curve); the first damaged block's
/// error instead.
Result<Series> collect(const SessionReader& reader, const std::vector<InsertionPass>& passes);

/// The "Image plan" section's rows (key, value), from the console's records (imageGuidanceOf): the
/// plan's target and entry in image (LPS) and robot coordinates, its check (reachable or the
/// refusal), the least clearance and the margin, the TRE estimate at the target; the registration
/// it used (how it was made, FRE, each fiducial's error, the excluded ones, warnings, the
/// transform). Empty without a plan and a registration.
std::vector<std::pair<QString, QString>> imagePlanRows(const ImageGuidanceRecord& record);

} // namespace ns::ui::report
