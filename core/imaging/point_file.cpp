#include "core/imaging/point_file.hpp"

#include "core/imaging/header_text.hpp"
#include "core/imaging/voxel_data.hpp"
#include "core/text/number_text.hpp"

#include <cmath>

namespace ns::imaging {

namespace {

std::vector<std::string_view> fields(std::string_view line)
{
    std::vector<std::string_view> out;
    std::size_t pos = 0;
    const auto sep = [](char c) { return c == ' ' || c == '\t' || c == ',' || c == '\r'; };
    while (pos < line.size()) {
        while (pos < line.size() && sep(line[pos]))
            ++pos;
        std::size_t end = pos;
        while (end < line.size() && !sep(line[end]))
            ++end;
        if (end > pos) out.push_back(line.substr(pos, end - pos));
        pos = end;
    }
    return out;
}

bool labelToken(std::string_view t)
{
    for (char c : t)
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
              c == '.'))
            return false;
    return !t.empty() && t.size() <= 64;
}

} // namespace

Result<std::vector<LabelledPoint>> parsePoints(std::string_view text, const std::string& what)
{
    std::vector<LabelledPoint> points;
    std::size_t lineNo = 0;
    for (std::string_view line : splitLines(text)) {
        ++lineNo;
        line = trimBlanks(line);
        if (line.empty() || line.front() == '#') continue;
        const std::string where = what + ": line " + std::to_string(lineNo);
        auto f = fields(line);
        LabelledPoint p;
        if (f.size() == 4) {
            if (parseDecimal(f[0], -1e300, 1e300))
                return Error{where, "4 numbers, expected [LABEL] X Y Z (mm) (a decimal comma? the "
                                    "separator is '.')"};
            if (!labelToken(f[0]))
                return Error{where, "the label " + quoteToken(f[0]) + " is not a name (letters, digits, _ - .)"};
            p.label = std::string(f[0]);
            f.erase(f.begin());
        }
        if (f.size() != 3)
            return Error{where, "expected [LABEL] X Y Z (mm), found " + std::to_string(f.size()) + " fields"};
        static const char* kAxes[] = {"X", "Y", "Z"};
        for (int a = 0; a < 3; ++a) {
            std::string reason;
            const auto v = parseDecimal(f[static_cast<std::size_t>(a)], -1e6, 1e6, &reason);
            if (!v)
                return Error{where,
                             std::string(kAxes[a]) + " " + quoteToken(f[static_cast<std::size_t>(a)]) + " " + reason};
            p.position[a] = *v * 1e-3;
        }
        points.push_back(std::move(p));
        if (points.size() > 10000) return Error{what, "more than 10000 points"};
    }
    if (points.empty()) return Error{what, "holds no points"};
    return points;
}

Result<std::vector<LabelledPoint>> readPointFile(const std::string& path)
{
    auto text = readFilePrefix(path, 4 << 20);
    if (!text) return text.error();
    return parsePoints(*text, path);
}

std::string formatPoints(const std::vector<LabelledPoint>& points, const std::string& comment)
{
    std::string out = "# " + comment + "\n# [LABEL] X Y Z (mm)\n";
    for (const auto& p : points) {
        if (!p.label.empty()) out += p.label + " ";
        out += formatDecimal(p.position.x() * 1e3, 10) + " " + formatDecimal(p.position.y() * 1e3, 10) + " " +
               formatDecimal(p.position.z() * 1e3, 10) + "\n";
    }
    return out;
}

} // namespace ns::imaging
