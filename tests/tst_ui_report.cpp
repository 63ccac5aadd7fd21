// The PDF report of a synthetic session: pages, headings and numbers found by pdftotext, and
// pages that render (pdftoppm) with something drawn on them.
#include "core/session/recorder.hpp"
#include "core/session/session_reader.hpp"
#include "core/session/synthetic_session.hpp"
#include "ui/report_writer.hpp"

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
        rec.start();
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
        SessionReader reader(session_);
        ui::ReportOptions ro;
        ro.pdfPath = dir_.filePath("report.pdf");
        const int pages = ui::writeSessionReport(reader, ro);
        QVERIFY2(pages >= 3, qPrintable(QString::number(pages)));
        bool ok = false;
        const QString info = run("pdfinfo", {ro.pdfPath}, &ok);
        QVERIFY2(ok, "pdfinfo failed");
        QVERIFY2(info.contains(QRegularExpression(QString("Pages:\\s+%1\\b").arg(pages))), qPrintable(info));
        QVERIFY(info.contains("A4"));
        const QString text = collapse(run("pdftotext", {"-layout", ro.pdfPath, "-"}, &ok));
        QVERIFY2(ok, "pdftotext failed");
        for (const char* heading : {"NeedleSteer procedure report", "Target reached", "Procedure timeline",
                                    "Needle force", "Force against time", "Force against needle depth",
                                    "Needle tip trajectory relative to the planned line", "3D view of the final pose",
                                    "No 3D snapshot", "Events and faults", "Loop statistics", "Configuration used"}) {
            QVERIFY2(text.contains(heading), heading);
        }
        const QString distance = QString::number(1e3 * result_.tipToTargetDistance, 'f', 2);
        QVERIFY2(text.contains("Final tip-to-target distance: " + distance + " mm"), qPrintable(distance));
        QVERIFY(text.contains("Bench rig 7"));
        QVERIFY(text.contains("Phantom trial 3, operator A."));
        QVERIFY(text.contains(QString("NeedleSteer %1").arg(NEEDLESTEER_VERSION)));
        QVERIFY(text.contains("30.0 s"));
        QVERIFY(text.contains("force-sensor heartbeat late: 34 ms > 30 ms"));
        QVERIFY(text.contains("skin punctured"));
        QVERIFY(text.contains("\"tilt_limit_deg\": 25"));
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
        SessionReader reader(session_);
        ui::ReportOptions ro;
        ro.pdfPath = dir_.filePath("snap.pdf");
        ro.snapshot = QImage(640, 400, QImage::Format_RGB32);
        ro.snapshot.fill(QColor(30, 60, 90));
        {
            QPainter p(&ro.snapshot);
            p.setPen(QPen(Qt::white, 6));
            p.drawLine(320, 40, 360, 360);
        }
        QVERIFY(ui::writeSessionReport(reader, ro) >= 3);
        bool ok = false;
        const QString text = collapse(run("pdftotext", {ro.pdfPath, "-"}, &ok));
        QVERIFY(ok);
        QVERIFY(text.contains("3D view of the final pose"));
        QVERIFY(!text.contains("No 3D snapshot"));
        const QString images = run("pdfimages", {"-list", ro.pdfPath}, &ok);
        QVERIFY2(ok && images.contains("640") && images.contains("400"), qPrintable(images));
    }
};

QTEST_MAIN(TestUiReport)
#include "tst_ui_report.moc"
