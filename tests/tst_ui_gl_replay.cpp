// The console's window following a recorded session under Xvfb (label gl): a synthetic procedure
// recorded with the default rig's configuration, replayed by ReplayController into MainWindow
// with the transport bar. The needle moves between two seek times, the force plot holds the
// samples of its window and the punctures, the procedure panel's step follows the recording,
// seeking back rebuilds the traces, and the command panels are disabled.
#include "app/window/replay_bar.hpp"
#include "app/window/replay_controller.hpp"
#include "core/config/config_paths.hpp"
#include "core/config/json_reader.hpp"
#include "core/session/recorder.hpp"
#include "core/session/synthetic_session.hpp"
#include "support/test_support.hpp"
#include "support/verify_ok.hpp"
#include "ui/force_plot.hpp"
#include "ui/main_window.hpp"
#include "ui/procedure_panel.hpp"
#include "ui/slave_scene.hpp"
#include "ui/status_panel.hpp"
#include "ui/surface_format.hpp"
#include "ui/vtk_view.hpp"

#include <QApplication>
#include <QLabel>
#include <QPushButton>
#include <QSlider>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QToolBar>
#include <QToolButton>
#include <QtTest>
#include <thread>

using namespace ns;
using namespace ns::ui;
using namespace ns::app;

namespace {

int differingPixels(const QImage& a, const QImage& b)
{
    if (a.size() != b.size()) return a.width() * a.height();
    int n = 0;
    for (int y = 0; y < a.height(); ++y)
        for (int x = 0; x < a.width(); ++x) {
            const QColor p = a.pixelColor(x, y), q = b.pixelColor(x, y);
            if (std::abs(p.red() - q.red()) + std::abs(p.green() - q.green()) + std::abs(p.blue() - q.blue()) > 30) ++n;
        }
    return n;
}

} // namespace

class TestUiGlReplay : public QObject {
    Q_OBJECT
private:
    QTemporaryDir dir_;
    std::string path_;
    Json config_;
    std::vector<SessionEvent> events_;

private slots:
    void initTestCase()
    {
        const std::string text = test::readFile(defaultRigConfigPath());
        config_ = parseJsonText(text, "default").value();
        path_ = dir_.filePath("gl-replay.nss").toStdString();
        SyntheticProcedure proc(SyntheticOptions{20, 1000, 7});
        SyntheticSource source(proc, 250);
        RecorderOptions o;
        o.path = path_;
        o.configJson = text;
        o.plan = proc.plan();
        Recorder rec(o, source, &source);
        test::require(rec.start());
        while (rec.samplesWritten() < proc.totalSamples() && rec.state() == RecorderState::Recording)
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
        rec.stop();
        QCOMPARE(int(rec.state()), int(RecorderState::Stopped));
        SessionReader r = test::valueOf(SessionReader::open(path_));
        events_ = r.events();
    }

