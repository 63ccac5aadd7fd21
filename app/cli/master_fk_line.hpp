#pragma once
// `needlesteer master-fk`, one input line at a time: parse (from_chars, no allocation), solve
// (warm-started from the previous lines), write the JSON object straight into the output
// buffer, byte for byte what the Json object's dump() wrote (tests/tst_cli_numbers.cpp compares).
#include "core/kinematics/master_kinematics.hpp"

#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace ns::cli {

/// |angle| on an input line of the master's commands, deg.
constexpr double kAngleInputLimitDeg = 360.0;
/// Refuses |angle| > 360 deg, naming the field (1-based) as parseNumberLine does.
void checkAngles(std::span<const double> values, const std::vector<std::string>& names);

class MasterFkLines {
public:
    MasterFkLines(const MasterGeometry& geometry, const MasterFkOptions& options);
    /// One line: appends its answer ('\n'-terminated) to `out`; nothing for a blank or comment
    /// line. UsageError naming the field for bad input (nothing appended).
    void run(std::string_view line, std::string& out);
    bool allConverged() const { return allConverged_; }
    /// The input fields' names (phi1_deg .. mu3_deg).
    static const std::vector<std::string>& fieldNames();

private:
    MasterGeometry geometry_;
    MasterFkOptions options_;
    MasterFkState state_;
    bool allConverged_ = true;
};

} // namespace ns::cli
