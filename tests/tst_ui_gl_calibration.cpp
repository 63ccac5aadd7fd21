// The engineer role and the calibration panel in the console's window under Xvfb (label gl):
// a clinician cannot open the calibration dock, the engineer (PIN) can; a confirmed save is
// applied through ConsoleRuntime::restart while Ready, and refused while engaged (the file
// stays saved and the panel applies it once the robot is Ready again); zeroing and tare act on
// the running stack.
#include "app/console/console_controller.hpp"
#include "app/window/calibration_panel.hpp"
#include "app/window/console_runtime.hpp"
#include "app/window/engineer_access.hpp"
#include "core/config/config_file.hpp"
#include "support/test_support.hpp"
#include "ui/main_window.hpp"
#include "ui/surface_format.hpp"

#include <QAction>
#include <QApplication>
#include <QDir>
#include <QDockWidget>
#include <QFileInfo>
#include <QLabel>
#include <QLineEdit>
#include <QMenu>
#include <QProcess>
#include <QPushButton>
#include <QSettings>
#include <QSignalSpy>
#include <QStandardPaths>
#include <QTemporaryDir>
#include <QtTest>
#include <fstream>

using namespace ns;
using namespace ns::ui;
using namespace ns::app;

namespace {

Json defaultConfig()
{
    return parseJsonText(test::readFile(test::resourcePath("config/default-rig.json")), "default-rig.json").value();
}

std::string writeConfig(const QTemporaryDir& dir, const Json& config)
{
    const std::string path = dir.filePath("rig.json").toStdString();
    std::ofstream(path) << config.dump(2);
    return path;
}

void type(CalibrationPanel& panel, const char* field, const char* text)
{
    QLineEdit* e = panel.editor(field);
    QVERIFY2(e, field);
    e->setText(QString::fromLatin1(text));
    panel.stageFromEditor(QString::fromLatin1(field));
}

} // namespace

class TestUiGlCalibration : public QObject {
    Q_OBJECT
private slots:
    void initTestCase()
    {
        QStandardPaths::setTestModeEnabled(true);
        QSettings(QStringLiteral("NeedleSteer"), QStringLiteral("console")).clear();
    }

    void clinicianCannotOpenEngineerCan()
    {
        QTemporaryDir dir;
        const Json config = defaultConfig();
        MainWindow window(ConsoleGeometry{}, nullptr, false);
        EngineerAccess access(window, config, writeConfig(dir, config), "tester");
        window.show();
        QVERIFY(QTest::qWaitForWindowExposed(&window));
        QDockWidget* dock = access.calibrationDock();
        QCOMPARE(int(window.role()), int(ConsoleRole::Clinician));
        QVERIFY(!dock->isVisible());
        QVERIFY(!dock->toggleViewAction()->isEnabled());
        dock->toggleViewAction()->trigger(); // a disabled action does nothing
        QVERIFY(!dock->isVisible());
        window.resetLayout(); // nor does a layout reset show it
        QVERIFY(!dock->isVisible());
        QVERIFY(access.loginAction()->isEnabled());
        QVERIFY(!access.logoutAction()->isEnabled());
        QVERIFY(window.engineerMenu()->isEnabled()); // for the login

        // A wrong PIN: still the clinician, with a visible note.
        QVERIFY(!access.logIn(std::string("1357")));
        QCOMPARE(int(window.role()), int(ConsoleRole::Clinician));
        QVERIFY(!dock->isVisible());
        QVERIFY(access.noteLabel()->isVisible());
        QVERIFY(access.noteLabel()->text().contains(QStringLiteral("refused")));

        // The shipped PIN: the engineer sees the panel.
        QVERIFY(access.logIn(std::string("2468")));
        QCOMPARE(int(window.role()), int(ConsoleRole::Engineer));
        QVERIFY(dock->isVisible());
        QVERIFY(dock->toggleViewAction()->isEnabled());
        QVERIFY(access.logoutAction()->isEnabled());
        QVERIFY(!access.loginAction()->isEnabled());
        dock->toggleViewAction()->trigger();
        QVERIFY(!dock->isVisible());
        dock->toggleViewAction()->trigger();
        QVERIFY(dock->isVisible());

        access.backToClinician();
        QCOMPARE(int(window.role()), int(ConsoleRole::Clinician));
        QVERIFY(!dock->isVisible());
        QVERIFY(!dock->toggleViewAction()->isEnabled());
    }

