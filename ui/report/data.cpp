#include "ui/report/data.hpp"

#include "core/session/session_reader.hpp"

#include <algorithm>
#include <cmath>

namespace ns::ui::report {

namespace {

double dot(const std::array<double, 3>& a, const std::array<double, 3>& b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

void normalise(std::array<double, 3>& v)
{
    const double len = std::sqrt(dot(v, v));
    if (len > 0)
        for (double& x : v)
            x /= len;
}

} // namespace

LineFrame LineFrame::of(const SessionPlan& plan)
{
    LineFrame f;
    if (!plan.valid) return f;
    f.origin = plan.entry;
    f.u = {plan.target[0] - f.origin[0], plan.target[1] - f.origin[1], plan.target[2] - f.origin[2]};
    normalise(f.u);
    const double d = f.u[0];
    f.e1 = {1 - d * f.u[0], -d * f.u[1], -d * f.u[2]};
    normalise(f.e1);
    f.e2 = {f.u[1] * f.e1[2] - f.u[2] * f.e1[1], f.u[2] * f.e1[0] - f.u[0] * f.e1[2],
            f.u[0] * f.e1[1] - f.u[1] * f.e1[0]};
    return f;
}

std::array<double, 3> LineFrame::project(const std::array<double, 3>& p) const
{
    const std::array<double, 3> d{p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]};
    return {1e3 * dot(d, u), 1e3 * dot(d, e1), 1e3 * dot(d, e2)};
}

Series collect(const SessionReader& reader, const std::vector<InsertionPass>& passes)
{
    Series s;
    const SessionInfo& info = reader.info();
    s.t0 = info.firstSampleTime;
    s.t1 = std::max(info.lastSampleTime, s.t0 + 1e-3);
    s.force.resize(900);
    const std::uint64_t n = std::max<std::uint64_t>(info.sampleCount, 1);
    const std::uint64_t stride = std::max<std::uint64_t>(1, n / 4000);
    for (const InsertionPass& p : passes)
        s.passes.push_back({LineFrame::of(p.plan), {}});
    std::uint64_t i = 0;
    std::size_t pass = 0;
    reader.forEachBlock([&](std::span<const ControlSample> block) {
        for (const ControlSample& c : block) {
            const auto b = static_cast<std::size_t>(
                std::clamp((c.time - s.t0) / (s.t1 - s.t0) * static_cast<double>(s.force.size()), 0.0,
                           static_cast<double>(s.force.size() - 1)));
            Bucket& k = s.force[b];
            k.rawMin = std::min(k.rawMin, c.forceRaw);
            k.rawMax = std::max(k.rawMax, c.forceRaw);
            k.filtSum += c.forceFiltered;
            ++k.n;
            while (pass + 1 < passes.size() && c.time >= passes[pass + 1].start)
                ++pass;
            if (i++ % stride != 0) continue;
            s.depthTime.emplace_back(c.time, 1e3 * c.needleDepth);
            if (!(c.needleDepth > 1e-5)) continue;
            s.forceDepth.emplace_back(1e3 * c.needleDepth, c.forceFiltered);
            if (!passes.empty() && c.time >= passes[pass].start)
                s.passes[pass].tip.push_back(s.passes[pass].frame.project(c.tipPosition));
        }
    });
    return s;
}

} // namespace ns::ui::report
