#include "core/session/session_summary.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>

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

double distance3(const std::array<double, 3>& a, const std::array<double, 3>& b)
{
    const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return std::sqrt(dx * dx + dy * dy + dz * dz);
}

// Locale-independent fixed-point text.
std::string fixed(double v, int decimals)
{
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof(buf), v, std::chars_format::fixed, decimals);
    return std::string(buf, r.ptr);
}

TipAtSample tipAt(const ControlSample& c, const SessionPlan& plan)
{
    TipAtSample t;
    t.sample = c;
    t.toTarget = distance3(c.tipPosition, plan.target);
    double along = 0;
    projectOnLine(plan.entry, plan.target, c.tipPosition, along, t.lineDeviation);
    return t;
}

// Folds one sample into the pass it belongs to.
void addToPass(InsertionPass& p, const ControlSample& c)
{
    ++p.samples;
    if (!(c.needleDepth > 0) || !std::isfinite(c.tipPosition[0])) return;
    const TipAtSample t = tipAt(c, p.plan);
    if (!p.inserted || c.needleDepth > p.deepest.sample.needleDepth) p.deepest = t;
    if (!p.inserted || t.toTarget < p.closest.toTarget) p.closest = t;
    p.inserted = true;
}

std::vector<InsertionPass> passesFromPlans(const SessionInfo& info, const std::vector<SessionEvent>& events)
{
    std::vector<InsertionPass> passes;
    std::vector<TimedPlan> plans = sessionPlans(info, events);
    if (plans.empty()) plans.push_back({info.firstSampleTime, SessionPlan{}, false}); // no plan: one pass, no verdict
    for (std::size_t i = 0; i < plans.size(); ++i) {
        InsertionPass p;
        p.number = static_cast<int>(i + 1);
        p.start = plans[i].time;
        p.end = i + 1 < plans.size() ? plans[i + 1].time : info.lastSampleTime;
        p.plan = plans[i].plan;
        p.planRounded = plans[i].rounded;
        passes.push_back(p);
    }
    for (const SessionEvent& e : events) {
        if (e.kind != SessionEventKind::ProcedureStep || e.from == e.to) continue;
        if (static_cast<ProcedureStep>(e.to) != ProcedureStep::Retract) continue;
        if (!std::strstr(e.reason, toString(ProcedureTrigger::TargetReached))) continue;
        for (InsertionPass& p : passes)
            if (e.time >= p.start && (e.time < p.end || &p == &passes.back()) && !p.procedureReachedAt)
                p.procedureReachedAt = e.time;
    }
    return passes;
}

// The pass a sample at time t belongs to (passes are in time order), or nullptr before the first.
InsertionPass* passAt(std::vector<InsertionPass>& passes, std::size_t& cursor, double t)
{
    while (cursor + 1 < passes.size() && t >= passes[cursor + 1].start)
        ++cursor;
    if (passes.empty() || t < passes[cursor].start) return nullptr;
    return &passes[cursor];
}

} // namespace

LoopLimits LoopLimits::forNominalPeriod(double period)
{
    LoopLimits l;
    l.maxPeriodError = period;
    l.maxCompute = 0.5 * period;
    return l;
}

std::vector<LoopWarning> loopWarnings(const LoopStatistics& l, double nominal, const LoopLimits& lim)
{
    std::vector<LoopWarning> w;
    if (l.samples == 0) return w;
    const std::string periodMs = fixed(1e3 * nominal, 1);
    if (l.periodErrorMax > lim.maxPeriodError) {
        w.push_back({"worst period error " + fixed(1e3 * l.periodErrorMax, 1) + " ms (limit " +
                         fixed(1e3 * lim.maxPeriodError, 1) + " ms)",
                     "the loop woke up to " + fixed(l.periodErrorMax / nominal, 0) + " periods of " + periodMs +
                         " ms late: for that long the slave held its last command and the force on the handle was "
                         "not updated"});
    }
    if (l.gaps > lim.maxGaps) {
        w.push_back({std::to_string(l.gaps) + " gaps in the record (limit " + std::to_string(lim.maxGaps) + ")",
                     "consecutive samples more than 1.5 periods apart: cycles ran late or were skipped, and the "
                     "record has no sample for them"});
    }
    const double lateFraction = static_cast<double>(l.lateCycles) / static_cast<double>(l.samples);
    if (lateFraction > lim.maxLateFraction) {
        w.push_back({std::to_string(l.lateCycles) + " late cycles, " + fixed(100 * lateFraction, 2) + " % (limit " +
                         fixed(100 * lim.maxLateFraction, 2) + " %)",
                     "cycles woke more than half a period late: the loop did not keep its " + fixed(1 / nominal, 0) +
                         " Hz rate"});
    }
    if (l.computeMax > lim.maxCompute) {
        w.push_back({"worst compute time " + fixed(1e3 * l.computeMax, 2) + " ms (limit " +
                         fixed(1e3 * lim.maxCompute, 2) + " ms)",
                     "a cycle took more than half its period from reading the sensors to writing the commands"});
    }
    return w;
}

