// The PDF report of a synthetic session: pages, headings and numbers found by pdftotext, and
// pages that render (pdftoppm) with something drawn on them. Scripted sessions (tests/support/
// scripted_session.hpp): several plans in one session reported as one section each with its own
// verdict, the verdict on both sides of the acceptance radius, loop-timing warnings.
#include "core/session/recorder.hpp"
#include "core/session/session_reader.hpp"
#include "core/session/session_summary.hpp"
#include "core/session/synthetic_session.hpp"
#include "support/scripted_session.hpp"
#include "support/verify_ok.hpp"
#include "ui/report/writer.hpp"

#include <QImage>
#include <QPainter>
#include <QProcess>
#include <QTemporaryDir>
#include <QtTest>
#include <thread>

using namespace ns;

namespace {

QString run(const QString& program, const QStringList& args, bool* ok)
{
    QProcess p;
    p.start(program, args);
    *ok = p.waitForStarted(10000) && p.waitForFinished(60000) && p.exitStatus() == QProcess::NormalExit &&
          p.exitCode() == 0;
    return QString::fromUtf8(p.readAllStandardOutput());
}

// pdftotext breaks lines and may hyphenate: compare with whitespace collapsed.
QString collapse(QString s)
{
    return s.simplified();
}

} // namespace

class TestUiReport : public QObject {
    Q_OBJECT
private:
    QTemporaryDir dir_;
    std::string session_;
    SessionResult result_;

private slots:
    void initTestCase()
    {
        session_ = dir_.filePath("report.nss").toStdString();
        SyntheticProcedure proc(SyntheticOptions{30, 1000, 5});
        SyntheticSource source(proc, 1000);
        RecorderOptions o;
        o.path = session_;
        o.rigName = "Bench rig 7";
        o.configJson =
            "{\n  \"rig_name\": \"Bench rig 7\",\n  \"slave\": {\"tilt_limit_deg\": 25, \"roll_limit_deg\": 30}\n}\n";
        o.operatorNotes = "Phantom trial 3, operator A.";
        o.plan = proc.plan();
        Recorder rec(o, source, &source);
        test::require(rec.start());
        // The generator belongs to the recorder thread now: watch the recorder's atomic count.
        while (rec.samplesWritten() < proc.totalSamples() && rec.state() == RecorderState::Recording)
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
        result_ = proc.result();
        rec.setResult(result_);
        rec.stop();
        QCOMPARE(rec.state(), RecorderState::Stopped);
    }

    void reportHasPagesHeadingsAndNumbers()
    {
        SessionReader reader = test::valueOf(SessionReader::open(session_));
        ui::ReportOptions ro;
        ro.pdfPath = dir_.filePath("report.pdf");
        const int pages = test::valueOf(ui::writeSessionReport(reader, ro));
        QVERIFY2(pages >= 3, qPrintable(QString::number(pages)));
        bool ok = false;
        const QString info = run("pdfinfo", {ro.pdfPath}, &ok);
        QVERIFY2(ok, "pdfinfo failed");
        QVERIFY2(info.contains(QRegularExpression(QString("Pages:\\s+%1\\b").arg(pages))), qPrintable(info));
        QVERIFY(info.contains("A4"));
        const QString text = collapse(run("pdftotext", {"-layout", ro.pdfPath, "-"}, &ok));
        QVERIFY2(ok, "pdftotext failed");
        const SessionSummary sum = test::valueOf(summarizeSession(reader));
        QCOMPARE(sum.passes.size(), std::size_t(1));
        const InsertionPass& pass = sum.passes[0];
        for (const char* heading :
             {"NeedleSteer procedure report", toString(pass.verdict), "Procedure timeline", "Needle force",
              "Force against time", "Force against needle depth", "Insertion pass 1 of 1: target (4.0, -3.0, -40.0) mm",
              "3D view at the deepest point of pass 1", "No 3D snapshot", "Events and faults", "Loop statistics",
              "Configuration used"}) {
            QVERIFY2(text.contains(heading), heading);
        }
        // The verdict's figures: the tip at the deepest point against this plan's radius.
        const QString distance = QString::number(1e3 * pass.deepest.toTarget, 'f', 2);
        QVERIFY2(text.contains("tip " + distance + " mm from the target at the deepest point"), qPrintable(distance));
        QVERIFY(text.contains("acceptance radius 2.0 mm"));
        QCOMPARE(pass.verdict, pass.deepest.toTarget <= 0.002 ? PassVerdict::Reached : PassVerdict::ReachedThenPassed);
        QVERIFY(text.contains("Bench rig 7"));
        QVERIFY(text.contains("Phantom trial 3, operator A."));
        QVERIFY(text.contains(QString("NeedleSteer %1").arg(NEEDLESTEER_VERSION)));
        QVERIFY(text.contains("30.0 s"));
        QVERIFY(text.contains("force-sensor heartbeat late: 34 ms > 30 ms"));
        QVERIFY(text.contains("skin punctured"));
        // The configuration used, as tables (issue 14.11b): section, key, value, unit; no raw JSON.
        QVERIFY(text.contains("slave roll_limit 30 deg tilt_limit 25 deg"));
        QVERIFY(!text.contains("\"tilt_limit_deg\""));
        for (const char* step : {"set-target", "align", "insert", "check", "steer", "done"})
            QVERIFY2(text.contains(step), step);
        QVERIFY(text.contains("p99.9"));

        // Each page renders, with something drawn on it.
        const QString prefix = dir_.filePath("page");
        run("pdftoppm", {"-png", "-r", "50", ro.pdfPath, prefix}, &ok);
        QVERIFY2(ok, "pdftoppm failed");
        for (int i = 1; i <= pages; ++i) {
            const QImage img(QString("%1-%2.png").arg(prefix).arg(i));
            QVERIFY2(!img.isNull(), qPrintable(QString("page %1 not rendered").arg(i)));
            QVERIFY(std::abs(img.width() * 297 - img.height() * 210) < 600); // A4 portrait
            int ink = 0;
            for (int y = 0; y < img.height(); ++y)
                for (int x = 0; x < img.width(); ++x)
                    if (qGray(img.pixel(x, y)) < 200) ++ink;
            QVERIFY2(ink > 150, qPrintable(QString("page %1 looks empty (%2)").arg(i).arg(ink)));
            // The force page is mostly plots: far more ink than the text pages.
            if (i == 2) QVERIFY2(ink > 4000, qPrintable(QString("force page ink %1").arg(ink)));
        }
    }