    void windowFollowsTheRecording()
    {
        const JsonReader root(config_, "");
        ConsoleGeometry g;
        g.master = MasterGeometry::fromJson(root.object("master"));
        g.slave = SlaveGeometry::fromJson(root.object("slave"));
        g.phantom = sim::PhantomParams::fromJson(root.object("phantom"));
        MainWindow window(g, nullptr, false);
        window.resize(1280, 800);
        double wall = 0;
        ReplayController replay(test::valueOf(SessionReader::open(path_)));
        replay.setClock([&wall] { return wall; });
        replay.attach(&window);
        auto* bar = new QToolBar(&window);
        auto* transport = new ReplayBar(replay, bar);
        bar->addWidget(transport);
        window.addToolBar(Qt::BottomToolBarArea, bar);
        window.show();
        QVERIFY(QTest::qWaitForWindowExposed(&window));
        QTRY_VERIFY_WITH_TIMEOUT(window.slaveView()->frameCount() >= 1, 10000);

        // Replay mode: the title names the file; nothing sends commands.
        QVERIFY2(window.windowTitle().contains("Replay of gl-replay.nss"), qPrintable(window.windowTitle()));
        QVERIFY(window.replayMode());
        QVERIFY(!window.statusBarEmergencyStop()->isEnabled());
        QVERIFY(!window.statusPanel()->emergencyStopButton()->isEnabled());
        QVERIFY(!window.sessionNotesAction()->isEnabled());
        ProcedurePanel* panel = window.procedurePanel();

        const double start = replay.startTime();
        const auto showAt = [&](double rel) {
            replay.seek(start + rel);
            const std::uint64_t frames = window.slaveView()->frameCount();
            window.slaveView()->requestRender();
            QTRY_VERIFY_WITH_TIMEOUT(window.slaveView()->frameCount() > frames, 5000);
            QApplication::processEvents();
        };
        // Aligning (needle out), then inserting (needle 20+ mm in, past the skin's puncture).
        showAt(2.0);
        QCOMPARE(int(panel->state().current), int(ProcedureStep::Align));
        QVERIFY(!panel->engageButton()->isEnabled() && !panel->nextButton()->isEnabled() &&
                !panel->setTargetButton()->isEnabled());
        const QImage aligning = window.slaveView()->grabImage();
        const std::string overlayA = window.slaveScene().overlayText();
        const double depthA = replay.viewState().slave.needleDepth;

        showAt(11.5);
        QCOMPARE(int(panel->state().current), int(ProcedureStep::Insert));
        const double depthB = replay.viewState().slave.needleDepth;
        QVERIFY2(depthB > depthA + 0.01, qPrintable(QString("%1 -> %2").arg(depthA).arg(depthB)));
        const QImage inserting = window.slaveView()->grabImage();
        const int moved = differingPixels(aligning, inserting);
        QVERIFY2(moved > 500, qPrintable(QString::number(moved)));
        QVERIFY(window.slaveScene().overlayText() != overlayA);
        QVERIFY(window.slaveScene().trajectorySize() > 10); // the tip's path so far, refilled

        // The force plot: the samples of the last seconds and the skin's puncture marked.
        ForcePlot* plot = window.forcePlot();
        QVERIFY(plot->series().size() > 5000);
        QVERIFY(std::abs(plot->series().lastTime() - replay.time()) < 2e-3);
        const auto punctures = std::count_if(events_.begin(), events_.end(), [&](const SessionEvent& e) {
            return e.kind == SessionEventKind::Puncture && e.time <= replay.time();
        });
        QVERIFY(punctures >= 1);
        // (The plot marks steps and faults too: count its puncture marks.)
        const auto& marks = plot->markers();
        QCOMPARE(std::count_if(marks.begin(), marks.end(),
                               [](const ForcePlot::Marker& m) { return m.kind == ForcePlot::MarkerKind::Puncture; }),
                 punctures);
        plot->repaint();
        QVERIFY(plot->lastForcePointCount() > 50);

        // Seek back: the traces hold only what happened before the new time.
        showAt(6.0);
        QVERIFY(plot->series().lastTime() <= replay.time() + 1e-9);
        QVERIFY(std::abs(plot->series().lastTime() - replay.time()) < 2e-3);
        QCOMPARE(std::count_if(plot->markers().begin(), plot->markers().end(),
                               [](const ForcePlot::Marker& m) { return m.kind == ForcePlot::MarkerKind::Puncture; }),
                 0L); // the puncture is in the future now
        QCOMPARE(int(panel->state().current), int(ProcedureStep::Insert));

        // Play through the check: the step changes in the panel, the bar follows the time.
        replay.seek(start + 11.5);
        replay.setSpeed(8);
        replay.play();
        const std::uint64_t shown = replay.samplesShown();
        for (int i = 0; i < 10; ++i) {
            wall += 0.1;
            replay.tick();
            QApplication::processEvents();
        }
        QVERIFY(std::abs(replay.time() - (start + 19.5)) < 1e-6);
        QVERIFY(replay.samplesShown() > shown + 7000);
        QVERIFY(int(panel->state().current) >= int(ProcedureStep::Check));
        QVERIFY(panel->state().current != ProcedureStep::Insert);
        QCOMPARE(transport->slider()->value(), static_cast<int>(std::lround(19.5 * ReplayBar::kSliderStepsPerSecond)));
        QVERIFY2(transport->timeLabel()->text().startsWith("0:19.500"), qPrintable(transport->timeLabel()->text()));
        replay.pause();

        // The bar drives the controller: previous event, slider.
        const double before = replay.time();
        transport->previousEventButton()->click();
        QVERIFY(replay.time() < before);
        QVERIFY(std::any_of(events_.begin(), events_.end(),
                            [&](const SessionEvent& e) { return std::abs(e.time - replay.time()) < 1e-9; }));
        transport->slider()->setValue(3 * ReplayBar::kSliderStepsPerSecond);
        QVERIFY(std::abs(replay.time() - (start + 3.0)) < 1e-9);
        QVERIFY(window.statusPanel()->visibleText().contains("Replay of"));
        // Node health is not in a session: the table says so instead of showing the nodes as fine.
        QTableWidget* nodes = window.statusPanel()->nodeTable();
        for (int r = 0; r < nodes->rowCount(); ++r) {
            QCOMPARE(nodes->item(r, 1)->text(), QString("not recorded"));
            QVERIFY(!nodes->item(r, 3)->text().contains("ok"));
        }
    }
};

int main(int argc, char** argv)
{
    setDefaultSurfaceFormat();
    QApplication app(argc, argv);
    TestUiGlReplay test;
    QTEST_SET_MAIN_SOURCE_PATH
    return QTest::qExec(&test, argc, argv);
}
#include "tst_ui_gl_replay.moc"
