// ui/report/data (target needlesteer_report): the reduction of a recorded session to what the
// report plots. A scripted two-pass session (tests/support/scripted_session.hpp) is recorded and
// reduced: every sample lands in one force column, the force envelope holds the recorded extremes,
// each pass's tip trajectory is in the frame of its own plan (along the line, lateral x', y') and
// holds only that pass's inserted samples; the line frame is orthonormal; which 3D view each pass
// shows (ui/report/writer snapshotForPass).
#include "core/config/json_reader.hpp"
#include "core/session/session_reader.hpp"
#include "core/session/session_summary.hpp"
#include "support/scripted_session.hpp"
#include "support/test_support.hpp"
#include "support/verify_ok.hpp"
#include "ui/report/config_table.hpp"
#include "ui/report/data.hpp"
#include "ui/report/writer.hpp"

#include <QTemporaryDir>
#include <QtTest>
#include <cmath>

using namespace ns;
using ns::ui::report::LineFrame;

namespace {

double dot(const std::array<double, 3>& a, const std::array<double, 3>& b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

// The angle between the line from the origin to a pass's target and the needle's direction.
struct ScriptedPassGeometry {
    explicit ScriptedPassGeometry(const test::ScriptedPass& p)
    {
        const std::array<double, 3> aim{p.target[0] + p.miss[0], p.target[1] + p.miss[1], p.target[2] + p.miss[2]};
        cosine = dot(aim, p.target) / std::sqrt(dot(aim, aim) * dot(p.target, p.target));
        sine = std::sqrt(std::max(0.0, 1 - cosine * cosine));
    }
    double cosine = 1, sine = 0;
};

} // namespace

class TestReportData : public QObject {
    Q_OBJECT
private:
    QTemporaryDir dir_;
    test::ScriptedSession s_;
    std::string path_;

private slots:
    void initTestCase()
    {
        // Pass 1 straight at its target, pass 2 aimed 2 mm off in x.
        s_.passes = {{{0.004, -0.003, -0.040}, {0, 0, 0}, 0.038, true},
                     {{-0.006, 0.004, -0.035}, {0.002, 0, 0}, 0.030, false}};
        path_ = dir_.filePath("data.nss").toStdString();
        QVERIFY(test::writeScriptedSession(s_, path_));
    }

    void lineFrameIsOrthonormalAlongThePlan()
    {
        SessionPlan plan;
        plan.valid = true;
        plan.entry = {0.001, 0.002, 0.0};
        plan.target = {0.011, -0.004, -0.050};
        const LineFrame f = LineFrame::of(plan);
        for (const auto* v : {&f.u, &f.e1, &f.e2})
            QVERIFY(std::abs(dot(*v, *v) - 1) < 1e-12);
        QVERIFY(std::abs(dot(f.u, f.e1)) < 1e-12 && std::abs(dot(f.u, f.e2)) < 1e-12 &&
                std::abs(dot(f.e1, f.e2)) < 1e-12);
        QVERIFY(f.e1[0] > 0); // x' is the base x axis made orthogonal to the line
        const auto t = f.project(plan.target);
        const double len = 1e3 * std::hypot(0.010, -0.006, -0.050);
        QVERIFY(std::abs(t[0] - len) < 1e-9 && std::abs(t[1]) < 1e-9 && std::abs(t[2]) < 1e-9);
        const auto e = f.project(plan.entry);
        QVERIFY(std::abs(e[0]) < 1e-12 && std::abs(e[1]) < 1e-12 && std::abs(e[2]) < 1e-12);
        // Without a plan: along the base -z axis from the origin.
        const auto z = LineFrame::of(SessionPlan{}).project({0.001, 0.002, -0.003});
        QVERIFY(std::abs(z[0] - 3) < 1e-9 && std::abs(z[1] - 1) < 1e-9 && std::abs(z[2] - 2) < 1e-9);
    }

