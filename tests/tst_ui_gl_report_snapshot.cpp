// The report's 3D snapshot (ui/report_snapshot): the slave scene at each insertion pass's
// deepest point (not the pose after retraction), rendered offscreen by VTK under Xvfb. The image is not uniform, shows
// the phantom's target and the slave's top plate in their colours, the PDF carries it with its caption (pdftotext) and
// its page renders (pdftoppm); without an X display the report is still written and says why there is no snapshot.
#include "core/session/recorder.hpp"
#include "core/session/session_reader.hpp"
#include "core/session/session_summary.hpp"
#include "core/session/synthetic_session.hpp"
#include "support/scripted_session.hpp"
#include "support/test_support.hpp"
#include "support/verify_ok.hpp"
#include "ui/report/writer.hpp"
#include "ui/report_snapshot.hpp"
#include "ui/slave_scene.hpp"

#include <QImage>
#include <QProcess>
#include <QTemporaryDir>
#include <QtTest>
#include <cmath>
#include <cstdlib>
#include <set>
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

/// Pixels (every second one each way) of the hue of `rgb` (within hueTol degrees), at least
/// minSat saturated and minValue bright: lit and shaded surfaces of that colour, not the
/// greyish background.
int huePixels(const QImage& img, const Vec3& rgb, double hueTol, double minSat, double minValue)
{
    const QColor ref =
        QColor::fromRgbF(static_cast<float>(rgb.x()), static_cast<float>(rgb.y()), static_cast<float>(rgb.z()));
    const double refHue = ref.hsvHueF() * 360.0;
    int n = 0;
    for (int y = 0; y < img.height(); y += 2) {
        for (int x = 0; x < img.width(); x += 2) {
            const QColor c = img.pixelColor(x, y);
            if (c.hsvSaturationF() < minSat || c.valueF() < minValue || c.hsvHueF() < 0) continue;
            double d = std::abs(c.hsvHueF() * 360.0 - refHue);
            d = std::min(d, 360.0 - d);
            if (d <= hueTol) ++n;
        }
    }
    return n;
}

} // namespace

class TestUiGlReportSnapshot : public QObject {
    Q_OBJECT
private:
    QTemporaryDir dir_;
    std::string session_;

private slots:
    void initTestCase()
    {
        QVERIFY(dir_.isValid());
        session_ = dir_.filePath("snap.nss").toStdString();
        SyntheticProcedure proc(SyntheticOptions{6, 1000, 3});
        SyntheticSource source(proc, 1000);
        RecorderOptions o;
        o.path = session_;
        o.rigName = "snapshot rig";
        o.configJson = test::readFile(test::resourcePath("config/default-rig.json"));
        o.plan = proc.plan();
        Recorder rec(o, source, &source);
        test::require(rec.start());
        while (rec.samplesWritten() < proc.totalSamples() && rec.state() == RecorderState::Recording)
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
        rec.setResult(proc.result());
        rec.stop();
        QCOMPARE(rec.status().samplesWritten, proc.totalSamples());
    }

