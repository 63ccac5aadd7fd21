// The main window under Xvfb (label gl): all views render inside the one window, the shortcuts
// and the emergency stop emit, the layout survives a restart, a floated 3D view keeps drawing.
#include "ui/demo_scenario.hpp"
#include "ui/force_plot.hpp"
#include "ui/main_window.hpp"
#include "ui/procedure_panel.hpp"
#include "ui/status_panel.hpp"
#include "ui/surface_format.hpp"
#include "ui/view_change.hpp"
#include "ui/virtual_master_dock.hpp"
#include "ui/vtk_view.hpp"

#include <QApplication>
#include <QDockWidget>
#include <QDoubleSpinBox>
#include <QFontMetrics>
#include <QKeyEvent>
#include <QLabel>
#include <QMenuBar>
#include <QPushButton>
#include <QSettings>
#include <QSignalSpy>
#include <QStandardPaths>
#include <QtTest>
#include <set>

using namespace ns;
using namespace ns::ui;

namespace {

int distinctColours(const QImage& img)
{
    std::set<QRgb> colours;
    for (int y = 0; y < img.height(); y += 2) {
        for (int x = 0; x < img.width(); x += 2)
            colours.insert(img.pixel(x, y));
    }
    return static_cast<int>(colours.size());
}

/// The part of a window grab covered by a child widget.
QImage regionOf(const QImage& windowGrab, const QWidget* window, const QWidget* child)
{
    const qreal dpr = windowGrab.devicePixelRatio();
    const QRect r(child->mapTo(window, QPoint(0, 0)) * dpr, child->size() * dpr);
    return windowGrab.copy(r);
}

ConsoleViewState demoStateAt(double t, MainWindow& w)
{
    ConsoleGeometry g;
    DemoScenario demo(g.master, g.slave, g.phantom);
    std::vector<ControlSample> samples;
    std::vector<SessionEvent> events;
    demo.advanceTo(t, &samples, &events);
    w.appendSamples(samples.data(), samples.size());
    for (const auto& e : events)
        w.addEvent(e);
    return demo.state();
}

} // namespace

class TestUiGlMainWindow : public QObject {
    Q_OBJECT
private slots:
    void initTestCase()
    {
        QStandardPaths::setTestModeEnabled(true); // layouts go to a test location
        QSettings(QStringLiteral("NeedleSteer"), QStringLiteral("console")).clear();
    }

    void windowShowsEveryView()
    {
        MainWindow w(ConsoleGeometry{}, nullptr, false);
        w.resize(1280, 800);
        w.show();
        QVERIFY(QTest::qWaitForWindowExposed(&w));
        w.setViewState(demoStateAt(12.0, w));
        QTRY_VERIFY_WITH_TIMEOUT(w.slaveView()->frameCount() > 0 && w.masterView()->frameCount() > 0, 10000);
        const QImage grab = w.grab().toImage();
        QVERIFY(distinctColours(grab) > 300);
        const QImage slave = regionOf(grab, &w, w.slaveView());
        const QImage master = regionOf(grab, &w, w.masterView());
        const QImage plot = regionOf(grab, &w, w.forcePlot());
        QVERIFY2(distinctColours(slave) > 150, "slave view blank in the window grab");
        QVERIFY2(distinctColours(master) > 100, "master view blank in the window grab");
        QVERIFY2(distinctColours(plot) > 20, "force plot blank");
        // The GL content in the grab is what the view renders (not the background of the dock).
        const QImage direct = w.slaveView()->grabImage().convertToFormat(QImage::Format_RGB32);
        QCOMPARE(slave.size(), direct.size());
        int differing = 0;
        const QImage inWindow = slave.convertToFormat(QImage::Format_RGB32);
        for (int y = 0; y < direct.height(); y += 2) {
            for (int x = 0; x < direct.width(); x += 2) {
                if (qGray(direct.pixel(x, y)) / 8 != qGray(inWindow.pixel(x, y)) / 8) ++differing;
            }
        }
        QVERIFY2(differing < direct.width() * direct.height() / 4 / 50,
                 qPrintable(QStringLiteral("%1 pixels differ").arg(differing)));
        QVERIFY(w.forcePlot()->lastForcePointCount() > 0);
        QVERIFY(w.forcePlot()->markerCount() >= 1); // the skin puncture
        QVERIFY(w.statusPanel()->stateLabel()->text().contains(StatusPanel::stateName(SupervisorState::Insert)));
    }

