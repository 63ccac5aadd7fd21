#pragma once
// The points files of `needlesteer register` and `image beads`: plain text, one point a line,
// millimetres: "[LABEL] X Y Z", the fields separated by blanks or commas (CSV "x,y,z" works; the
// decimal separator is always '.'), '#' starts a comment line, blank lines are skipped. A label
// is one token that is not a number (letters, digits, '_', '-', '.'). Metres inside.
#include "core/text/result.hpp"

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

namespace ns::imaging {

struct LabelledPoint {
    std::string label;                                  ///< empty when the line has none
    Eigen::Vector3d position = Eigen::Vector3d::Zero(); ///< m
};

/// The points of `text`; the error names `what`, the line and the field.
Result<std::vector<LabelledPoint>> parsePoints(std::string_view text, const std::string& what);
/// Reads and parses a points file.
Result<std::vector<LabelledPoint>> readPointFile(const std::string& path);
/// The file text of `points` (labels kept, millimetres with up to 10 significant digits).
std::string formatPoints(const std::vector<LabelledPoint>& points, const std::string& comment);

} // namespace ns::imaging
