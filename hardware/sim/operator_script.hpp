#pragma once
// A recorded or scripted trajectory for the virtual operator: lines of
//   time_s  mu1_deg  mu2_deg  mu3_deg  handle_mm
// (whitespace or commas; '#' comments), strictly increasing times. sample(t) interpolates
// linearly and holds the last point after the end. Parsing is edge code (an Error naming the
// line and the reason); sample() does not allocate.
#include "core/kinematics/rotations.hpp"
#include "core/text/result.hpp"

#include <string>
#include <vector>

namespace ns::sim {

struct OperatorPoint {
    double time = 0;        ///< s
    Vec3 mu = Vec3::Zero(); ///< rad
    double handle = 0;      ///< m
};

class OperatorScript {
public:
    /// Parses the text; `source` names it in errors ("script.txt:12: ...").
    static Result<OperatorScript> parse(const std::string& text, const std::string& source);
    Status add(const OperatorPoint& p); ///< times must increase (an Error otherwise, nothing added)
    bool empty() const { return points_.empty(); }
    std::size_t size() const { return points_.size(); }
    double duration() const { return points_.empty() ? 0.0 : points_.back().time; }
    OperatorPoint sample(double t) const;

private:
    std::vector<OperatorPoint> points_;
};

} // namespace ns::sim