    void threeWrongPinsAndNoEntry()
    {
        QTemporaryDir dir;
        const Json config = defaultConfig();
        MainWindow window(ConsoleGeometry{}, nullptr, false);
        EngineerAccess access(window, config, writeConfig(dir, config), "tester");
        for (int i = 0; i < 3; ++i)
            QVERIFY(!access.logIn(std::string("0000")));
        QVERIFY(access.login().locked());
        QVERIFY(!access.loginAction()->isEnabled());
        QVERIFY(!access.logIn(std::string("2468"))); // locked for this session
        QVERIFY(access.noteLabel()->text().contains(QStringLiteral("clinician")));
        QCOMPARE(int(window.role()), int(ConsoleRole::Clinician));

        Json none = config;
        none.erase("engineer");
        MainWindow window2(ConsoleGeometry{}, nullptr, false);
        EngineerAccess access2(window2, none, writeConfig(dir, none), "tester");
        QVERIFY(!access2.loginAction()->isEnabled());
        QVERIFY(!access2.logIn(std::string("2468")));
        QVERIFY(access2.note().find("no engineer entry") != std::string::npos);
        QCOMPARE(int(window2.role()), int(ConsoleRole::Clinician));
    }

    void consoleRoleOptions()
    {
        // needlesteer-console sits next to the CLI in the build tree.
        const QString console =
            QFileInfo(QStringLiteral(NEEDLESTEER_CLI)).dir().filePath(QStringLiteral("needlesteer-console"));
        if (!QFileInfo::exists(console)) QSKIP("needlesteer-console is not built");
        QTemporaryDir dir;
        const auto run = [&](const QStringList& args, const QByteArray& envPin = {}) {
            QProcess p;
            QProcessEnvironment env = QProcessEnvironment::systemEnvironment();
            env.remove(QStringLiteral("NEEDLESTEER_ENGINEER_PIN"));
            if (!envPin.isEmpty()) env.insert(QStringLiteral("NEEDLESTEER_ENGINEER_PIN"), QString::fromLatin1(envPin));
            p.setProcessEnvironment(env);
            p.start(console, args + QStringList{QStringLiteral("--quit-after"), QStringLiteral("0.5"),
                                                QStringLiteral("--default-layout")});
            p.waitForFinished(60000);
            return std::make_pair(p.exitCode(), QString::fromLocal8Bit(p.readAllStandardError()));
        };
        const QString pinFile = dir.filePath(QStringLiteral("pin.txt"));
        QFile f(pinFile);
        QVERIFY(f.open(QIODevice::WriteOnly));
        f.write("1111\n");
        f.close();
        auto [code, err] =
            run({QStringLiteral("--role"), QStringLiteral("engineer"), QStringLiteral("--pin-file"), pinFile});
        QCOMPARE(code, 0);
        QVERIFY2(err.contains(QStringLiteral("engineer PIN given to the console was refused")), qPrintable(err));
        std::tie(code, err) = run({QStringLiteral("--role"), QStringLiteral("engineer")}, "2468");
        QCOMPARE(code, 0);
        QVERIFY2(!err.contains(QStringLiteral("refused")), qPrintable(err));
        std::tie(code, err) = run({QStringLiteral("--role"), QStringLiteral("nurse")});
        QCOMPARE(code, 2);
        QVERIFY(err.contains(QStringLiteral("unknown --role")));
    }