    void reductionOfARecordedSession()
    {
        SessionReader reader = test::valueOf(SessionReader::open(path_));
        const SessionSummary sum = test::valueOf(summarizeSession(reader));
        QCOMPARE(sum.passes.size(), std::size_t(2));
        const ui::report::Series s = test::valueOf(ui::report::collect(reader, sum.passes));
        // Every sample in exactly one force column; the envelope holds the recorded extremes.
        std::size_t n = 0;
        double rawMax = 0;
        for (const auto& b : s.force) {
            n += b.n;
            if (b.n) rawMax = std::max(rawMax, b.rawMax);
        }
        QCOMPARE(n, s_.samples.size());
        QCOMPARE(s.force.size(), std::size_t(900));
        QVERIFY(std::abs(rawMax - 20 * 0.038) < 1e-3);
        QCOMPARE(s.t0, s_.samples.front().time);
        QVERIFY(std::abs(s.t1 - s_.samples.back().time) < 1e-9);
        // Decimated to about 4000 points per curve; force against depth only with the needle in.
        // Every stride-th sample, the stride the largest that leaves at least 4000 points.
        const std::size_t stride = std::max<std::size_t>(1, s_.samples.size() / 4000);
        QCOMPARE(s.depthTime.size(), (s_.samples.size() + stride - 1) / stride);
        QVERIFY(s.depthTime.size() >= 4000 && s.depthTime.size() < 8000);
        for (const QPointF& q : s.forceDepth)
            QVERIFY(q.x() > 0.01 && std::abs(q.y() - 20e-3 * q.x()) < 1e-3);
        QCOMPARE(s.passes.size(), std::size_t(2));
        for (std::size_t i = 0; i < 2; ++i) {
            const auto& tip = s.passes[i].tip;
            QVERIFY2(tip.size() > 100, qPrintable(QString::number(tip.size())));
            double deepest = 0, lateral = 0;
            for (const auto& q : tip) {
                deepest = std::max(deepest, q[0]);
                lateral = std::max(lateral, std::hypot(q[1], q[2]));
            }
            const double stop = 1e3 * s_.passes[i].stopAlongLine;
            // The needle went along dir (towards target + miss); the pass's line is entry (0) to target.
            const ScriptedPassGeometry g(s_.passes[i]);
            QVERIFY2(std::abs(deepest - stop * g.cosine) < 0.05,
                     qPrintable(QString("%1 vs %2").arg(deepest).arg(stop)));
            QVERIFY2(std::abs(lateral - stop * g.sine) < 0.05, qPrintable(QString::number(lateral)));
            // Exactly this pass's inserted samples, decimated by the same stride.
            const double from = s_.planTimes[i], to = i + 1 < 2 ? s_.planTimes[i + 1] : 1e9;
            std::size_t want = 0;
            for (std::size_t j = 0; j < s_.samples.size(); j += stride) {
                const ControlSample& c = s_.samples[j];
                if (c.needleDepth > 1e-5 && c.time >= from && c.time < to) ++want;
            }
            QCOMPARE(tip.size(), want);
        }
        QVERIFY(s.passes[1].tip.size() != s.passes[0].tip.size()); // 38 mm and 30 mm deep
    }

    void imagePlanSectionShowsThePlanAndTheRegistrationsQuality()
    {
        using ns::ui::report::imagePlanRows;
        ImageGuidanceRecord none;
        QVERIFY(imagePlanRows(none).empty());

        ImageGuidanceRecord r;
        r.plans = 1;
        r.planTime = 12.5;
        const char* plan =
            "{\"target_lps_mm\":[-12.26,30.5,-101.04],\"target_robot_mm\":[5,-3.5,-42.06],"
            "\"entry_lps_mm\":[-20,20,-60],\"entry_robot_mm\":[0,0,0],\"reachable\":true,\"limit\":\"none\","
            "\"check\":\"reachable, 8.3 mm clear of vessel (segmented from the image)\","
            "\"structure\":\"vessel (segmented from the image)\",\"min_clearance_mm\":8.314,\"margin_mm\":3,"
            "\"tre_estimate_mm\":0.1234}";
        const char* registration =
            "{\"source\":\"fiducials\",\"image\":\"ct.nrrd\","
            "\"rotation\":[[0,-1,0],[1,0,0],[0,0,1]],\"translation_mm\":[10,20,30],\"fre_mm\":0.2468,"
            "\"fiducials\":[{\"image_lps_mm\":[1,2,3],\"robot_mm\":[4,5,6],\"used\":true,\"error_mm\":0.2},"
            "{\"image_lps_mm\":[1,2,3],\"robot_mm\":[4,5,6],\"used\":false,\"error_mm\":8.01},"
            "{\"image_lps_mm\":[1,2,3],\"robot_mm\":[4,5,6],\"used\":true,\"error_mm\":0.3}],"
            "\"excluded\":[1],\"warnings\":[\"only 3 fiducials\"]}";
        r.plan = parseJsonText(plan, "plan").value();
        r.registration = parseJsonText(registration, "registration").value();
        std::vector<std::pair<QString, QString>> rows = imagePlanRows(r);
        const auto row = [&rows](const char* key) {
            for (const auto& [k, v] : rows)
                if (k == QLatin1String(key)) return v;
            return QStringLiteral("(no row)");
        };
        QCOMPARE(row("Target (image, LPS)"), QStringLiteral("(-12.3, 30.5, -101.0) mm"));
        QCOMPARE(row("Target (robot)"), QStringLiteral("(5.0, -3.5, -42.1) mm"));
        QCOMPARE(row("Entry (robot)"), QStringLiteral("(0.0, 0.0, 0.0) mm"));
        QCOMPARE(row("Plan check"),
                 QStringLiteral("accepted: reachable, 8.3 mm clear of vessel (segmented from the image)"));
        QCOMPARE(row("Least clearance"),
                 QStringLiteral("8.31 mm from the vessel (segmented from the image) (margin 3.0 mm)"));
        QCOMPARE(row("TRE estimate at the target"), QStringLiteral("0.123 mm"));
        QCOMPARE(row("Registration"), QStringLiteral("2 of 3 fiducials (image ct.nrrd)"));
        QCOMPARE(row("FRE"), QStringLiteral("0.247 mm"));
        QCOMPARE(row("Fiducial errors"), QStringLiteral("#1 0.200 mm, #2 8.010 mm, #3 0.300 mm"));
        QCOMPARE(row("Excluded fiducials"), QStringLiteral("#2 (error 8.010 mm)"));
        QCOMPARE(row("Registration warnings"), QStringLiteral("only 3 fiducials"));
        QCOMPARE(row("Image to robot"), QStringLiteral("rotation [0.0000 -1.0000 0.0000] [1.0000 0.0000 0.0000] "
                                                       "[0.0000 0.0000 1.0000], translation (10.0, 20.0, 30.0) mm"));

        // Refused, no structure, the phantom's known placement (no FRE, no fiducials).
        const char* refused =
            "{\"reachable\":false,\"structure\":null,\"min_clearance_mm\":null,\"margin_mm\":3,"
            "\"check\":\"tilt 31.0 deg is beyond the tilt limit 25.0 deg by 6.0 deg\",\"tre_estimate_mm\":null}";
        const char* known = "{\"source\":\"the phantom's known placement\",\"image\":\"Phantom CT\","
                            "\"rotation\":[[1,0,0],[0,1,0],[0,0,1]],\"translation_mm\":[0,0,0],\"fre_mm\":null}";
        r.plan = parseJsonText(refused, "plan").value();
        r.registration = parseJsonText(known, "registration").value();
        rows = imagePlanRows(r);
        QCOMPARE(row("Plan check"),
                 QStringLiteral("refused: tilt 31.0 deg is beyond the tilt limit 25.0 deg by 6.0 deg"));
        QCOMPARE(row("Least clearance"), QStringLiteral("no critical structure checked (margin 3.0 mm)"));
        QCOMPARE(row("TRE estimate at the target"), QStringLiteral("not estimated (no fiducial registration)"));
        QCOMPARE(row("Registration"), QStringLiteral("the phantom's known placement (image Phantom CT)"));
        QCOMPARE(row("FRE"), QStringLiteral("not measured"));
        QCOMPARE(row("Fiducial errors"), QStringLiteral("(no row)"));
        QCOMPARE(row("Target (robot)"), QStringLiteral("not recorded"));
    }

