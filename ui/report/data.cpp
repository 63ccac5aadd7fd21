#include "ui/report/data.hpp"

#include "core/session/session_reader.hpp"
#include "ui/report/layout.hpp"

#include <QStringList>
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

Result<Series> collect(const SessionReader& reader, const std::vector<InsertionPass>& passes)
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
    const Status read = reader.forEachBlock([&](std::span<const ControlSample> block) {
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
    if (!read) return read.error();
    return s;
}

namespace {

/// "(x, y, z) mm" from a JSON [x, y, z] in mm ("not recorded" otherwise).
QString point(const Json& v)
{
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() || !v[2].is_number())
        return QStringLiteral("not recorded");
    return QString("(%1, %2, %3) mm")
        .arg(num(v[0].get<double>(), 1), num(v[1].get<double>(), 1), num(v[2].get<double>(), 1));
}

/// "0.123 mm" from a JSON number in mm, else `none`.
QString millimetres(const Json& j, const char* key, const QString& none, int decimals = 2)
{
    return j.contains(key) && j[key].is_number() ? num(j[key].get<double>(), decimals) + QStringLiteral(" mm") : none;
}

QString text(const Json& j, const char* key)
{
    return j.contains(key) && j[key].is_string() ? QString::fromStdString(j[key].get<std::string>()) : QString();
}

void planRows(const Json& p, std::vector<std::pair<QString, QString>>& rows)
{
    rows.push_back({"Target (image, LPS)", point(p.value("target_lps_mm", Json()))});
    rows.push_back({"Target (robot)", point(p.value("target_robot_mm", Json()))});
    rows.push_back({"Entry (image, LPS)", point(p.value("entry_lps_mm", Json()))});
    rows.push_back({"Entry (robot)", point(p.value("entry_robot_mm", Json()))});
    const bool ok = p.value("reachable", false);
    rows.push_back(
        {"Plan check", (ok ? QStringLiteral("accepted: ") : QStringLiteral("refused: ")) + text(p, "check")});
    const QString margin = millimetres(p, "margin_mm", QStringLiteral("?"), 1);
    rows.push_back(
        {"Least clearance", p.contains("min_clearance_mm") && p["min_clearance_mm"].is_number()
                                ? QString("%1 from the %2 (margin %3)")
                                      .arg(millimetres(p, "min_clearance_mm", {}), text(p, "structure"), margin)
                                : QString("no critical structure checked (margin %1)").arg(margin)});
    rows.push_back({"TRE estimate at the target",
                    millimetres(p, "tre_estimate_mm", QStringLiteral("not estimated (no fiducial registration)"), 3)});
}

void registrationRows(const Json& r, std::vector<std::pair<QString, QString>>& rows)
{
    const Json fiducials = r.value("fiducials", Json::array());
    QString how = text(r, "source");
    if (fiducials.is_array() && !fiducials.empty()) {
        int used = 0;
        for (const Json& f : fiducials)
            used += f.value("used", false) ? 1 : 0;
        how = QString("%1 of %2 fiducials").arg(used).arg(fiducials.size());
    }
    rows.push_back({"Registration", how + QStringLiteral(" (image ") + text(r, "image") + QStringLiteral(")")});
    rows.push_back({"FRE", millimetres(r, "fre_mm", QStringLiteral("not measured"), 3)});
    QStringList errors, excluded;
    for (std::size_t n = 0; fiducials.is_array() && n < fiducials.size(); ++n) {
        const Json& f = fiducials[n];
        const QString e = millimetres(f, "error_mm", QStringLiteral("-"), 3);
        errors << QString("#%1 %2").arg(n + 1).arg(e);
        if (!f.value("used", false)) excluded << QString("#%1 (error %2)").arg(n + 1).arg(e);
    }
    if (!errors.isEmpty()) rows.push_back({"Fiducial errors", errors.join(QStringLiteral(", "))});
    if (fiducials.is_array() && !fiducials.empty())
        rows.push_back({"Excluded fiducials", excluded.isEmpty() ? QStringLiteral("none") : excluded.join(", ")});
    QStringList warnings;
    for (const Json& w : r.value("warnings", Json::array()))
        if (w.is_string()) warnings << QString::fromStdString(w.get<std::string>());
    if (!warnings.isEmpty()) rows.push_back({"Registration warnings", warnings.join(QStringLiteral("; "))});
    const Json rot = r.value("rotation", Json());
    const auto entry = [](const Json& row, std::size_t c) {
        return row.is_array() && c < row.size() && row[c].is_number() ? num(row[c].get<double>(), 4) : QString("?");
    };
    QStringList m;
    for (std::size_t i = 0; rot.is_array() && i < rot.size() && i < 3; ++i)
        m << QString("[%1 %2 %3]").arg(entry(rot[i], 0), entry(rot[i], 1), entry(rot[i], 2));
    rows.push_back({"Image to robot",
                    QString("rotation %1, translation %2").arg(m.join(' '), point(r.value("translation_mm", Json())))});
}

} // namespace

std::vector<std::pair<QString, QString>> imagePlanRows(const ImageGuidanceRecord& record)
{
    std::vector<std::pair<QString, QString>> rows;
    if (!record.plan && !record.registration) return rows;
    if (record.plan) planRows(*record.plan, rows);
    if (record.registration) registrationRows(*record.registration, rows);
    for (const std::string& p : record.problems)
        rows.push_back({"Not read", QString::fromStdString(p)});
    return rows;
}

} // namespace ns::ui::report
