#pragma once
// A session made to order for the report and replay tests: insertion passes, each under its own
// plan (the console's "target set at (x, y, z) mm" operator event), the needle aimed at the target
// with a chosen lateral miss and pushed to a chosen depth, held, retracted; optional loop trouble
// (a late wake-up and gaps in the record). Written through the project's Recorder.
#include "core/session/recorder.hpp"
#include "core/session/sample_source.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

namespace ns::test {

struct ScriptedPass {
    std::array<double, 3> target{0, 0, -0.04}; ///< m; printed to 0.1 mm in the plan event
    std::array<double, 3> miss{0, 0, 0};       ///< m, aim point = target + miss
    double stopAlongLine = 0.04;               ///< m, needle depth at the deepest point
    bool announceReached = true;               ///< a procedure "target-reached" step when within the radius
};

struct ScriptedSession {
    double rateHz = 1000;
    double radius = 0.001;
    bool loopTrouble = false; ///< one wake-up 107 ms late and 20 gaps of 3 periods
    std::vector<ScriptedPass> passes;

    std::vector<ControlSample> samples;
    std::vector<SessionEvent> events;
    std::vector<double> planTimes;  ///< s, when each pass's plan was set
    std::vector<double> deepestAt;  ///< s, first sample at each pass's largest depth
    std::vector<double> deepestTip; ///< m, tip to target there

    void event(double t, SessionEventKind kind, std::uint8_t from, std::uint8_t to, const char* text)
    {
        SessionEvent e;
        e.time = t;
        e.kind = kind;
        e.from = from;
        e.to = to;
        std::snprintf(e.reason, sizeof e.reason, "%s", text);
        events.push_back(e);
    }

    void sample(double& t, double depth, const std::array<double, 3>& dir, ProcedureStep step, std::size_t& n)
    {
        ControlSample s;
        s.time = t;
        s.mode = depth > 0 ? SafetyState::Insert : SafetyState::Align;
        s.step = step;
        s.needleDepth = depth;
        s.slavePlateDistance = 0.080;
        s.slaveMu = {std::asin(dir[1]), std::atan2(-dir[0], -dir[2]), 0};
        for (double& l : s.legLength)
            l = 0.080;
        for (int k = 0; k < 3; ++k)
            s.tipPosition[static_cast<std::size_t>(k)] = dir[static_cast<std::size_t>(k)] * depth;
        s.forceRaw = s.forceFiltered = depth > 0 ? 20 * depth : 0;
        s.periodError = 20e-6;
        s.computeTime = 80e-6;
        ++n;
        if (loopTrouble && n == 1500) s.periodError = 0.107;
        samples.push_back(s);
        t += (loopTrouble && n % 400 == 0 && n <= 8000) ? 3 / rateHz : 1 / rateHz;
    }

    void pass(double& t, const ScriptedPass& p, std::size_t& n)
    {
        char text[120];
        std::snprintf(text, sizeof text, "target set at (%.1f, %.1f, %.1f) mm", 1e3 * p.target[0], 1e3 * p.target[1],
                      1e3 * p.target[2]);
        planTimes.push_back(t);
        event(t, SessionEventKind::OperatorAction, 0, 1, text);
        std::array<double, 3> dir{p.target[0] + p.miss[0], p.target[1] + p.miss[1], p.target[2] + p.miss[2]};
        const double len = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
        for (double& x : dir)
            x /= len;
        const double dt = 1 / rateHz;
        for (double end = t + 0.5; t < end;)
            sample(t, 0, dir, ProcedureStep::Align, n);
        bool announced = !p.announceReached;
        double best = 1e9;
        // 20 mm/s in, stopping short of the hold depth by more than the recorded 0.1 um quantum
        for (double d = 0; d < p.stopAlongLine - 0.01 * dt; d += 0.02 * dt) {
            sample(t, d, dir, ProcedureStep::Insert, n);
            const auto& tip = samples.back().tipPosition;
            const double e = std::hypot(tip[0] - p.target[0], tip[1] - p.target[1], tip[2] - p.target[2]);
            best = std::min(best, e);
            if (!announced && e <= radius) {
                announced = true;
                event(samples.back().time, SessionEventKind::ProcedureStep, 2, 5, "insert -> retract (target-reached)");
            }
        }
        deepestAt.push_back(t);
        for (double end = t + 0.5; t < end;) // hold at the deepest point
            sample(t, p.stopAlongLine, dir, ProcedureStep::Retract, n);
        const auto& tip = samples.back().tipPosition;
        deepestTip.push_back(std::hypot(tip[0] - p.target[0], tip[1] - p.target[1], tip[2] - p.target[2]));
        for (double d = p.stopAlongLine; d > 0; d -= 0.04 * dt) // 40 mm/s out
            sample(t, d, dir, ProcedureStep::Retract, n);
        for (double end = t + 0.3; t < end;)
            sample(t, 0, dir, ProcedureStep::SetTargetAndEntry, n);
    }

    void build()
    {
        double t = 0;
        std::size_t n = 0;
        for (std::size_t i = 0; i < 200; ++i)
            sample(t, 0, {0, 0, -1}, ProcedureStep::SetTargetAndEntry, n);
        for (const ScriptedPass& p : passes)
            pass(t, p, n);
    }

    SessionPlan lastPlan() const
    {
        SessionPlan plan;
        plan.valid = !passes.empty();
        if (plan.valid) plan.target = passes.back().target;
        plan.targetRadius = radius;
        return plan;
    }
};

class VectorSource : public SampleSource, public EventSource {
public:
    explicit VectorSource(const ScriptedSession& s) : s_(s) {}
    std::size_t pop(std::span<ControlSample> out) override { return take(s_.samples, nextSample_, out); }
    std::size_t pop(std::span<SessionEvent> out) override { return take(s_.events, nextEvent_, out); }

private:
    template <class T> static std::size_t take(const std::vector<T>& v, std::size_t& next, std::span<T> out)
    {
        std::size_t n = 0;
        while (n < out.size() && next < v.size())
            out[n++] = v[next++];
        return n;
    }
    const ScriptedSession& s_;
    std::size_t nextSample_ = 0, nextEvent_ = 0;
};

/// Builds and records the session into path; returns false if the recorder did not finish cleanly.
inline bool writeScriptedSession(ScriptedSession& s, const std::string& path, const std::string& configJson = {})
{
    s.build();
    VectorSource source(s);
    RecorderOptions o;
    o.path = path;
    o.rigName = "scripted rig";
    o.configJson = configJson;
    o.operatorNotes = "two targets, one session";
    o.nominalRateHz = s.rateHz;
    o.plan = s.lastPlan();
    Recorder rec(o, source, &source);
    if (!rec.start()) return false; // the caller says the recording failed
    while (rec.samplesWritten() < s.samples.size() && rec.state() == RecorderState::Recording)
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    rec.stop();
    return rec.state() == RecorderState::Stopped && rec.samplesWritten() == s.samples.size();
}

} // namespace ns::test