    void shortcutsAndEmergencyStops()
    {
        MainWindow w(ConsoleGeometry{}, nullptr, false);
        w.show();
        QVERIFY(QTest::qWaitForWindowExposed(&w));
        w.activateWindow();
        QVERIFY(QTest::qWaitForWindowActive(&w));
        QSignalSpy estop(&w, &MainWindow::emergencyStopRequested);
        QSignalSpy engage(&w, &MainWindow::engageRequested);
        QSignalSpy clutch(&w, &MainWindow::clutchRequested);
        QSignalSpy next(&w, &MainWindow::nextStepRequested);

        ConsoleViewState s;
        s.procedure.enabledActions = 0; // nothing allowed: the keys must not ask
        w.setViewState(s);
        QTest::keyClick(&w, Qt::Key_Space);
        QTest::keyClick(&w, Qt::Key_C);
        QCOMPARE(engage.count(), 0);
        QCOMPARE(clutch.count(), 0);

        s.procedure.enabledActions = kActionEngage | kActionClutch | kActionNextStep;
        w.setViewState(s);
        QTest::keyClick(&w, Qt::Key_Space);
        QTest::keyClick(&w, Qt::Key_C);
        QTest::keyClick(&w, Qt::Key_N);
        QCOMPARE(engage.count(), 1);
        QCOMPARE(engage.at(0).at(0).toBool(), true);
        QCOMPARE(clutch.count(), 1);
        QCOMPARE(next.count(), 1);

        // Escape always, whatever is allowed; both buttons too.
        s.procedure.enabledActions = 0;
        w.setViewState(s);
        QTest::keyClick(&w, Qt::Key_Escape);
        QCOMPARE(estop.count(), 1);
        QTest::mouseClick(w.statusBarEmergencyStop(), Qt::LeftButton);
        QTest::mouseClick(w.statusPanel()->emergencyStopButton(), Qt::LeftButton);
        QCOMPARE(estop.count(), 3);
        // A focused target box, a focused button, a key held down (auto-repeat): one stop per press.
        s.procedure.enabledActions = kActionSetTarget;
        w.setViewState(s);
        QDoubleSpinBox* box = w.procedurePanel()->targetEditors()[2];
        box->setFocus();
        QTRY_VERIFY(box->hasFocus());
        QTest::keyClick(box, Qt::Key_Escape);
        QCOMPARE(estop.count(), 4);
        QTest::keyClick(w.procedurePanel()->setTargetButton(), Qt::Key_Escape);
        QCOMPARE(estop.count(), 5);
        QKeyEvent repeat(QEvent::KeyPress, Qt::Key_Escape, Qt::NoModifier, QString(), true);
        QApplication::sendEvent(box, &repeat);
        QCOMPARE(estop.count(), 5);
        QVERIFY(w.statusBarEmergencyStop()->isVisible());
        QVERIFY(!(w.statusDock()->features() & QDockWidget::DockWidgetClosable));
    }