    void applyThroughRestart()
    {
        QTemporaryDir dir;
        const Json config = defaultConfig();
        const std::string path = writeConfig(dir, config);
        MainWindow window(ConsoleGeometry{}, nullptr, false);
        ConsoleRuntimeOptions ro;
        ro.realTimeScheduling = false;
        ConsoleRuntime runtime(window, ro);
        QVERIFY2(runtime.start(config), runtime.error().c_str());
        EngineerAccess access(window, config, path, "tester");
        access.setRuntime(&runtime);
        window.show();
        QVERIFY(QTest::qWaitForWindowExposed(&window));
        QVERIFY(access.logIn(std::string("2468")));
        CalibrationPanel& panel = *access.calibrationPanel();
        panel.setConfirmer([](const std::vector<ConfigChange>&) { return true; });
        QSignalSpy applied(&panel, &CalibrationPanel::applied);
        QSignalSpy started(&runtime, &ConsoleRuntime::started);
        QTRY_VERIFY_WITH_TIMEOUT(runtime.controller()->snapshot().state == SafetyState::Ready, 5000);

        // Tare through the controller, the result shown.
        QVERIFY(panel.tareButton()->isEnabled());
        panel.tareForceSensor();
        QTRY_VERIFY_WITH_TIMEOUT(runtime.controller()->lastOperatorMessage() == "force sensor tare", 3000);
        QTRY_VERIFY_WITH_TIMEOUT(panel.forceLabel()->text().contains(QStringLiteral("force sensor tare")), 3000);

        // Zeroing at home on a calibrated rig: offsets stay within the encoders' resolution.
        QVERIFY(panel.zeroEncodersAtHome());
        for (int m = 0; m < 4; ++m) {
            const std::string field = "master.chains[" + std::to_string(m) + "].encoder_offset_deg";
            const auto v = panel.model().stagedValue(field);
            QVERIFY2(!v || std::abs(v->get<double>()) < 0.01, field.c_str());
        }
        panel.discardChanges();

        // Ready: the save is applied through restart.
        type(panel, "force.scale", "0.8");
        QVERIFY(panel.reviewAndSave());
        QCOMPARE(applied.count(), 1);
        QCOMPARE(started.count(), 1);
        QVERIFY(runtime.running());
        QCOMPARE(runtime.config()["force"]["scale"].get<double>(), 0.8);
        QVERIFY(!panel.applyPending());
        QVERIFY(panel.statusLabel()->text().contains(QStringLiteral("applied")));
        QCOMPARE(parseJsonText(test::readFile(path), path).value()["force"]["scale"].get<double>(), 0.8);

        // Engaged: the restart is refused, the file stays saved, nothing is lost.
        ConsoleController* c = runtime.controller();
        QTRY_VERIFY_WITH_TIMEOUT(c->snapshot().state == SafetyState::Ready, 5000);
        c->setTarget(0, 0, -0.040);
        QTRY_VERIFY_WITH_TIMEOUT(c->snapshot().targetSet, 3000); // on the home axis: aligned already
        c->engage(true);
        QTRY_VERIFY_WITH_TIMEOUT(isEngaged(c->snapshot().state), 3000);
        QVERIFY(!panel.zeroButton()->isEnabled() || !panel.zeroEncodersAtHome());
        type(panel, "teleop.orientation_scale", "2.5");
        QVERIFY(panel.reviewAndSave());
        QCOMPARE(applied.count(), 1);
        QVERIFY(panel.applyPending());
        QVERIFY2(panel.statusLabel()->text().contains(QStringLiteral("engaged")),
                 qPrintable(panel.statusLabel()->text()));
        QVERIFY(panel.statusLabel()->text().contains(QStringLiteral("not applied")));
        QCOMPARE(runtime.config()["teleop"]["orientation_scale"].get<double>(), 2.0); // the stack runs on
        QCOMPARE(runtime.controller(), c);
        QCOMPARE(parseJsonText(test::readFile(path), path).value()["teleop"]["orientation_scale"].get<double>(), 2.5);
        QVERIFY(test::readFile(auditLogPathFor(path)).find("teleop.orientation_scale") != std::string::npos);

        // Disengaged (Ready again): the panel applies the saved configuration.
        c->engage(false);
        QTRY_VERIFY_WITH_TIMEOUT(applied.count() == 2, 5000);
        QVERIFY(!panel.applyPending());
        QCOMPARE(runtime.config()["teleop"]["orientation_scale"].get<double>(), 2.5);
        QCOMPARE(runtime.config()["force"]["scale"].get<double>(), 0.8);
        QTRY_VERIFY_WITH_TIMEOUT(runtime.controller()->snapshot().state == SafetyState::Ready, 5000);
        runtime.stop();
    }
};

int main(int argc, char** argv)
{
    setDefaultSurfaceFormat();
    QApplication app(argc, argv);
    TestUiGlCalibration test;
    QTEST_SET_MAIN_SOURCE_PATH
    return QTest::qExec(&test, argc, argv);
}
#include "tst_ui_gl_calibration.moc"
