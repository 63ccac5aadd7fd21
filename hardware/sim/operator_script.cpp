#include "hardware/sim/operator_script.hpp"

#include "core/text/number_text.hpp"
#include "core/text/result.hpp"

#include <cmath>
#include <cstdlib>
#include <sstream>

namespace ns::sim {

Status OperatorScript::add(const OperatorPoint& p)
{
    if (!points_.empty() && !(p.time > points_.back().time)) {
        return Error{"operator script", "times must increase (" + std::to_string(p.time) + " s after " +
                                            std::to_string(points_.back().time) + " s)"};
    }
    points_.push_back(p);
    return {};
}

Result<OperatorScript> OperatorScript::parse(const std::string& text, const std::string& source)
{
    OperatorScript s;
    std::istringstream in(text);
    std::string line;
    int lineNo = 0;
    while (std::getline(in, line)) {
        ++lineNo;
        const auto hash = line.find('#');
        if (hash != std::string::npos) line.resize(hash);
        for (char& c : line)
            if (c == ',') c = ' ';
        std::istringstream ls(line);
        std::vector<double> v;
        std::string tok;
        const std::string where = source + ":" + std::to_string(lineNo);
        while (ls >> tok) {
            std::string why;
            const auto d = parseDecimal(tok, -HUGE_VAL, HUGE_VAL, &why);
            if (!d) return Error{where, quoteToken(tok) + " " + why};
            v.push_back(*d);
        }
        if (v.empty()) continue;
        if (v.size() != 5) {
            return Error{where, "expected 5 numbers (time_s mu1_deg mu2_deg mu3_deg handle_mm), found " +
                                    std::to_string(v.size())};
        }
        OperatorPoint p;
        p.time = v[0];
        p.mu = Vec3(deg2rad(v[1]), deg2rad(v[2]), deg2rad(v[3]));
        p.handle = v[4] * 1e-3;
        if (const Status added = s.add(p); !added) return Error{where, added.error().why};
    }
    return s;
}

OperatorPoint OperatorScript::sample(double t) const
{
    if (points_.empty()) return {};
    if (t <= points_.front().time) return points_.front();
    if (t >= points_.back().time) return points_.back();
    std::size_t lo = 0, hi = points_.size() - 1;
    while (hi - lo > 1) {
        const std::size_t mid = (lo + hi) / 2;
        (points_[mid].time <= t ? lo : hi) = mid;
    }
    const OperatorPoint& a = points_[lo];
    const OperatorPoint& b = points_[hi];
    const double w = (t - a.time) / (b.time - a.time);
    OperatorPoint p;
    p.time = t;
    p.mu = a.mu + w * (b.mu - a.mu);
    p.handle = a.handle + w * (b.handle - a.handle);
    return p;
}

} // namespace ns::sim