    void layoutIsSavedAndRestored()
    {
        {
            MainWindow w(ConsoleGeometry{}, nullptr, false);
            w.resize(1200, 760);
            w.show();
            QVERIFY(QTest::qWaitForWindowExposed(&w));
            w.masterDock()->hide();
            w.statusDock()->hide(); // a saved layout must not hide the emergency stop
            w.removeDockWidget(w.forceDock());
            w.addDockWidget(Qt::TopDockWidgetArea, w.forceDock());
            w.forceDock()->show();
            w.setSmoothEdges(true);
            w.saveLayout();
        }
        MainWindow restored(ConsoleGeometry{}, nullptr, true);
        restored.show();
        QVERIFY(QTest::qWaitForWindowExposed(&restored));
        QVERIFY(restored.masterDock()->isHidden());
        QCOMPARE(restored.dockWidgetArea(restored.forceDock()), Qt::TopDockWidgetArea);
        QVERIFY(!restored.statusDock()->isHidden());
        QVERIFY(restored.smoothEdges());
        restored.resetLayout();
        QVERIFY(!restored.masterDock()->isHidden());
        QCOMPARE(restored.dockWidgetArea(restored.forceDock()), Qt::BottomDockWidgetArea);
    }

    void simulatorDockShowsItsHintAndComesBackOnReset()
    {
        MainWindow w(ConsoleGeometry{}, nullptr, false);
        w.resize(1280, 800);
        auto* hand = new VirtualMasterDock(0.130, &w, &w);
        w.addSimulatorDock(hand, Qt::LeftDockWidgetArea);
        w.show();
        QVERIFY(QTest::qWaitForWindowExposed(&w));
        QCOMPARE(w.height(), 800);
        // Every line of the key hint inside the dock (it used to be cut at this height).
        const auto hintShownWhole = [&] {
            QLabel* hint = hand->keyHint();
            // The text's height laid out at the label's width (wrapped or not).
            const QRect need =
                QFontMetrics(hint->font())
                    .boundingRect(QRect(0, 0, hint->contentsRect().width(), 100000), Qt::TextWordWrap, hint->text());
            const QRect inDock(hint->mapTo(hand, QPoint(0, 0)), hint->size());
            return hint->isVisible() && hint->height() >= need.height() && hand->rect().contains(inDock) &&
                   w.rect().contains(QRect(hand->mapTo(&w, QPoint(0, 0)), hand->size()));
        };
        QTRY_VERIFY(hintShownWhole());
        QCOMPARE(int(w.dockWidgetArea(hand)), int(Qt::LeftDockWidgetArea));
        // Listed in the View menu.
        bool listed = false;
        for (QAction* a : w.menuBar()->actions())
            if (a->menu() && a->menu()->actions().contains(hand->toggleViewAction())) listed = true;
        QVERIFY(listed);

        // Moved, floated and closed: View > Reset layout puts it back where it belongs.
        w.addDockWidget(Qt::RightDockWidgetArea, hand);
        hand->setFloating(true);
        hand->hide();
        w.resetLayout();
        QTRY_VERIFY(hand->isVisible());
        QVERIFY(!hand->isFloating());
        QCOMPARE(int(w.dockWidgetArea(hand)), int(Qt::LeftDockWidgetArea));
        QTRY_VERIFY(hintShownWhole());
        // The clinician role does not hide it (it is the simulated rig's hand, not an engineer panel).
        w.setRole(ConsoleRole::Clinician);
        QVERIFY(hand->isVisible());
    }

    void visibleChangeThresholds()
    {
        SlaveViewState a;
        SlaveViewState b = a;
        b.mu.x() += kVisibleAngle * 0.5;
        b.needleDepth += kVisibleLength * 0.5;
        b.legLength[2] += kVisibleLength * 0.5;
        QVERIFY(!visiblyDifferent(a, b)); // sub-pixel everywhere
        b.mu.x() += kVisibleAngle;
        QVERIFY(visiblyDifferent(a, b));
        b = a;
        b.legLength[3] += kVisibleLength * 2;
        QVERIFY(visiblyDifferent(a, b));
        b = a;
        b.legLimitMask = 1; // discrete: at once
        QVERIFY(visiblyDifferent(a, b));
        MasterViewState m;
        MasterViewState n = m;
        n.phi[1] += kVisibleAngle * 0.5;
        n.handlePosition += kVisibleLength * 0.5;
        QVERIFY(!visiblyDifferent(m, n));
        n.handlePosition += kVisibleLength;
        QVERIFY(visiblyDifferent(m, n));
        n = m;
        n.state = MasterHandleState::Held;
        QVERIFY(visiblyDifferent(m, n));
    }

