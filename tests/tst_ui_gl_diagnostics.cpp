// The console's hardware backend end to end under Xvfb (label gl): ConsoleRuntime with
// --can loopback boots the rig of a `needlesteer rig-sim` child process over the loopback
// buses, runs the real-time loop against it and feeds the diagnostics dock (an engineer dock):
// frames flowing in the monitor, bus counters and measured load in the panel and in the status
// panel's bus section, a trace started and stopped from the panel that reads back as candump.
// No virtual-master dock on real buses; SocketCAN errors and a wrong interface count are
// refused with their reason. NEEDLESTEER_SCREENSHOT=FILE saves a picture of the window.
#include "app/console/console_controller.hpp"
#include "app/window/console_runtime.hpp"
#include "hardware/can/candump_log.hpp"
#include "hardware/rig/rig_stack.hpp"
#include "support/rig_sim_process.hpp"
#include "support/test_support.hpp"
#include "ui/diagnostics_panel.hpp"
#include "ui/main_window.hpp"
#include "ui/surface_format.hpp"
#include "ui/virtual_master_dock.hpp"

#include <QApplication>
#include <QDockWidget>
#include <QTabWidget>
#include <QTableView>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QtTest>

using namespace ns;
using namespace ns::ui;
using namespace ns::app;

namespace {

Json loadDefaultConfig()
{
    return parseJsonText(test::readFile(test::resourcePath("config/default-rig.json")), "default").value();
}

} // namespace

class TestUiGlDiagnostics : public QObject {
    Q_OBJECT
private slots:
    void refusesBusesItCannotOpen()
    {
        MainWindow window(ConsoleGeometry{}, nullptr, false); // the views' defaults: not under test
        ConsoleRuntimeOptions o;
        o.canInterfaces = splitInterfaces("can0");
        ConsoleRuntime wrongCount(window, o);
        QVERIFY(!wrongCount.start(loadDefaultConfig()));
        QVERIFY2(wrongCount.error().find("2 bus(es) (master, slave)") != std::string::npos, wrongCount.error().c_str());
        o.canInterfaces = splitInterfaces("nscan0,nscan1");
        QCOMPARE(o.canInterfaces.size(), std::size_t(2));
        ConsoleRuntime missing(window, o);
        QVERIFY(!missing.start(loadDefaultConfig()));
        // This host's kernel has no CAN (EAFNOSUPPORT); one with SocketCAN has no nscan0 (ENODEV).
        QVERIFY2(missing.error().rfind("bus master: ", 0) == 0, missing.error().c_str());
        QVERIFY2(missing.error().find("SocketCAN") != std::string::npos ||
                     missing.error().find("'nscan0' not found") != std::string::npos,
                 missing.error().c_str());
        QVERIFY(!missing.running());
        QVERIFY(missing.loop() == nullptr);
    }

    void loopbackBackendAgainstRigSim()
    {
        QTemporaryDir dir;
        QVERIFY(dir.isValid());
        test::RigSimProcess rigSim(dir.path());
        QVERIFY(rigSim.ready());

        const Json config = loadDefaultConfig();
        MainWindow window(ConsoleGeometry{}, nullptr, false);
        window.resize(1280, 800);
        ConsoleRuntimeOptions o;
        o.canInterfaces = {"loopback"};
        o.busDirectory = dir.path().toStdString();
        ConsoleRuntime runtime(window, o);
        QVERIFY2(runtime.start(config), runtime.error().c_str());
        QVERIFY(runtime.simStack() == nullptr);
        QVERIFY(runtime.virtualMaster() == nullptr); // the real master is the operator's hand
        QVERIFY(runtime.rigStack() != nullptr);
        QVERIFY(runtime.controller()->viewState().status.backend.find("loopback") != std::string::npos);
        DiagnosticsPanel* panel = runtime.diagnostics();
        QVERIFY(panel);
        auto* dock = qobject_cast<QDockWidget*>(panel->parentWidget());
        QVERIFY(dock);
        // Clinician by default: the engineer dock is hidden; the engineer sees it.
        window.show();
        QVERIFY(QTest::qWaitForWindowExposed(&window));
        QVERIFY(!dock->isVisible());
        window.setRole(ConsoleRole::Engineer);
        dock->show();
        dock->raise();
        QVERIFY(dock->isVisible());

        ConsoleController* controller = runtime.controller();
        QTRY_VERIFY_WITH_TIMEOUT(
            controller->snapshot().rig.busCount == 2 && controller->snapshot().rig.buses[0].load > 0, 5000);
        QTRY_VERIFY_WITH_TIMEOUT(panel->monitor().find(0, 0x080, true) >= 0, 5000);
        QTRY_VERIFY_WITH_TIMEOUT(panel->monitor().find(1, 0x191, false) >= 0, 5000); // a TPDO from rig-sim
        QTRY_COMPARE_WITH_TIMEOUT(panel->busTable()->rowCount(), 2, 3000);
        QTRY_VERIFY_WITH_TIMEOUT(controller->viewState().status.buses.size() == 2, 3000);
        QCOMPARE(controller->viewState().status.buses[0].name, std::string("master"));

        // A trace from the panel, at run time.
        const QString trace = dir.filePath(QStringLiteral("console.log"));
        QVERIFY2(panel->startTrace(trace), qPrintable(panel->traceError()));
        QTRY_VERIFY_WITH_TIMEOUT(runtime.rigStack()->traceStatus().written > 2000, 5000);
        panel->stopTrace();
        const rig::TraceStatus ts = runtime.rigStack()->traceStatus();
        QVERIFY(!ts.armed);
        QCOMPARE(ts.files.size(), std::size_t(2));
        const auto master = ns::test::readTrace(ts.files[0]);
        const auto slave = ns::test::readTrace(ts.files[1]);
        QCOMPARE(std::uint64_t(master.size() + slave.size()), ts.written);
        QCOMPARE(master.front().interface, std::string("vcan-master"));
        bool rx = false, tx = false;
        for (const auto& r : slave) {
            rx = rx || r.direction == can::TraceDirection::Rx;
            tx = tx || r.direction == can::TraceDirection::Tx;
        }
        QVERIFY(rx && tx);

        if (const QByteArray shot = qgetenv("NEEDLESTEER_SCREENSHOT"); !shot.isEmpty()) {
            QTest::qWait(1500);
            QVERIFY(window.grab().toImage().save(QString::fromLocal8Bit(shot)));
            // Each tab of the panel alone, next to it: FILE.tab1.png ...
            auto* tabs = panel->findChild<QTabWidget*>();
            for (int i = 0; tabs && i < tabs->count(); ++i) {
                tabs->setCurrentIndex(i);
                QTest::qWait(100);
                panel->resize(900, 520);
                QVERIFY(
                    panel->grab().toImage().save(QString::fromLocal8Bit(shot) + QStringLiteral(".tab%1.png").arg(i)));
            }
        }
        runtime.stop();
        QVERIFY(!runtime.running());
        QVERIFY(panel->stack() == nullptr);
    }
};

int main(int argc, char** argv)
{
    setDefaultSurfaceFormat();
    QApplication app(argc, argv);
    TestUiGlDiagnostics t;
    return QTest::qExec(&t, argc, argv);
}
#include "tst_ui_gl_diagnostics.moc"