const char* toString(PassVerdict v)
{
    switch (v) {
    case PassVerdict::NotInserted: return "No insertion";
    case PassVerdict::Reached: return "Target reached";
    case PassVerdict::ReachedThenPassed: return "Target reached, then passed";
    case PassVerdict::NotReached: return "Target NOT reached";
    }
    return "?";
}

PassVerdict judgePass(const InsertionPass& p)
{
    if (!p.inserted || !p.plan.valid) return PassVerdict::NotInserted;
    const double r = p.plan.targetRadius;
    if (p.deepest.toTarget <= r) return PassVerdict::Reached;
    if (p.closest.toTarget <= r) return PassVerdict::ReachedThenPassed;
    return PassVerdict::NotReached;
}

std::optional<std::array<double, 3>> parseTargetSetReason(std::string_view reason)
{
    if (reason.substr(0, 10) != "target set") return std::nullopt;
    const std::size_t open = reason.find('('), close = reason.find(')', open);
    if (open == std::string_view::npos || close == std::string_view::npos) return std::nullopt;
    if (reason.substr(close + 1, 3) != " mm") return std::nullopt;
    std::array<double, 3> v{};
    const char* p = reason.data() + open + 1;
    const char* end = reason.data() + close;
    for (int k = 0; k < 3; ++k) {
        while (p < end && (*p == ' ' || (k > 0 && *p == ',')))
            ++p;
        const auto r = std::from_chars(p, end, v[k]);
        if (r.ec != std::errc() || !std::isfinite(v[k])) return std::nullopt;
        p = r.ptr;
        v[k] *= 1e-3;
    }
    while (p < end && *p == ' ')
        ++p;
    if (p != end) return std::nullopt;
    return v;
}

std::vector<TimedPlan> sessionPlans(const SessionInfo& info, const std::vector<SessionEvent>& events)
{
    std::vector<TimedPlan> plans;
    for (const SessionEvent& e : events) {
        if (e.kind != SessionEventKind::OperatorAction) continue;
        const auto target = parseTargetSetReason(std::string_view(e.reason, strnlen(e.reason, sizeof(e.reason))));
        if (!target) continue;
        TimedPlan t;
        t.time = e.time;
        t.plan.valid = true;
        t.plan.entry = {0, 0, 0}; // the RCM: the console's entry point
        t.plan.target = *target;
        t.plan.targetRadius = info.plan.targetRadius;
        t.rounded = true;
        plans.push_back(t);
    }
    if (!info.plan.valid) return plans;
    if (plans.empty()) return {TimedPlan{info.firstSampleTime, info.plan, false}};
    // The stored plan is the last one set, at full precision.
    TimedPlan& last = plans.back();
    if (distance3(last.plan.target, info.plan.target) < 1e-4) {
        last.plan = info.plan;
        last.rounded = false;
    }
    return plans;
}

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

Result<SessionSummary> summarizeSession(const SessionReader& reader)
{
    SessionSummary s;
    const double nominal = reader.info().nominalRateHz > 0 ? 1.0 / reader.info().nominalRateHz : 1e-3;
    std::vector<double> periodErrors, computeTimes;
    periodErrors.reserve(reader.info().sampleCount);
    computeTimes.reserve(reader.info().sampleCount);
    bool first = true;
    double prevTime = 0, firstTime = 0;
    s.nominalPeriod = nominal;
    s.passes = passesFromPlans(reader.info(), reader.events());
    std::size_t passCursor = 0;
    const Status read = reader.forEachBlock([&](std::span<const ControlSample> block) {
        for (const ControlSample& c : block) {
            if (InsertionPass* p = passAt(s.passes, passCursor, c.time)) addToPass(*p, c);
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
    if (!read) return read.error();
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
    for (InsertionPass& p : s.passes)
        p.verdict = judgePass(p);
    s.loopWarnings = loopWarnings(s.loop, nominal, LoopLimits::forNominalPeriod(nominal));
    return s;
}

} // namespace ns