    void snapshotReplacesTheNote()
    {
        SessionReader reader = test::valueOf(SessionReader::open(session_));
        ui::ReportOptions ro;
        ro.pdfPath = dir_.filePath("snap.pdf");
        ro.snapshot = QImage(640, 400, QImage::Format_RGB32);
        ro.snapshot.fill(QColor(30, 60, 90));
        {
            QPainter p(&ro.snapshot);
            p.setPen(QPen(Qt::white, 6));
            p.drawLine(320, 40, 360, 360);
        }
        QVERIFY(test::valueOf(ui::writeSessionReport(reader, ro)) >= 3);
        bool ok = false;
        const QString text = collapse(run("pdftotext", {ro.pdfPath, "-"}, &ok));
        QVERIFY(ok);
        QVERIFY(text.contains("3D view at the deepest point of pass 1"));
        QVERIFY(!text.contains("No 3D snapshot"));
        const QString images = run("pdfimages", {"-list", ro.pdfPath}, &ok);
        QVERIFY2(ok && images.contains("640") && images.contains("400"), qPrintable(images));
    }

    // Four plans in one session: each pass is judged against its own plan, on both sides of the
    // 1 mm radius: 0.9 mm past the target (reached), 1.1 mm past (reached, then passed), 1.1 mm
    // short (not reached), 3 mm to the side (not reached).
    void eachPlanIsOneSectionWithItsVerdict()
    {
        test::ScriptedSession s;
        const auto along = [](std::array<double, 3> t, double extra) {
            return std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]) + extra;
        };
        const std::array<double, 3> t1{0.005, 0, -0.040}, t2{-0.006, 0.004, -0.035}, t3{0, 0.003, -0.030},
            t4{0.002, 0.002, -0.045};
        s.passes = {{t1, {0, 0, 0}, along(t1, 0.0009), true},
                    {t2, {0, 0, 0}, along(t2, 0.0011), true},
                    {t3, {0, 0, 0}, along(t3, -0.0011), true},
                    {t4, {0.003 * 45 / 45.1, 0, 0.003 * 2 / 45.1}, along(t4, 0), true}};
        const std::string path = dir_.filePath("passes.nss").toStdString();
        QVERIFY(test::writeScriptedSession(s, path));
        SessionReader reader = test::valueOf(SessionReader::open(path));
        const SessionSummary sum = test::valueOf(summarizeSession(reader));
        QCOMPARE(sum.passes.size(), std::size_t(4));
        const PassVerdict want[] = {PassVerdict::Reached, PassVerdict::ReachedThenPassed, PassVerdict::NotReached,
                                    PassVerdict::NotReached};
        for (std::size_t i = 0; i < 4; ++i) {
            const InsertionPass& p = sum.passes[i];
            QCOMPARE(p.verdict, want[i]);
            QCOMPARE(p.start, s.planTimes[i]);
            QVERIFY(std::abs(p.plan.target[0] - s.passes[i].target[0]) < 1e-9);
            QVERIFY(std::abs(p.deepest.sample.time - s.deepestAt[i]) < 1e-6);
            QVERIFY2(std::abs(p.deepest.toTarget - s.deepestTip[i]) < 1e-6,
                     qPrintable(QString("%1 %2").arg(p.deepest.toTarget).arg(s.deepestTip[i])));
            QCOMPARE(p.procedureReachedAt.has_value(), i < 2);
        }
        QVERIFY(std::abs(sum.passes[0].deepest.toTarget - 0.0009) < 1e-6);
        QVERIFY(std::abs(sum.passes[1].deepest.toTarget - 0.0011) < 1e-6);
        QVERIFY(sum.passes[1].closest.toTarget < 1e-4);
        QVERIFY(std::abs(sum.passes[2].closest.toTarget - 0.0011) < 3e-5);
        QVERIFY(sum.passes[3].closest.toTarget > 0.0025);
        QVERIFY(sum.passes[0].planRounded && !sum.passes.back().planRounded); // the last plan from the stored plan
        QVERIFY(sum.passes.back().plan.target == s.passes.back().target);

        ui::ReportOptions ro;
        ro.pdfPath = dir_.filePath("passes.pdf");
        QVERIFY(test::valueOf(ui::writeSessionReport(reader, ro)) >= 8);
        bool ok = false;
        const QString text = collapse(run("pdftotext", {ro.pdfPath, "-"}, &ok));
        QVERIFY(ok);
        for (const char* line :
             {"Pass 1: Target reached tip 0.90 mm from the target at the deepest point",
              "Pass 2: Target reached, then passed tip 1.10 mm from the target at the deepest point",
              "Pass 3: Target NOT reached tip 1.10 mm from the target at the deepest point",
              "Insertion pass 1 of 4: target (5.0, 0.0, -40.0) mm",
              "Insertion pass 2 of 4: target (-6.0, 4.0, -35.0) mm",
              "Insertion pass 4 of 4: target (2.0, 2.0, -45.0) mm", "within the 1.0 mm acceptance radius",
              "outside the radius", "The tip never came within the 1.0 mm acceptance radius: closest 1.10 mm"}) {
            QVERIFY2(text.contains(line), line);
        }
        // The verdict never stands beside a distance that contradicts it.
        QVERIFY(!text.contains("Target reached tip 1.10"));
        QVERIFY(!text.contains("Final tip-to-target"));
    }

    // Loop timing outside its limits is stated as a warning with what it means; absent otherwise.
    void loopTimingWarnings()
    {
        for (bool trouble : {false, true}) {
            test::ScriptedSession s;
            s.loopTrouble = trouble;
            s.passes = {{{0, 0, -0.04}, {0, 0, 0}, 0.04, true}, {{0.004, 0, -0.04}, {0, 0, 0}, 0.03, false}};
            const std::string path = dir_.filePath(trouble ? "late.nss" : "ontime.nss").toStdString();
            QVERIFY(test::writeScriptedSession(s, path));
            SessionReader reader = test::valueOf(SessionReader::open(path));
            const SessionSummary sum = test::valueOf(summarizeSession(reader));
            QCOMPARE(sum.loopWarnings.size(), std::size_t(trouble ? 2 : 0));
            QCOMPARE(sum.loop.gaps, std::uint64_t(trouble ? 20 : 0));
            ui::ReportOptions ro;
            ro.pdfPath = dir_.filePath(trouble ? "late.pdf" : "ontime.pdf");
            QVERIFY(test::valueOf(ui::writeSessionReport(reader, ro)) >= 3);
            bool ok = false;
            const QString text = collapse(run("pdftotext", {ro.pdfPath, "-"}, &ok));
            QVERIFY(ok);
            QCOMPARE(text.contains("Warning: loop timing outside its limits"), trouble);
            QCOMPARE(text.contains("Loop timing within its limits"), !trouble);
            if (trouble) {
                QVERIFY(text.contains("worst period error 107.0 ms (limit 1.0 ms)"));
                QVERIFY(text.contains("the loop woke up to 107 periods of 1.0 ms late"));
                QVERIFY(text.contains("20 gaps in the record (limit 0)"));
            }
        }
    }
};

QTEST_MAIN(TestUiReport)
#include "tst_ui_report.moc"