    void viewsRenderOnlyOnChange()
    {
        MainWindow w(ConsoleGeometry{}, nullptr, false);
        w.resize(1280, 800);
        w.show();
        QVERIFY(QTest::qWaitForWindowExposed(&w));
        const ConsoleViewState s = demoStateAt(5.0, w);
        w.setViewState(s);
        QTRY_VERIFY_WITH_TIMEOUT(w.slaveView()->frameCount() > 0 && w.masterView()->frameCount() > 0, 10000);
        // Pending texts (shown at most every 100 ms) settle; then the state stays put.
        for (int i = 0; i < 8; ++i) {
            QTest::qWait(40);
            w.setViewState(s);
        }
        QApplication::processEvents();
        const std::uint64_t slave0 = w.slaveView()->frameCount();
        const std::uint64_t master0 = w.masterView()->frameCount();
        // Polled at display rate with the same state, and with jitter far below a pixel; the whole
        // window repaints as well (the views show their last frame).
        for (int i = 0; i < 20; ++i) {
            ConsoleViewState j = s;
            const double sign = i % 2 ? 1.0 : -1.0;
            j.master.mu.x() += sign * kVisibleAngle * 0.3;
            j.slave.mu.y() += sign * kVisibleAngle * 0.3;
            w.setViewState(i % 3 ? j : s);
            w.update();
            QTest::qWait(33);
        }
        QCOMPARE(w.slaveView()->frameCount(), slave0);
        QCOMPARE(w.masterView()->frameCount(), master0);
        QVERIFY(distinctColours(w.grab().toImage()) > 300); // still drawn in the window
        // A pose moved by more than a pixel renders again: the master alone first.
        ConsoleViewState moved = s;
        moved.master.mu.y() += 0.5 * 3.14159265358979323846 / 180.0;
        w.setViewState(moved);
        QTRY_VERIFY_WITH_TIMEOUT(w.masterView()->frameCount() > master0, 5000);
        QApplication::processEvents();
        QCOMPARE(w.slaveView()->frameCount(), slave0);
        moved.slave.legLength[0] += 0.2e-3;
        moved.slave.mu.x() += 0.5 * 3.14159265358979323846 / 180.0;
        w.setViewState(moved);
        QTRY_VERIFY_WITH_TIMEOUT(w.slaveView()->frameCount() > slave0, 5000);
    }

    void floatedViewKeepsRendering()
    {
        MainWindow w(ConsoleGeometry{}, nullptr, false);
        w.show();
        QVERIFY(QTest::qWaitForWindowExposed(&w));
        w.setViewState(demoStateAt(5.0, w));
        QTRY_VERIFY_WITH_TIMEOUT(w.masterView()->frameCount() > 0, 10000);
        const int before = distinctColours(w.masterView()->grabImage());
        w.masterDock()->setFloating(true);
        w.masterDock()->resize(420, 360);
        QVERIFY(QTest::qWaitForWindowExposed(w.masterDock()));
        const std::uint64_t frames = w.masterView()->frameCount();
        w.masterView()->requestRender();
        QTRY_VERIFY_WITH_TIMEOUT(w.masterView()->frameCount() > frames, 10000);
        const int after = distinctColours(w.masterView()->grabImage());
        QVERIFY2(before > 100 && after > 100, qPrintable(QStringLiteral("%1 -> %2").arg(before).arg(after)));
        w.masterDock()->setFloating(false);
        w.masterView()->requestRender();
        QVERIFY(distinctColours(w.masterView()->grabImage()) > 100);
    }
};

int main(int argc, char** argv)
{
    setDefaultSurfaceFormat();
    QApplication app(argc, argv);
    TestUiGlMainWindow test;
    QTEST_SET_MAIN_SOURCE_PATH
    return QTest::qExec(&test, argc, argv);
}
#include "tst_ui_gl_main_window.moc"
