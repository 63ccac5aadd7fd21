#include "core/session/session_summary.hpp"

#include <algorithm>
#include <cmath>

namespace ns {

namespace {

double percentile(std::vector<double>& v, double p)
{
    if (v.empty()) return 0;
    const auto k = static_cast<std::size_t>(
        std::clamp(p * static_cast<double>(v.size() - 1), 0.0, static_cast<double>(v.size() - 1)));
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return v[k];
}

} // namespace

void projectOnLine(const std::array<double, 3>& a, const std::array<double, 3>& b, const std::array<double, 3>& p,
                   double& along, double& distance)
{
    std::array<double, 3> u{b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double len = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    const std::array<double, 3> d{p[0] - a[0], p[1] - a[1], p[2] - a[2]};
    if (len <= 0) {
        along = 0;
        distance = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        return;
    }
    for (double& x : u)
        x /= len;
    along = d[0] * u[0] + d[1] * u[1] + d[2] * u[2];
    const std::array<double, 3> perp{d[0] - along * u[0], d[1] - along * u[1], d[2] - along * u[2]};
    distance = std::sqrt(perp[0] * perp[0] + perp[1] * perp[1] + perp[2] * perp[2]);
}

SessionSummary summarizeSession(const SessionReader& reader)
{
    SessionSummary s;
    const double nominal = reader.info().nominalRateHz > 0 ? 1.0 / reader.info().nominalRateHz : 1e-3;
    std::vector<double> periodErrors, computeTimes;
    periodErrors.reserve(reader.info().sampleCount);
    computeTimes.reserve(reader.info().sampleCount);
    bool first = true;
    double prevTime = 0, firstTime = 0;
    reader.forEachBlock([&](std::span<const ControlSample> block) {
        for (const ControlSample& c : block) {
            if (first) {
                s.steps.push_back({c.step, c.time, c.time});
                firstTime = c.time;
            } else {
                if (c.time - prevTime > 1.5 * nominal) ++s.loop.gaps;
                if (c.step != s.steps.back().step) {
                    s.steps.back().end = c.time;
                    s.steps.push_back({c.step, c.time, c.time});
                }
            }
            s.steps.back().end = c.time;
            first = false;
            prevTime = c.time;
            periodErrors.push_back(c.periodError);
            computeTimes.push_back(c.computeTime);
            if (c.periodError > 0.5 * nominal) ++s.loop.lateCycles;
            if (c.fkStatus != 0) ++s.loop.fkFailures;
            s.maxForce = std::max(s.maxForce, c.forceFiltered);
            s.maxDepth = std::max(s.maxDepth, c.needleDepth);
            s.finalSample = c;
        }
    });
    s.loop.samples = periodErrors.size();
    if (s.loop.samples > 1) s.loop.meanPeriod = (prevTime - firstTime) / static_cast<double>(s.loop.samples - 1);
    s.loop.periodErrorMax = periodErrors.empty() ? 0 : *std::max_element(periodErrors.begin(), periodErrors.end());
    s.loop.computeMax = computeTimes.empty() ? 0 : *std::max_element(computeTimes.begin(), computeTimes.end());
    s.loop.periodErrorP50 = percentile(periodErrors, 0.50);
    s.loop.periodErrorP90 = percentile(periodErrors, 0.90);
    s.loop.periodErrorP99 = percentile(periodErrors, 0.99);
    s.loop.periodErrorP999 = percentile(periodErrors, 0.999);
    s.loop.computeP50 = percentile(computeTimes, 0.50);
    s.loop.computeP99 = percentile(computeTimes, 0.99);
    for (const SessionEvent& e : reader.events()) {
        if (e.kind == SessionEventKind::Fault) ++s.faults;
        if (e.kind == SessionEventKind::Puncture) ++s.punctures;
    }
    const SessionPlan& plan = reader.info().plan;
    if (plan.valid && s.loop.samples > 0) {
        const auto& p = s.finalSample.tipPosition;
        const double dx = p[0] - plan.target[0], dy = p[1] - plan.target[1], dz = p[2] - plan.target[2];
        s.finalTipToTarget = std::sqrt(dx * dx + dy * dy + dz * dz);
        double along = 0, dist = 0;
        projectOnLine(plan.entry, plan.target, p, along, dist);
        s.finalLineDeviation = dist;
    }
    return s;
}

} // namespace ns
