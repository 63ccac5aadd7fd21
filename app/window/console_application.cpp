#include "app/window/console_application.hpp"

#include "app/console/console_controller.hpp"
#include "app/console/plan_review.hpp"
#include "app/window/console_geometry.hpp"
#include "app/window/console_runtime.hpp"
#include "app/window/engineer_access.hpp"
#include "app/window/fps_measurement.hpp"
#include "app/window/image_guidance.hpp"
#include "app/window/replay_bar.hpp"
#include "app/window/replay_controller.hpp"
#include "app/window/replay_panel.hpp"
#include "app/window/scripted_operator.hpp"
#include "core/config/config_error.hpp"
#include "core/config/config_file.hpp"
#include "core/config/config_paths.hpp"
#include "core/config/control_config.hpp"
#include "core/config/engineer_config.hpp"
#include "hardware/sim/sim_stack.hpp"
#include "hardware/sim/tissue_model.hpp"
#include "ui/demo_scenario.hpp"
#include "ui/image_views_panel.hpp"
#include "ui/virtual_master_dock.hpp"

#include <QApplication>
#include <QDir>
#include <QDockWidget>
#include <QFileDialog>
#include <QFileInfo>
#include <QImage>
#include <QInputDialog>
#include <QMessageBox>
#include <QToolBar>
#include <cstdio>
#include <cstdlib>
#include <fstream>