    void rendersTheDeepestPose()
    {
        const QString why = ui::offscreenGlUnavailableReason();
        QVERIFY2(why.isEmpty(), qPrintable(why)); // this test runs under xvfb-run
        SessionReader reader = test::valueOf(SessionReader::open(session_));
        const std::vector<ui::SnapshotResult> shots = test::valueOf(ui::renderPassSnapshots(reader, 900, 600));
        QCOMPARE(shots.size(), std::size_t(1));
        const ui::SnapshotResult& shot = shots[0];
        QVERIFY2(shot.unavailable.isEmpty(), qPrintable(shot.unavailable));
        QCOMPARE(shot.image.size(), QSize(900, 600));
        shot.image.save(dir_.filePath("snapshot.png"));
        if (const char* keep = std::getenv("NEEDLESTEER_KEEP_SNAPSHOT")) shot.image.save(QString::fromLocal8Bit(keep));
        // Not uniform: many distinct colours.
        std::set<QRgb> colours;
        for (int y = 0; y < shot.image.height(); y += 3)
            for (int x = 0; x < shot.image.width(); x += 3)
                colours.insert(shot.image.pixel(x, y));
        QVERIFY2(colours.size() > 200, std::to_string(colours.size()).c_str());
        // The phantom's target (the almond, ui::SlaveScene::targetColour) and the slave's blue
        // top plate are in the picture, in their hues.
        const int almond = huePixels(shot.image, ui::SlaveScene::targetColour(), 8, 0.55, 0.25);
        const int plate = huePixels(shot.image, Vec3(0.42, 0.58, 0.80), 10, 0.40, 0.45);
        qInfo("%zu colours, %d almond-coloured and %d top-plate-coloured pixels (of %d sampled)", colours.size(),
              almond, plate, 450 * 300);
        QVERIFY2(almond > 200, std::to_string(almond).c_str());
        QVERIFY2(plate > 200, std::to_string(plate).c_str());
        // The caption says what it shows.
        QVERIFY(shot.caption.contains("Pass 1: the slave at the deepest point"));
        QVERIFY(shot.caption.contains("needle depth"));
        QVERIFY(shot.caption.contains("tip to target"));
    }

    void reportCarriesTheSnapshotAndItsCaption()
    {
        SessionReader reader = test::valueOf(SessionReader::open(session_));
        const ui::SnapshotResult shot = test::valueOf(ui::renderPassSnapshots(reader)).at(0);
        QVERIFY2(!shot.image.isNull(), qPrintable(shot.unavailable));
        ui::ReportOptions ro;
        ro.pdfPath = dir_.filePath("with-snapshot.pdf");
        ro.passSnapshots.push_back({shot.image, shot.caption, {}});
        QVERIFY(test::valueOf(ui::writeSessionReport(reader, ro)) >= 3);
        bool ok = false;
        const QString text = run("pdftotext", {ro.pdfPath, "-"}, &ok).simplified();
        QVERIFY2(ok, "pdftotext failed");
        QVERIFY(text.contains("3D view at the deepest point of pass 1"));
        QVERIFY2(text.contains("3D snapshot: Pass 1: the slave at the deepest point"), qPrintable(text.right(2000)));
        QVERIFY(!text.contains("not available"));
        // The page with the snapshot renders, and the picture is on it: find the page by its
        // caption, render it, and look for the almond colour.
        int page = 0;
        const QStringList pages = run("pdftotext", {ro.pdfPath, "-"}, &ok).split(QChar('\f'));
        for (int i = 0; i < pages.size(); ++i)
            if (pages[i].simplified().contains("3D snapshot:")) page = i + 1;
        QVERIFY(page > 0);
        const QString prefix = dir_.filePath("page");
        run("pdftoppm",
            {"-f", QString::number(page), "-l", QString::number(page), "-r", "60", "-png", "-singlefile", ro.pdfPath,
             prefix},
            &ok);
        QVERIFY2(ok, "pdftoppm failed");
        const QImage rendered(prefix + ".png");
        QVERIFY(!rendered.isNull());
        const int almondOnPage = huePixels(rendered, ui::SlaveScene::targetColour(), 8, 0.55, 0.25);
        QVERIFY2(almondOnPage > 5, std::to_string(almondOnPage).c_str());
    }