    void configurationRowsCarryTheirUnits()
    {
        // Issue 14.11b: the report's configuration page is tables (section, key, value, unit).
        using ui::report::splitUnit;
        QCOMPARE(splitUnit("force_limit_n"), std::make_pair(std::string("force_limit"), std::string("N")));
        QCOMPARE(splitUnit("k2_n_per_mm2"), std::make_pair(std::string("k2"), std::string("N/mm²")));
        QCOMPARE(splitUnit("damping_n_s_per_m"), std::make_pair(std::string("damping"), std::string("N s/m")));
        QCOMPARE(splitUnit("max_acceleration_mm_per_s2"),
                 std::make_pair(std::string("max_acceleration"), std::string("mm/s²")));
        QCOMPARE(splitUnit("counts_per_mm"), std::make_pair(std::string("counts_per_mm"), std::string()));
        QCOMPARE(splitUnit("id"), std::make_pair(std::string("id"), std::string()));
        QCOMPARE(splitUnit("n"), std::make_pair(std::string("n"), std::string()));
        const std::string text =
            test::readFile(test::resourcePath("config/default-rig.json")); // holds an engineer section
        const auto rows = ui::report::configRows(text);
        QVERIFY(rows.size() > 50);
        bool forceLimit = false, node = false, general = false;
        for (const auto& r : rows) {
            QVERIFY2(r.section != "engineer", r.key.c_str());
            QVERIFY2(r.value.find('{') == std::string::npos, r.value.c_str());
            forceLimit = forceLimit || (r.section == "safety" && r.key == "force_limit" && r.unit == "N");
            node = node || (r.section == "can" && r.key.rfind("nodes[0].", 0) == 0);
            general = general || (r.section == "general" && r.key == "rig_name");
        }
        QVERIFY(forceLimit && node && general);
        QVERIFY(ui::report::configRows("{not json").empty());
        QVERIFY(ui::report::configRows("[1, 2]").empty());
    }

    void eachPassGetsItsSnapshotOrTheReason()
    {
        ui::ReportOptions o;
        o.snapshot = QImage(4, 4, QImage::Format_RGB32);
        o.snapshotCaption = "given";
        o.snapshotUnavailable = "not drawn by the command-line tool";
        QCOMPARE(ui::snapshotForPass(o, 0, 3).unavailable, o.snapshotUnavailable);
        QVERIFY(ui::snapshotForPass(o, 0, 3).image.isNull());
        QVERIFY(!ui::snapshotForPass(o, 2, 3).image.isNull());
        QCOMPARE(ui::snapshotForPass(o, 2, 3).caption, QString("given"));
        o.passSnapshots.push_back({QImage(2, 2, QImage::Format_RGB32), "first", {}});
        QCOMPARE(ui::snapshotForPass(o, 0, 3).caption, QString("first"));
        QCOMPARE(ui::snapshotForPass(o, 1, 3).unavailable, o.snapshotUnavailable);
    }
};

QTEST_GUILESS_MAIN(TestReportData)
#include "tst_report_data.moc"