namespace ns::app {

namespace {

QString tr(const char* text)
{
    return QApplication::translate("main", text);
}

/// The engineer PIN given to the console: the first line of --pin-file (trailing CR and blanks
/// cut), else $NEEDLESTEER_ENGINEER_PIN, else none (the dialog asks). False: the file is unreadable.
bool presetPin(const ConsoleOptions& o, std::optional<std::string>& pin)
{
    if (o.pinFile) {
        std::ifstream in(*o.pinFile);
        std::string line;
        if (!in || !std::getline(in, line)) return false;
        while (!line.empty() && (line.back() == '\r' || line.back() == ' '))
            line.pop_back();
        pin = line;
    } else if (const char* env = std::getenv("NEEDLESTEER_ENGINEER_PIN")) {
        pin = std::string(env);
    }
    return true;
}

/// The sections the Images window's plan check reads: the slave (its defaults when absent) and
/// the procedure (section readers: ConfigError naming the field).
struct PlanCheckSections {
    SlaveGeometry slave;
    ProcedureConfig procedure;
};

PlanCheckSections readPlanCheckSections(const Json& config)
{
    return {config.contains("slave") ? SlaveGeometry::fromJson(JsonReader(config, "").object("slave"))
                                     : SlaveGeometry::defaults(),
            ControlConfig::fromJson(config).procedure.steps};
}

/// The configuration's phantom, or the Error naming its field.
Result<sim::PhantomParams> phantomOf(const Json& config)
{
    return configResult([&] { return sim::PhantomParams::fromJson(JsonReader(config, "").object("phantom")); });
}

} // namespace

ConsoleApplication::ConsoleApplication(ConsoleOptions options) : options_(std::move(options)) {}

ConsoleApplication::~ConsoleApplication() = default;

int ConsoleApplication::start()
{
    if (const int rc = loadConfiguration()) return rc;
    if (options_.mode == ConsoleMode::Replay)
        if (const int rc = openReplay()) return rc;
    showWindow();
    ConsoleRuntimeOptions ro;
    ro.tracePath = options_.tracePath;
    ro.busDirectory = options_.busDirectory;
    ro.canInterfaces = options_.canInterfaces;
    ro.record = options_.record;
    ro.session.path = options_.sessionFile;
    ro.igtl = options_.igtl; // OpenIGTLink (app/console/igtl_link), "" = off
    ro.igtlRateHz = options_.igtlRateHz;
    runtime_ = std::make_unique<ConsoleRuntime>(*window_, ro);
    QObject::connect(runtime_.get(), &ConsoleRuntime::warning, window_.get(),
                     [](const QString& w) { std::fprintf(stderr, "needlesteer-console: %s\n", qPrintable(w)); });
    QObject::connect(runtime_.get(), &ConsoleRuntime::started, window_.get(), [this] { attachImages(); });
    if (options_.mode == ConsoleMode::Demo) startDemo();
    if (options_.mode == ConsoleMode::Replay) {
        enterReplay(std::move(replay_));
        replay_->setSpeed(options_.replaySpeed);
        if (options_.replayAt) replay_->seek(replay_->startTime() + *options_.replayAt);
        replay_->play();
    }
    if (options_.mode == ConsoleMode::Live)
        if (const int rc = startLive()) return rc;
    connectSessionMenu();
    if (const int rc = startRoles()) return rc;
    // Measuring: the script starts at the measurement's moving phase (after idle and the key presses).
    if (options_.mode == ConsoleMode::Live && !options_.script.empty() && !options_.measureFps)
        startScriptedOperator(*runtime_, script_, scriptTimer_, window_.get());
    if (demo_ && !options_.measureFps) {
        QObject::connect(&frameTimer_, &QTimer::timeout, window_.get(), [this] { advanceDemo(); });
        frameTimer_.start(16); // display rate
    }
    loadStartImages();
    if (options_.measureFps) startMeasuring();
    if (options_.quitAfter || !options_.screenshot.empty()) scheduleQuit();
    return 0;
}

int ConsoleApplication::exec()
{
    const int rc = QApplication::exec();
    scriptTimer_.stop();
    if (runtime_) runtime_->stop();
    return rc;
}

int ConsoleApplication::loadConfiguration()
{
    configPath_ = options_.configPath.empty() ? defaultRigConfigPath() : options_.configPath;
    const Result<std::string> text = readConfigText(configPath_);
    const Result<Json> parsed = text ? parseJsonText(*text, configPath_) : Result<Json>(text.error());
    const auto engineer = parsed ? EngineerConfig::fromRoot(*parsed) // an invalid engineer entry is refused at start
                                 : Result<std::optional<EngineerConfig>>(parsed.error());
    if (!engineer) {
        std::fprintf(stderr, "needlesteer-console: %s\n", engineer.error().message().c_str());
        return 2;
    }
    config_ = *parsed;
    fileConfig_ = config_;
    if (!options_.script.empty()) {
        // The script aims at its own target: said, not done silently (the file is not changed).
        const Json::json_pointer centre("/phantom/target/centre_mm");
        const Json was = config_.contains(centre) ? config_.at(centre) : Json();
        Result<std::shared_ptr<scenario::Scenario>> script = configureScript(options_.script, config_);
        if (!script) {
            std::fprintf(stderr, "needlesteer-console: %s\n", script.error().message().c_str());
            return 2;
        }
        script_ = std::move(*script);
        std::fprintf(stderr,
                     "needlesteer-console: --script %s: phantom.target.centre_mm is %s for this run "
                     "(the configuration says %s)\n",
                     options_.script.c_str(), config_.at(centre).dump().c_str(), was.dump().c_str());
    }
    Result<ui::ConsoleGeometry> geometry = consoleGeometryFromJson(config_);
    if (!geometry) {
        std::fprintf(stderr, "needlesteer-console: %s\n", geometry.error().message().c_str());
        return 2;
    }
    geometry_ = std::move(*geometry);
    return 0;
}

int ConsoleApplication::openReplay()
{
    // The recorded session: its own configuration draws the rig, no stack.
    const std::string& file = options_.replayFile;
    Result<SessionReader> reader = SessionReader::open(file);
    if (!reader) {
        std::fprintf(stderr, "needlesteer-console: %s\n", reader.error().message().c_str());
        return 2;
    }
    replay_ = std::make_unique<ReplayController>(std::move(*reader));
    std::string problem;
    if (const Result<Json> stored = parseJsonText(replay_->reader().configJson(), file); !stored) {
        problem = stored.error().message();
    } else {
        if (Result<ui::ConsoleGeometry> g = consoleGeometryFromJson(*stored); g)
            geometry_ = std::move(*g);
        else
            problem = g.error().message();
    }
    if (!problem.empty()) {
        std::fprintf(stderr, "needlesteer-console: %s: the stored configuration is not usable (%s); drawing %s\n",
                     file.c_str(), problem.c_str(), configPath_.c_str());
    }
    return 0;
}

void ConsoleApplication::showWindow()
{
    const bool restoreLayout = !options_.defaultLayout && options_.screenshot.empty() && !options_.measureFps;
    window_ = std::make_unique<ui::MainWindow>(geometry_, nullptr, restoreLayout);
    if (!restoreLayout) window_->resize(1280, 800);
    if (options_.smooth) window_->setSmoothEdges(true);
    window_->show();
    images_ = std::make_unique<ImageGuidance>(*window_);
}

void ConsoleApplication::startDemo()
{
    demo_ = std::make_unique<ui::DemoScenario>(geometry_.master, geometry_.slave, geometry_.phantom);
    // Fill the plot's window with the script's past so a late start still shows history.
    if (options_.demoTime > 0) demo_->advanceTo(std::max(0.0, options_.demoTime - 15.0));
    demoClock_.start();
    advanceDemo();
}

void ConsoleApplication::advanceDemo()
{
    samples_.clear();
    events_.clear();
    demo_->advanceTo(options_.demoTime + demoClock_.nsecsElapsed() * 1e-9, &samples_, &events_);
    window_->appendSamples(samples_.data(), samples_.size());
    for (const auto& e : events_)
        window_->addEvent(e);
    window_->setViewState(demo_->state());
    images_->setSlaveState(demo_->state().slave);
}

void ConsoleApplication::enterReplay(std::unique_ptr<ReplayController> next)
{
    // The transport bar under the views; the controller draws at display rate.
    ui::MainWindow& window = *window_;
    if (replayBar_) {
        window.removeToolBar(replayBar_);
        delete replayBar_;
    }
    delete replayDock_;
    replay_ = std::move(next);
    window.clearTraces();
    replay_->attach(&window);
    replayBar_ = new QToolBar(tr("Replay"), &window);
    replayBar_->setObjectName(QStringLiteral("replayToolBar"));
    replayBar_->setMovable(false);
    replayBar_->addWidget(new ReplayBar(*replay_, replayBar_));
    window.addToolBar(Qt::BottomToolBarArea, replayBar_);
    replayBar_->show();
    replayDock_ = new QDockWidget(tr("Replay events and notes"), &window);
    replayDock_->setObjectName(QStringLiteral("replayDock"));
    replayDock_->setWidget(new ReplayPanel(*replay_, replayDock_));
    window.addDockWidget(Qt::LeftDockWidgetArea, replayDock_); // under the procedure panel
    replayDock_->show();
    // The Images window follows the replayed needle; the session's phantom offers its CT.
    ReplayController* replay = replay_.get();
    ImageGuidance* images = images_.get();
    QObject::connect(replay, &ReplayController::timeChanged, images,
                     [images, replay] { images->setSlaveState(replay->viewState().slave); });
    images->setPhantom(nullptr); // a stored configuration without a usable phantom: no Phantom CT
    if (const Result<Json> stored = parseJsonText(replay->reader().configJson(), options_.replayFile); stored) {
        const Result<sim::PhantomParams> phantom =
            configResult([&] { return sim::PhantomParams::fromJson(JsonReader(*stored, "").object("phantom")); });
        if (phantom) images->setPhantom(&*phantom);
    }
    replay_->start();
}

int ConsoleApplication::startLive()
{
    // The real stack (the simulated rig by default): the loop at 1 kHz in real time, recorded
    // into a session file unless --no-record.
    if (!runtime_->start(config_)) {
        std::fprintf(stderr, "needlesteer-console: %s\n", runtime_->error().c_str());
        return runtime_->error().rfind("boot failed", 0) == 0 ? 3 : 2;
    }
    if (const SessionRecording* r = runtime_->recording(); r && r->recording())
        std::printf("needlesteer-console: recording to %s\n", r->path().c_str());
    return 0;
}

void ConsoleApplication::connectSessionMenu()
{
    ui::MainWindow* w = window_.get();
    ConsoleRuntime* runtime = runtime_.get();
    w->sessionNotesAction()->setEnabled(runtime->recording() != nullptr && runtime->recording()->recording());
    // File > Session notes...: the operator's notes, stored in the running session.
    QObject::connect(w, &ui::MainWindow::sessionNotesRequested, w, [w, runtime] {
        if (!runtime->recording()) return;
        bool ok = false;
        const QString text = QInputDialog::getMultiLineText(
            w, tr("Session notes"),
            tr("Notes for this session (stored in %1):").arg(QString::fromStdString(runtime->recording()->path())),
            QString::fromStdString(runtime->operatorNotes()), &ok);
        if (ok) runtime->setOperatorNotes(text.toStdString());
    });
    QObject::connect(w, &ui::MainWindow::openSessionRequested, w, [this] { openSession(); });
}

void ConsoleApplication::openSession()
{
    // File > Open session...: replay a recorded session in this window (the rig stops first).
    ui::MainWindow* w = window_.get();
    if (runtime_->running()) {
        if (runtime_->controller() && isEngaged(runtime_->controller()->snapshot().state)) {
            QMessageBox::warning(w, tr("Open session"), tr("The robot is engaged: disengage first."));
            return;
        }
        if (QMessageBox::question(w, tr("Open session"),
                                  tr("Replaying a session stops the rig and closes the running session. Go on?")) !=
            QMessageBox::Yes)
            return;
    }
    const QString file = QFileDialog::getOpenFileName(w, tr("Open session"),
                                                      QString::fromStdString(SessionRecording::defaultDirectory()),
                                                      tr("NeedleSteer sessions (*.nss);;All files (*)"));
    if (file.isEmpty()) return;
    Result<SessionReader> reader = SessionReader::open(file.toStdString());
    if (!reader) {
        QMessageBox::critical(w, tr("Open session"), QString::fromStdString(reader.error().message()));
        return;
    }
    auto next = std::make_unique<ReplayController>(std::move(*reader));
    scriptTimer_.stop();
    frameTimer_.stop();
    runtime_->stop();
    if (runtime_->virtualMaster()) runtime_->virtualMaster()->hide();
    enterReplay(std::move(next));
}

int ConsoleApplication::startRoles()
{
    // Roles: the Engineer menu's login / back to clinician, the calibration dock (engineer only).
    std::string who = options_.operatorName;
    if (who.empty()) who = std::getenv("USER") ? std::getenv("USER") : "unknown";
    engineer_ = std::make_unique<EngineerAccess>(*window_, fileConfig_, configPath_, who);
    engineer_->setRuntime(runtime_.get());
    if (!options_.engineer) return 0;
    std::optional<std::string> pin;
    if (!presetPin(options_, pin)) {
        std::fprintf(stderr, "needlesteer-console: cannot read the PIN from %s\n", options_.pinFile->c_str());
        return 2;
    }
    if (!engineer_->logIn(pin)) std::fprintf(stderr, "needlesteer-console: %s\n", engineer_->note().c_str());
    return 0;
}

void ConsoleApplication::startMeasuring()
{
    std::function<void()> advance;
    if (demo_) advance = [this] { advanceDemo(); };
    ConsoleRuntime* runtime = runtime_.get();
    std::function<void()> startMoving;
    if (options_.mode == ConsoleMode::Live && !options_.script.empty())
        startMoving = [this] { startScriptedOperator(*runtime_, script_, scriptTimer_, window_.get()); };
    auto* m = new FpsMeasurement(
        *window_, *options_.measureFps, std::move(advance), [runtime] { return runtime->controller(); },
        std::move(startMoving));
    m->setJson(options_.measureJson);
    if (images_->dock()->isVisible()) {
        std::vector<ui::VtkView*> views;
        for (ui::SliceOrientation o : ui::kSliceOrientations)
            views.push_back(images_->panel()->view(o));
        m->setImageViews(std::move(views));
    }
    m->start();
}

void ConsoleApplication::attachImages()
{
    // A (re)started stack: its controller feeds the needle, and the simulated rig offers its phantom.
    ConsoleController* controller = runtime_->controller();
    ImageGuidance* images = images_.get();
    QObject::connect(controller, &ConsoleController::polled, images,
                     [images, controller] { images->setSlaveState(controller->viewState().slave); });
    // Picks on the image are checked against the configured slave and procedure; the registration's
    // structure goes to the loop, its transform to the navigation link's review, both to the session.
    // (The stack has validated these sections; an Error here is said, and the defaults stay.)
    if (const Result<PlanCheckSections> c = configResult([&] { return readPlanCheckSections(config_); }); c)
        images->setPlanCheck(c->slave, c->procedure);
    else
        std::fprintf(stderr, "needlesteer-console: the Images window checks plans against the defaults: %s\n",
                     c.error().message().c_str());
    connectImagesToLoop(*images, *controller, runtime_->planReview(), runtime_->recording());
    if (sim::SimStack* sim = runtime_->simStack())
        offerPhantom(sim->config());
    else
        images->setPhantom(nullptr);
}

void ConsoleApplication::offerPhantom(const Json& config)
{
    const Result<sim::PhantomParams> phantom = phantomOf(config);
    images_->setPhantom(phantom ? &*phantom : nullptr);
    if (!phantom)
        std::fprintf(stderr, "needlesteer-console: no phantom CT offered: %s\n", phantom.error().message().c_str());
}

void ConsoleApplication::loadStartImages()
{
    if (demo_) offerPhantom(config_); // the demo draws the configured phantom: its CT is offered too
    if (options_.images.empty()) return;
    if (options_.images == "phantom") {
        if (!images_->loadPhantom())
            std::fprintf(stderr, "needlesteer-console: --images phantom: no simulated phantom in this mode\n");
    } else if (!images_->loadFile(QString::fromStdString(options_.images))) {
        std::fprintf(stderr, "needlesteer-console: --images: %s\n", qPrintable(images_->lastError()));
    }
}

void ConsoleApplication::scheduleQuit()
{
    const double after = options_.quitAfter.value_or(2.0);
    const QString file = QString::fromStdString(options_.screenshot);
    ui::MainWindow* w = window_.get();
    QDockWidget* images = images_->dock();
    QTimer::singleShot(static_cast<int>(after * 1000), w, [w, images, file] {
        int status = 0;
        if (!file.isEmpty() && images->isVisible() && images->isFloating()) {
            // The Images window beside it: FILE's name with "-images".
            const QFileInfo info(file);
            const QString other =
                info.dir().filePath(info.completeBaseName() + QStringLiteral("-images.") + info.suffix());
            const QImage image = images->grab().toImage();
            if (image.save(other)) {
                std::printf("screenshot: %s (%dx%d)\n", qPrintable(other), image.width(), image.height());
            } else {
                std::fprintf(stderr, "needlesteer-console: cannot write %s\n", qPrintable(other));
                status = 1;
            }
        }
        if (!file.isEmpty()) {
            // The window with its GL views: grab() composes the QOpenGLWidgets' framebuffers as well.
            const QImage image = w->grab().toImage();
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

} // namespace ns::app