    void withoutADisplayTheReportSaysWhy()
    {
        const QByteArray display = qgetenv("DISPLAY");
        qunsetenv("DISPLAY");
        const QString why = ui::offscreenGlUnavailableReason();
        SessionReader reader = test::valueOf(SessionReader::open(session_));
        const ui::SnapshotResult shot = test::valueOf(ui::renderPassSnapshots(reader)).at(0);
        qputenv("DISPLAY", display);
        QVERIFY(why.contains("DISPLAY is not set"));
        QVERIFY(shot.image.isNull());
        QCOMPARE(shot.unavailable, why);
        ui::ReportOptions ro;
        ro.pdfPath = dir_.filePath("without-snapshot.pdf");
        ro.snapshotUnavailable = shot.unavailable;
        QVERIFY(test::valueOf(ui::writeSessionReport(reader, ro)) >= 3);
        bool ok = false;
        const QString text = run("pdftotext", {ro.pdfPath, "-"}, &ok).simplified();
        QVERIFY(ok);
        QVERIFY2(text.contains("The 3D snapshot is not available: no X display (DISPLAY is not set)"),
                 qPrintable(text.right(2000)));
        // A display that does not exist is refused the same way, not by an abort inside VTK.
        qputenv("DISPLAY", ":4711");
        const QString bad = ui::offscreenGlUnavailableReason();
        qputenv("DISPLAY", display);
        QVERIFY2(bad.contains("cannot be opened"), qPrintable(bad));
    }

    // Two passes, each retracted after its deepest point: each snapshot shows its pass's deepest
    // pose (time, depth and tip distance in the caption), and differs from a render of the pose
    // after retraction.
    void snapshotIsAtTheDeepestPointOfEachPass()
    {
        test::ScriptedSession s;
        s.passes = {{{0.005, 0, -0.040}, {0, 0, 0}, 0.0403, true},
                    {{-0.006, 0.004, -0.035}, {0.002, 0.002, 0}, 0.030, true}};
        const std::string path = dir_.filePath("passes.nss").toStdString();
        QVERIFY(test::writeScriptedSession(s, path, test::readFile(test::resourcePath("config/default-rig.json"))));
        SessionReader reader = test::valueOf(SessionReader::open(path));
        const SessionSummary sum = test::valueOf(summarizeSession(reader));
        const std::vector<ui::SnapshotResult> shots = test::valueOf(ui::renderPassSnapshots(reader, 600, 400));
        QCOMPARE(shots.size(), std::size_t(2));
        for (std::size_t i = 0; i < 2; ++i) {
            QVERIFY2(!shots[i].image.isNull(), qPrintable(shots[i].unavailable));
            const InsertionPass& p = sum.passes[i];
            QVERIFY(std::abs(p.deepest.sample.time - s.deepestAt[i]) < 1e-6);
            const QString want =
                QString("Pass %1: the slave at the deepest point, t = %2 s: needle depth %3 mm, tip to "
                        "target %4 mm")
                    .arg(i + 1)
                    .arg(p.deepest.sample.time, 0, 'f', 2)
                    .arg(1e3 * s.passes[i].stopAlongLine, 0, 'f', 1)
                    .arg(1e3 * s.deepestTip[i], 0, 'f', 2);
            QVERIFY2(shots[i].caption.startsWith(want), qPrintable(shots[i].caption + " | " + want));
            if (const char* keep = std::getenv("NEEDLESTEER_KEEP_SNAPSHOT"))
                shots[i].image.save(QString::fromLocal8Bit(keep) + QString(".pass%1.png").arg(i + 1));
            // The same pass rendered at the pose after retraction (needle out) looks different.
            InsertionPass after = p;
            after.deepest.sample = s.samples.back();
            after.deepest.sample.needleDepth = 1e-9;
            const ui::SnapshotResult out = test::valueOf(ui::renderPassSnapshot(reader, after, 600, 400));
            QVERIFY2(!out.image.isNull(), qPrintable(out.unavailable));
            int differing = 0;
            for (int y = 0; y < 400; y += 2)
                for (int x = 0; x < 600; x += 2)
                    if (out.image.pixel(x, y) != shots[i].image.pixel(x, y)) ++differing;
            QVERIFY2(differing > 40, std::to_string(differing).c_str()); // the needle: thin, but there
        }
    }
};

QTEST_MAIN(TestUiGlReportSnapshot)
#include "tst_ui_gl_report_snapshot.moc"
