// needlesteer-console: the GUI entry point.
//   --config FILE         rig configuration (default: the shipped default-rig.json)
//   (default)             the real control loop (1 kHz, real time) on the simulated rig, with a
//                         virtual-master dock (sliders, arrow keys, PgUp/PgDn) as the operator's hand
//   --can IFACE[,IFACE2]  the real rig over SocketCAN, one interface per configured bus in order;
//                         --can loopback: loopback buses to a `needlesteer rig-sim` process
//   --bus-dir DIR         where the loopback buses live (default $NEEDLESTEER_BUS_DIR or /tmp)
//   --trace FILE          candump log of every console frame (bus 0: FILE, others FILE.BUS.ext);
//                         the diagnostics dock starts and stops traces at run time too
//   --script NAME         drive the simulated operator and the buttons by script: align-insert
//                         (set an off-axis target, engage, aim, lock orientation, insert to it)
//   --demo                animate the views with a synthetic procedure (no rig)
//   --demo-time SECONDS   start the demo at this point of its script
//   --screenshot FILE     save a picture of the whole window (GL views included) ...
//   --quit-after SECONDS  ... and quit after this long
//   --measure-fps SECONDS render as fast as possible for this long and print frames per second: on the
//                         real loop and simulated rig by default (with --script the operator moves),
//                         on the synthetic procedure with --demo; prints the loop's timing as well
//   --smooth              antialias the 3D views (FXAA; costly with software OpenGL)
//   --default-layout      ignore the window layout saved by the last session
//   --role ROLE           clinician (default) or engineer (asks the engineer PIN; 3 wrong PINs: clinician)
//   --pin-file FILE       the engineer PIN from the file's first line instead of the dialog (tests,
//                         screenshots; also $NEEDLESTEER_ENGINEER_PIN)
//   --operator NAME       who is at the console, for the calibration audit log (default $USER)
//   --session FILE        record the run into FILE (default: a new file named by the UTC start time
//                         in $XDG_DATA_HOME/needlesteer/sessions, ~/.local/share/... without it)
//   --no-record           do not record the run
//   --replay FILE         replay a recorded session (no rig): play, pause, seek, speed, events
//   --replay-at SECONDS   start the replay at this time of the session ...
//   --replay-speed X      ... at this speed (0.25 to 8; default 1)
#include "core/config/config_file.hpp"
#include "core/config/config_paths.hpp"
#include "core/config/json_reader.hpp"
#include "core/kinematics/master_kinematics.hpp"
#include "core/session/session_error.hpp"
#include "hardware/sim/sim_stack.hpp"
#include "ui/accessible_label.hpp"
#include "ui/console_controller.hpp"
#include "ui/console_runtime.hpp"
#include "ui/demo_scenario.hpp"
#include "ui/engineer_access.hpp"
#include "ui/force_plot.hpp"
#include "ui/main_window.hpp"
#include "ui/replay_bar.hpp"
#include "ui/replay_controller.hpp"
#include "ui/replay_panel.hpp"
#include "ui/session_recording.hpp"
#include "ui/surface_format.hpp"
#include "ui/virtual_master_dock.hpp"
#include "ui/vtk_view.hpp"

#include <QApplication>
#include <QCommandLineParser>
#include <QDockWidget>
#include <QElapsedTimer>
#include <QFileDialog>
#include <QImage>
#include <QInputDialog>
#include <QMessageBox>
#include <QPainter>
#include <QTimer>
#include <QToolBar>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <sys/resource.h>
#include <vector>

namespace {

std::string defaultConfigPath()
{
    return ns::defaultRigConfigPath();
}

ns::Json loadConfig(const std::string& path)
{
    return ns::parseJsonText(ns::readConfigText(path), path);
}

ns::ui::ConsoleGeometry loadGeometry(const ns::Json& json)
{
    const ns::JsonReader root(json, "");
    ns::ui::ConsoleGeometry g;
    g.master = ns::MasterGeometry::fromJson(root.object("master"));
    g.slave = ns::SlaveGeometry::fromJson(root.object("slave"));
    g.phantom = ns::sim::PhantomParams::fromJson(root.object("phantom"));
    return g;
}

/// The window with its GL views: grab() composes the QOpenGLWidgets' framebuffers as well.
QImage grabWindow(ns::ui::MainWindow& w)
{
    return w.grab().toImage();
}

} // namespace

int main(int argc, char** argv)
{
    ns::ui::setDefaultSurfaceFormat();
    // Qt's X11 session management takes "-session ID" (and "--session") from the arguments:
    // ours is read here, before QApplication sees it.
    std::string sessionFile;
    std::vector<char*> qtArgs;
    for (int i = 0; i < argc; ++i) {
        const std::string a = argv[i];
        if ((a == "--session" || a == "-session") && i + 1 < argc) {
            sessionFile = argv[++i];
        } else if (a.rfind("--session=", 0) == 0) {
            sessionFile = a.substr(10);
        } else {
            qtArgs.push_back(argv[i]);
        }
    }
    int qtArgc = static_cast<int>(qtArgs.size());
    qtArgs.push_back(nullptr);
    QApplication app(qtArgc, qtArgs.data());
    ns::ui::installAccessibleLabels(); // labels read by screen readers (name and text)
    QApplication::setApplicationName(QStringLiteral("needlesteer-console"));
    QApplication::setOrganizationName(QStringLiteral("NeedleSteer"));

    QCommandLineParser parser;
    parser.setApplicationDescription(QApplication::translate("main", "NeedleSteer operator console"));
    parser.addHelpOption();
    const QCommandLineOption config(QStringLiteral("config"),
                                    QApplication::translate("main", "Rig configuration file."), QStringLiteral("FILE"));
    const QCommandLineOption demo(QStringLiteral("demo"),
                                  QApplication::translate("main", "Animate the views with a synthetic procedure."));
    const QCommandLineOption demoTime(QStringLiteral("demo-time"),
                                      QApplication::translate("main", "Start the demo at this time (s)."),
                                      QStringLiteral("SECONDS"), QStringLiteral("0"));
    const QCommandLineOption screenshot(QStringLiteral("screenshot"),
                                        QApplication::translate("main", "Save a picture of the window on quitting."),
                                        QStringLiteral("FILE"));
    const QCommandLineOption quitAfter(QStringLiteral("quit-after"),
                                       QApplication::translate("main", "Quit after this many seconds."),
                                       QStringLiteral("SECONDS"));
    const QCommandLineOption measureFps(
        QStringLiteral("measure-fps"),
        QApplication::translate("main", "Render both views and the plot as fast as possible and print the rate."),
        QStringLiteral("SECONDS"));
    const QCommandLineOption noLayout(QStringLiteral("default-layout"),
                                      QApplication::translate("main", "Ignore the saved window layout."));
    const QCommandLineOption smooth(QStringLiteral("smooth"),
                                    QApplication::translate("main", "Antialias the 3D views (FXAA)."));
    const QCommandLineOption script(
        QStringLiteral("script"),
        QApplication::translate("main", "Scripted operator on the simulated rig: align-insert."),
        QStringLiteral("NAME"));
    // Roles (the engineer PIN is checked against the configuration's "engineer" entry).
    const QCommandLineOption roleOption(QStringLiteral("role"),
                                        QApplication::translate("main", "Console role: clinician or engineer."),
                                        QStringLiteral("ROLE"), QStringLiteral("clinician"));
    const QCommandLineOption pinFile(
        QStringLiteral("pin-file"),
        QApplication::translate("main", "Engineer PIN from this file instead of the dialog (tests, screenshots)."),
        QStringLiteral("FILE"));
    const QCommandLineOption operatorName(
        QStringLiteral("operator"), QApplication::translate("main", "Who is at the console (calibration audit log)."),
        QStringLiteral("NAME"));
    parser.addOptions({roleOption, pinFile, operatorName});
    const QCommandLineOption can(
        QStringLiteral("can"),
        QApplication::translate("main", "Real buses: SocketCAN interfaces, one per configured bus (comma-separated), "
                                        "or 'loopback' for a needlesteer rig-sim process."),
        QStringLiteral("IFACE[,IFACE2]"));
    const QCommandLineOption busDir(QStringLiteral("bus-dir"),
                                    QApplication::translate("main", "Directory of the loopback buses."),
                                    QStringLiteral("DIR"));
    const QCommandLineOption trace(QStringLiteral("trace"),
                                   QApplication::translate("main", "candump log of every console frame."),
                                   QStringLiteral("FILE"));
    parser.addOptions({can, busDir, trace});
    const QCommandLineOption session(QStringLiteral("session"),
                                     QApplication::translate("main", "Record the run into this session file."),
                                     QStringLiteral("FILE"));
    const QCommandLineOption noRecord(QStringLiteral("no-record"),
                                      QApplication::translate("main", "Do not record the run."));
    const QCommandLineOption replayFile(QStringLiteral("replay"),
                                        QApplication::translate("main", "Replay a recorded session (no rig)."),
                                        QStringLiteral("FILE"));
    const QCommandLineOption replayAt(QStringLiteral("replay-at"),
                                      QApplication::translate("main", "Start the replay at this session time (s)."),
                                      QStringLiteral("SECONDS"));
    const QCommandLineOption replaySpeed(QStringLiteral("replay-speed"),
                                         QApplication::translate("main", "Replay speed (0.25 to 8)."),
                                         QStringLiteral("X"), QStringLiteral("1"));
    parser.addOptions({config, script, demo, demoTime, screenshot, quitAfter, measureFps, noLayout, smooth, session,
                       noRecord, replayFile, replayAt, replaySpeed});
    parser.process(app);

    const auto seconds = [&](const QCommandLineOption& o) {
        bool ok = false;
        const double v = parser.value(o).toDouble(&ok);
        if (!ok || v < 0) {
            std::fprintf(stderr, "needlesteer-console: --%s needs a non-negative number of seconds\n",
                         qPrintable(o.names().first()));
            std::exit(2);
        }
        return v;
    };

    ns::ui::ConsoleGeometry geometry;
    ns::Json configJson;
    ns::Json fileConfigJson; // as read from the file: what the calibration panel edits and saves
    const std::string roleName = parser.value(roleOption).toStdString();
    if (roleName != "clinician" && roleName != "engineer") {
        std::fprintf(stderr, "needlesteer-console: unknown --role '%s' (clinician, engineer)\n", roleName.c_str());
        return 2;
    }
    const std::string configPath = parser.isSet(config) ? parser.value(config).toStdString() : defaultConfigPath();
    const std::string scriptName = parser.value(script).toStdString();
    if (!scriptName.empty() && scriptName != "align-insert") {
        std::fprintf(stderr, "needlesteer-console: unknown --script '%s' (align-insert)\n", scriptName.c_str());
        return 2;
    }
    ns::ui::ConsoleRuntimeOptions runtimeOptions;
    runtimeOptions.tracePath = parser.value(trace).toStdString();
    runtimeOptions.busDirectory = parser.value(busDir).toStdString();
    if (parser.isSet(can)) {
        runtimeOptions.canInterfaces = ns::ui::splitInterfaces(parser.value(can).toStdString());
        if (runtimeOptions.canInterfaces.empty()) {
            std::fprintf(stderr, "needlesteer-console: --can needs an interface name (e.g. can0,can1 or loopback)\n");
            return 2;
        }
        if (!scriptName.empty() || parser.isSet(demo)) {
            std::fprintf(stderr, "needlesteer-console: --script and --demo run on the simulated rig, not with --can\n");
            return 2;
        }
    }
    try {
        configJson = loadConfig(configPath);
        fileConfigJson = configJson;
        (void)ns::EngineerConfig::fromRoot(configJson); // an invalid engineer entry is refused at start
        // The script's almond sits off the home axis so the operator must aim (as in `needlesteer
        // scenario target-tracking`, paper Fig. 17).
        if (!scriptName.empty()) configJson["phantom"]["target"]["centre_mm"] = {6.0, -4.0, -40.0};
        geometry = loadGeometry(configJson);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "needlesteer-console: %s\n", e.what());
        return 2;
    }

    // --replay FILE: the recorded session (its own configuration draws the rig), no stack.
    std::unique_ptr<ns::ui::ReplayController> replay;
    if (parser.isSet(replayFile)) {
        if (parser.isSet(measureFps) || parser.isSet(demo) || parser.isSet(script) || parser.isSet(can)) {
            std::fprintf(stderr,
                         "needlesteer-console: --replay does not go with --demo, --script, --measure-fps or --can\n");
            return 2;
        }
        const std::string file = parser.value(replayFile).toStdString();
        try {
            replay = std::make_unique<ns::ui::ReplayController>(file);
        } catch (const std::exception& e) {
            std::fprintf(stderr, "needlesteer-console: %s\n", e.what());
            return 2;
        }
        try {
            geometry = loadGeometry(ns::parseJsonText(replay->reader().configJson(), file));
        } catch (const std::exception& e) {
            std::fprintf(stderr, "needlesteer-console: %s: the stored configuration is not usable (%s); drawing %s\n",
                         file.c_str(), e.what(), configPath.c_str());
        }
    }

    const bool measuring = parser.isSet(measureFps);
    const bool restoreLayout = !parser.isSet(noLayout) && !parser.isSet(screenshot) && !measuring;
    ns::ui::MainWindow window(geometry, nullptr, restoreLayout);
    if (!restoreLayout) window.resize(1280, 800);
    if (parser.isSet(smooth)) window.setSmoothEdges(true);
    window.show();

    // The demo (with --measure-fps too when --demo is given).
    std::unique_ptr<ns::ui::DemoScenario> scenario;
    std::vector<ns::ControlSample> samples;
    std::vector<ns::SessionEvent> events;
    const double startAt = parser.isSet(demoTime) ? seconds(demoTime) : 0.0;
    QElapsedTimer clock;
    clock.start();
    const auto advanceDemo = [&] {
        samples.clear();
        events.clear();
        scenario->advanceTo(startAt + clock.nsecsElapsed() * 1e-9, &samples, &events);
        window.appendSamples(samples.data(), samples.size());
        for (const auto& e : events)
            window.addEvent(e);
        window.setViewState(scenario->state());
    };
    if (parser.isSet(demo)) {
        scenario = std::make_unique<ns::ui::DemoScenario>(geometry.master, geometry.slave, geometry.phantom);
        // Fill the plot's window with the script's past so a late start still shows history.
        if (startAt > 0) {
            scenario->advanceTo(std::max(0.0, startAt - 15.0));
        }
        clock.restart();
        advanceDemo();
    }

    QTimer frameTimer;
    // Replay: the transport bar under the views; the controller draws at display rate.
    QToolBar* replayBar = nullptr;
    QDockWidget* replayDock = nullptr; // the event list and the session notes
    const auto enterReplay = [&](std::unique_ptr<ns::ui::ReplayController> next) {
        if (replayBar) {
            window.removeToolBar(replayBar);
            delete replayBar;
        }
        delete replayDock;
        replay = std::move(next);
        window.clearTraces();
        replay->attach(&window);
        replayBar = new QToolBar(QApplication::translate("main", "Replay"), &window);
        replayBar->setObjectName(QStringLiteral("replayToolBar"));
        replayBar->setMovable(false);
        replayBar->addWidget(new ns::ui::ReplayBar(*replay, replayBar));
        window.addToolBar(Qt::BottomToolBarArea, replayBar);
        replayBar->show();
        replayDock = new QDockWidget(QApplication::translate("main", "Replay events and notes"), &window);
        replayDock->setObjectName(QStringLiteral("replayDock"));
        replayDock->setWidget(new ns::ui::ReplayPanel(*replay, replayDock));
        window.addDockWidget(Qt::LeftDockWidgetArea, replayDock); // under the procedure panel
        replayDock->show();
        replay->start();
    };
    if (replay) {
        bool ok = false;
        const double speed = parser.value(replaySpeed).toDouble(&ok);
        if (!ok || speed <= 0) {
            std::fprintf(stderr, "needlesteer-console: --replay-speed needs a positive number\n");
            return 2;
        }
        enterReplay(std::move(replay));
        replay->setSpeed(speed);
        if (parser.isSet(replayAt)) replay->seek(replay->startTime() + seconds(replayAt));
        replay->play();
    }

    // The real stack on the simulated rig (default): the loop at 1 kHz in real time, recorded
    // into a session file unless --no-record.
    runtimeOptions.record = !parser.isSet(noRecord);
    runtimeOptions.session.path = sessionFile;
    ns::ui::ConsoleRuntime runtime(window, runtimeOptions);
    QTimer scriptTimer;
    if (!scenario && !replay) {
        if (!runtime.start(configJson)) {
            std::fprintf(stderr, "needlesteer-console: %s\n", runtime.error().c_str());
            return runtime.error().rfind("boot failed", 0) == 0 ? 3 : 2;
        }
        if (const ns::ui::SessionRecording* r = runtime.recording(); r && r->recording())
            std::printf("needlesteer-console: recording to %s\n", r->path().c_str());
    }
    window.sessionNotesAction()->setEnabled(runtime.recording() != nullptr && runtime.recording()->recording());

    // File > Session notes...: the operator's notes, stored in the running session.
    QObject::connect(&window, &ns::ui::MainWindow::sessionNotesRequested, &window, [&] {
        if (!runtime.recording()) return;
        bool ok = false;
        const QString text =
            QInputDialog::getMultiLineText(&window, QApplication::translate("main", "Session notes"),
                                           QApplication::translate("main", "Notes for this session (stored in %1):")
                                               .arg(QString::fromStdString(runtime.recording()->path())),
                                           QString::fromStdString(runtime.operatorNotes()), &ok);
        if (ok) runtime.setOperatorNotes(text.toStdString());
    });
    // File > Open session...: replay a recorded session in this window (the rig stops first).
    QObject::connect(&window, &ns::ui::MainWindow::openSessionRequested, &window, [&] {
        if (runtime.running()) {
            if (runtime.controller() && ns::isEngaged(runtime.controller()->snapshot().state)) {
                QMessageBox::warning(&window, QApplication::translate("main", "Open session"),
                                     QApplication::translate("main", "The robot is engaged: disengage first."));
                return;
            }
            if (QMessageBox::question(&window, QApplication::translate("main", "Open session"),
                                      QApplication::translate("main", "Replaying a session stops the rig and closes "
                                                                      "the running session. Go on?")) !=
                QMessageBox::Yes)
                return;
        }
        const QString file = QFileDialog::getOpenFileName(
            &window, QApplication::translate("main", "Open session"),
            QString::fromStdString(ns::ui::SessionRecording::defaultDirectory()),
            QApplication::translate("main", "NeedleSteer sessions (*.nss);;All files (*)"));
        if (file.isEmpty()) return;
        std::unique_ptr<ns::ui::ReplayController> next;
        try {
            next = std::make_unique<ns::ui::ReplayController>(file.toStdString());
        } catch (const std::exception& e) {
            QMessageBox::critical(&window, QApplication::translate("main", "Open session"),
                                  QString::fromStdString(e.what()));
            return;
        }
        scriptTimer.stop();
        frameTimer.stop();
        runtime.stop();
        if (runtime.virtualMaster()) runtime.virtualMaster()->hide();
        enterReplay(std::move(next));
    });

    // Roles: the Engineer menu's login / back to clinician, the calibration dock (engineer only).
    std::string who = parser.value(operatorName).toStdString();
    if (who.empty()) who = std::getenv("USER") ? std::getenv("USER") : "unknown";
    ns::ui::EngineerAccess engineer(window, fileConfigJson, configPath, who);
    engineer.setRuntime(&runtime);
    if (roleName == "engineer") {
        std::optional<std::string> presetPin;
        if (parser.isSet(pinFile)) {
            std::ifstream in(parser.value(pinFile).toStdString());
            std::string line;
            if (!in || !std::getline(in, line)) {
                std::fprintf(stderr, "needlesteer-console: cannot read the PIN from %s\n",
                             qPrintable(parser.value(pinFile)));
                return 2;
            }
            while (!line.empty() && (line.back() == '\r' || line.back() == ' '))
                line.pop_back();
            presetPin = line;
        } else if (const char* env = std::getenv("NEEDLESTEER_ENGINEER_PIN")) {
            presetPin = std::string(env);
        }
        if (!engineer.logIn(presetPin)) std::fprintf(stderr, "needlesteer-console: %s\n", engineer.note().c_str());
    }

    // --script align-insert: the operator's hand and buttons on a GUI timer, looking at the snapshot.
    QElapsedTimer scriptClock;
    if (runtime.running() && !scriptName.empty()) {
        const ns::Json& c = configJson["phantom"]["target"]["centre_mm"];
        const ns::Vec3 target(c[0].get<double>() * 1e-3, c[1].get<double>() * 1e-3, c[2].get<double>() * 1e-3);
        // The master pose whose image points the needle at the target (cmd_scenario's Operator::aim).
        const ns::Vec3 axis = -target.normalized();
        ns::Mat3 r = ns::Mat3::Identity();
        const ns::Vec3 k = ns::Vec3::UnitZ().cross(axis);
        if (k.norm() > 1e-12)
            r = Eigen::AngleAxisd(std::asin(std::min(1.0, k.norm())), k.normalized()).toRotationMatrix();
        const ns::Vec3 aim = ns::eulerXyzFromMatrix(runtime.simStack()->cycle().teleoperation().masterImageOf(r));
        struct State {
            int phase = 0;
            double phaseStart = 0;
            double last = 0;
        };
        auto st = std::make_shared<State>();
        scriptClock.start();
        QObject::connect(&scriptTimer, &QTimer::timeout, &window, [&, st, target, aim] {
            ns::ui::ConsoleController* controller = runtime.controller();
            ns::ui::VirtualMasterDock* hand = runtime.virtualMaster();
            if (!controller || !hand) return;
            const double t = scriptClock.nsecsElapsed() * 1e-9;
            const double dt = t - st->last;
            st->last = t;
            const ns::ControlSnapshot& s = controller->snapshot();
            const auto next = [&] {
                ++st->phase;
                st->phaseStart = t;
            };
            const double u = t - st->phaseStart;
            switch (st->phase) {
            case 0:
                if (t > 0.5 && s.state == ns::SafetyState::Ready) {
                    controller->send(ns::OperatorCommand{ns::OperatorAction::Tare, 0, {}});
                    controller->setTarget(target.x(), target.y(), target.z());
                    next();
                }
                break;
            case 1:
                if (u > 0.4) {
                    controller->engage(true);
                    next();
                }
                break;
            case 2: // aim: move the hand towards the target's image over 3 s
                if (s.state != ns::SafetyState::Align) break;
                hand->setPose(aim * std::min(1.0, u / 3.0), hand->handle());
                if (u > 3.0 && s.step == ns::ProcedureStep::Insert) {
                    controller->lockOrientation(true);
                    next();
                }
                break;
            case 3: // insert: push the handle at 10 mm/s (the needle follows at 5 mm/s)
                if (s.state != ns::SafetyState::Insert) break;
                if (s.step == ns::ProcedureStep::Check) // at the target's depth, still aligned: go on
                    controller->send(ns::OperatorCommand{
                        ns::OperatorAction::Procedure, static_cast<std::uint8_t>(ns::ProcedureTrigger::Continue), {}});
                if (s.step == ns::ProcedureStep::Retract || s.step == ns::ProcedureStep::Done) {
                    // "Target reached": the hand stops where the handle is.
                    hand->setPose(hand->mu(), s.sample.handlePosition);
                    next();
                    break;
                }
                // Slower over the last 5 mm, as an operator would.
                hand->setPose(hand->mu(), hand->handle() + (s.measurements.depthToTarget < 0.005 ? 0.003 : 0.010) * dt);
                break;
            default: break;
            }
        });
        scriptTimer.start(ns::ui::ConsoleController::kDisplayIntervalMs);
    }

    if (scenario && !measuring) {
        QObject::connect(&frameTimer, &QTimer::timeout, &window, advanceDemo);
        frameTimer.start(16); // display rate
    }

    if (measuring) {
        // Every pass of the event loop: advance the demo, ask both views and the plot to repaint;
        // Qt composes the window once per pass. Frames are counted by the views themselves.
        const double duration = seconds(measureFps);
        struct Counts {
            bool started = false;
            QElapsedTimer clock;
            std::uint64_t slave = 0, master = 0, plot = 0, updates = 0;
            double slaveSeconds = 0, masterSeconds = 0, plotSeconds = 0;
            double cpu = 0;
            ns::LoopStatsSummary loopBefore{};
        };
        // Process CPU time (all threads, Mesa's rasteriser threads included), s: on a shared
        // machine a steadier measure of the cost than the wall clock.
        const auto cpuSeconds = [] {
            rusage u{};
            getrusage(RUSAGE_SELF, &u);
            return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
                   static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-6;
        };
        auto counts = std::make_shared<Counts>();
        auto* driver = new QTimer(&window);
        driver->setInterval(0);
        QObject::connect(driver, &QTimer::timeout, &window, [&, counts, driver, duration, cpuSeconds] {
            ns::ui::VtkView* slaveView = window.slaveView();
            ns::ui::VtkView* masterView = window.masterView();
            ns::ui::ForcePlot* plot = window.forcePlot();
            if (!counts->started) {
                // Start counting once both views have rendered a first frame (context, shaders).
                if (slaveView->frameCount() < 2 || masterView->frameCount() < 2) {
                    if (scenario) advanceDemo();
                    return;
                }
                counts->started = true;
                counts->clock.start();
                counts->slave = slaveView->frameCount();
                counts->master = masterView->frameCount();
                counts->plot = plot->paintCount();
                counts->slaveSeconds = slaveView->paintSeconds();
                counts->masterSeconds = masterView->paintSeconds();
                counts->plotSeconds = plot->paintSeconds();
                counts->cpu = cpuSeconds();
                if (runtime.controller()) counts->loopBefore = runtime.controller()->snapshot().loop;
            }
            if (scenario) advanceDemo(); // else the controller's timer feeds the real loop's state
            slaveView->update();         // both views and the plot render every pass, moving or not
            masterView->update();
            plot->update();
            ++counts->updates;
            const double elapsed = counts->clock.nsecsElapsed() * 1e-9;
            if (elapsed < duration) return;
            driver->stop();
            const auto n = [](std::uint64_t a, std::uint64_t b) { return static_cast<double>(a - b); };
            const double slaveFrames = n(slaveView->frameCount(), counts->slave);
            const double masterFrames = n(masterView->frameCount(), counts->master);
            const double plotFrames = n(plot->paintCount(), counts->plot);
            const auto perFrame = [](double total, double frames) { return frames > 0 ? total / frames * 1e3 : 0.0; };
            std::printf(
                "measure-fps: %.1f s at %dx%d (%s): slave view %.1f fps, master view %.1f fps, "
                "force plot %.1f fps; per frame: slave %.1f ms, master %.1f ms, plot %.1f ms in paint; "
                "%.0f ms CPU per window frame (all threads); %llu state updates\n",
                elapsed, window.width(), window.height(), scenario ? "demo running" : "real loop on the simulated rig",
                slaveFrames / elapsed, masterFrames / elapsed, plotFrames / elapsed,
                perFrame(slaveView->paintSeconds() - counts->slaveSeconds, slaveFrames),
                perFrame(masterView->paintSeconds() - counts->masterSeconds, masterFrames),
                perFrame(plot->paintSeconds() - counts->plotSeconds, plotFrames),
                perFrame(cpuSeconds() - counts->cpu, slaveFrames), static_cast<unsigned long long>(counts->updates));
            if (ns::ui::ConsoleController* controller = runtime.controller()) {
                // The loop's timing while the GUI drew flat out (summaries since the loop started;
                // the misses are counted over the measurement only).
                controller->poll();
                const ns::LoopStatsSummary& l = controller->snapshot().loop;
                std::printf("measure-fps: loop %llu cycles, %llu deadline misses during the measurement; period "
                            "error p50 %.1f us, p99 %.1f us, p99.9 %.1f us, max %.1f us; compute p99 %.1f us\n",
                            static_cast<unsigned long long>(l.cycles),
                            static_cast<unsigned long long>(l.deadlineMisses - counts->loopBefore.deadlineMisses),
                            l.periodError.p50 * 1e6, l.periodError.p99 * 1e6, l.periodError.p999 * 1e6,
                            l.periodError.max * 1e6, l.computeTime.p99 * 1e6);
            }
            std::fflush(stdout);
            QApplication::quit();
        });
        driver->start();
    }

    if (parser.isSet(quitAfter) || parser.isSet(screenshot)) {
        const double after = parser.isSet(quitAfter) ? seconds(quitAfter) : 2.0;
        const QString file = parser.value(screenshot);
        QTimer::singleShot(static_cast<int>(after * 1000), &window, [&window, file] {
            int status = 0;
            if (!file.isEmpty()) {
                const QImage image = grabWindow(window);
                if (image.save(file)) {
                    std::printf("screenshot: %s (%dx%d)\n", qPrintable(file), image.width(), image.height());
                } else {
                    std::fprintf(stderr, "needlesteer-console: cannot write %s\n", qPrintable(file));
                    status = 1;
                }
            }
            QApplication::exit(status);
        });
    }
    const int rc = app.exec();
    scriptTimer.stop();
    runtime.stop();
    return rc;
}
