#include "ui/main_window.hpp"

#include "ui/force_plot.hpp"
#include "ui/master_scene.hpp"
#include "ui/procedure_panel.hpp"
#include "ui/slave_scene.hpp"
#include "ui/status_panel.hpp"
#include "ui/targeting_view.hpp"
#include "ui/view_change.hpp"
#include "ui/vtk_view.hpp"

#include <QApplication>
#include <QCloseEvent>
#include <QDockWidget>
#include <QGuiApplication>
#include <QKeyEvent>
#include <QLabel>
#include <QMenu>
#include <QMenuBar>
#include <QMessageBox>
#include <QPushButton>
#include <QScreen>
#include <QScrollArea>
#include <QScrollBar>
#include <QSettings>
#include <QShortcut>
#include <QStatusBar>
#include <QTimer>

namespace ns::ui {

namespace {

QSettings layoutSettings()
{
    return QSettings(QStringLiteral("NeedleSteer"), QStringLiteral("console"));
}

QScrollArea* scrolled(QWidget* w)
{
    auto* area = new QScrollArea;
    area->setWidget(w);
    area->setWidgetResizable(true);
    area->setFrameShape(QFrame::NoFrame);
    area->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
    // Never narrower than the panel: a dock squeezed by another (the Diagnostics dock) must not
    // clip its right edge ("EMERGENCY STOP (Esc"); the vertical scroll bar's room included.
    area->setMinimumWidth(w->minimumSizeHint().width() + area->verticalScrollBar()->sizeHint().width() + 2);
    return area;
}

QDockWidget* makeDock(QMainWindow* window, const QString& title, const QString& name, QWidget* content)
{
    auto* dock = new QDockWidget(title, window);
    dock->setObjectName(name);
    dock->setWidget(content);
    return dock;
}

} // namespace

MainWindow::MainWindow(QWidget* parent) : MainWindow(ConsoleGeometry{}, parent, true) {}

MainWindow::MainWindow(const ConsoleGeometry& geometry, QWidget* parent, bool restoreSavedLayout) : QMainWindow(parent)
{
    setWindowTitle(tr("NeedleSteer console"));
    setObjectName(QStringLiteral("mainWindow"));
    build(geometry);
    createShortcuts();
    resize(1280, 800);
    placeDocksByDefault();
    defaultState_ = saveState(kLayoutVersion);
    if (restoreSavedLayout) restoreLayout();
}

MainWindow::~MainWindow()
{
    // The GL views must go (releasing VTK's GL objects) before the scenes' renderers.
    delete slaveView_;
    delete masterDock_;
}

void MainWindow::build(const ConsoleGeometry& geometry)
{
    buildViews(geometry);
    buildDocks();
    connectPanels();
    buildStatusBar();
    buildMenus();
}

void MainWindow::buildViews(const ConsoleGeometry& geometry)
{
    slaveScene_ = std::make_unique<SlaveScene>(geometry.slave, PhantomGeometry::fromParams(geometry.phantom));
    masterScene_ = std::make_unique<MasterScene>(geometry.master);

    slaveView_ = new VtkView(this);
    slaveView_->setObjectName(QStringLiteral("slaveView"));
    slaveView_->setAccessibleName(tr("Slave robot and phantom"));
    slaveView_->addRenderer(slaveScene_->renderer());
    slaveView_->addRenderer(slaveScene_->closeUpRenderer());
    slaveView_->setRenderOnRequest(true);                 // draw on change: setViewState asks (ui/view_change.hpp)
    slaveView_->setInset(slaveScene_->closeUpRenderer()); // drawn when the scene moved, not for a text
    setCentralWidget(slaveView_);

    masterView_ = new VtkView;
    masterView_->setObjectName(QStringLiteral("masterView"));
    masterView_->setAccessibleName(tr("Master device"));
    masterView_->addRenderer(masterScene_->renderer());
    masterView_->setRenderOnRequest(true);
    masterView_->setMinimumSize(280, 220);
}

void MainWindow::buildDocks()
{
    masterDock_ = makeDock(this, tr("Master"), QStringLiteral("masterDock"), masterView_);

    forcePlot_ = new ForcePlot;
    forcePlot_->setObjectName(QStringLiteral("forcePlot"));
    forcePlot_->setMinimumHeight(170);
    forceDock_ = makeDock(this, tr("Needle force"), QStringLiteral("forceDock"), forcePlot_);

    procedure_ = new ProcedurePanel;
    procedure_->setObjectName(QStringLiteral("procedurePanel"));
    procedureDock_ = makeDock(this, tr("Procedure"), QStringLiteral("procedureDock"), scrolled(procedure_));

    status_ = new StatusPanel;
    status_->setObjectName(QStringLiteral("statusPanel"));
    statusDock_ = makeDock(this, tr("Status"), QStringLiteral("statusDock"), scrolled(status_));
    // The status panel carries the emergency stop: it can move and float but never close.
    statusDock_->setFeatures(QDockWidget::DockWidgetMovable | QDockWidget::DockWidgetFloatable);

    targeting_ = new TargetingPanel;
    targetingDock_ = makeDock(this, tr("Targeting"), QStringLiteral("targetingDock"), targeting_);
}

void MainWindow::connectPanels()
{
    connect(procedure_, &ProcedurePanel::engageRequested, this, &MainWindow::engageRequested);
    connect(procedure_, &ProcedurePanel::clutchRequested, this, &MainWindow::clutchRequested);
    connect(procedure_, &ProcedurePanel::lockOrientationRequested, this, &MainWindow::lockOrientationRequested);
    connect(procedure_, &ProcedurePanel::nextStepRequested, this, &MainWindow::nextStepRequested);
    connect(procedure_, &ProcedurePanel::retractRequested, this, &MainWindow::retractRequested);
    connect(procedure_, &ProcedurePanel::setTargetRequested, this, &MainWindow::setTargetRequested);
    connect(status_, &StatusPanel::emergencyStopRequested, this, &MainWindow::emergencyStopRequested);
    connect(status_, &StatusPanel::rearmRequested, this, &MainWindow::rearmRequested);
    connect(status_, &StatusPanel::releaseStopRequested, this, &MainWindow::releaseStopRequested);
    connect(procedure_, &ProcedurePanel::rearmRequested, this, &MainWindow::rearmRequested);
    connect(procedure_, &ProcedurePanel::releaseStopRequested, this, &MainWindow::releaseStopRequested);
}

void MainWindow::buildStatusBar()
{
    // A second emergency stop that no layout can hide.
    estop_ = new QPushButton(tr("EMERGENCY STOP (Esc)"), this);
    estop_->setObjectName(QStringLiteral("statusBarEmergencyStop"));
    estop_->setStyleSheet(QStringLiteral("QPushButton { background-color: #c81e1e; color: white; font-weight: bold;"
                                         " padding: 4px 18px; border: 2px solid #ffd400; border-radius: 4px; }"));
    estop_->setAccessibleName(tr("Emergency stop"));
    connect(estop_, &QPushButton::clicked, this, &MainWindow::emergencyStopRequested);
    estop_->ensurePolished();
    estop_->setMinimumWidth(estop_->sizeHint().width());
    summary_ = new QLabel(this);
    liveSummary_ = std::make_unique<LiveText>(summary_);
    statusBar()->addWidget(summary_);
    session_ = new QLabel(this);
    session_->setObjectName(QStringLiteral("sessionStatus"));
    statusBar()->addWidget(session_);
    message_ = new QLabel(this);
    message_->setObjectName(QStringLiteral("statusMessage"));
    message_->setAccessibleName(tr("Status message"));
    message_->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred); // long text never widens the window
    message_->setStyleSheet(QStringLiteral("QLabel { color: #3a2c00; font-weight: bold; }"));
    statusBar()->addPermanentWidget(message_, 1);
    statusBar()->addPermanentWidget(estop_);
}

void MainWindow::buildMenus()
{
    QMenu* file = menuBar()->addMenu(tr("&File"));
    openSession_ = file->addAction(tr("&Open session..."), this, &MainWindow::openSessionRequested);
    openSession_->setShortcut(QKeySequence::Open);
    sessionNotes_ = file->addAction(tr("Session &notes..."), this, &MainWindow::sessionNotesRequested);
    file->addSeparator();
    QAction* quit = file->addAction(tr("&Quit"), this, &MainWindow::requestQuit);
    quit->setShortcut(QKeySequence::Quit);
    QMenu* view = menuBar()->addMenu(tr("&View"));
    for (QDockWidget* d : {masterDock_, forceDock_, procedureDock_, statusDock_, targetingDock_})
        view->addAction(d->toggleViewAction());
    viewMenu_ = view;
    viewDockSeparator_ = view->addSeparator();
    smooth_ = view->addAction(tr("&Smooth edges (costs CPU with software OpenGL)"));
    smooth_->setCheckable(true);
    connect(smooth_, &QAction::toggled, this, &MainWindow::setSmoothEdges);
    view->addAction(tr("Reset &layout"), this, &MainWindow::resetLayout);
    engineerMenu_ = menuBar()->addMenu(tr("&Engineer"));
    view->addAction(tr("Reset &cameras"), this, [this] {
        slaveScene_->resetCamera();
        masterScene_->resetCamera();
        slaveView_->requestInsetRender();
        masterView_->requestRender();
    });
}

void MainWindow::placeDocksByDefault()
{
    for (QDockWidget* d : {masterDock_, forceDock_, procedureDock_, statusDock_, targetingDock_}) {
        d->setFloating(false);
        d->show();
        removeDockWidget(d);
    }
    addDockWidget(Qt::LeftDockWidgetArea, procedureDock_);
    addDockWidget(Qt::RightDockWidgetArea, masterDock_);
    addDockWidget(Qt::RightDockWidgetArea, statusDock_);
    addDockWidget(Qt::BottomDockWidgetArea, forceDock_);
    splitDockWidget(forceDock_, targetingDock_, Qt::Horizontal); // guidance beside the plot, under the slave view
    targetingDock_->show();
    masterDock_->show();
    forceDock_->show();
    procedureDock_->show();
    statusDock_->show();
    setCorner(Qt::BottomLeftCorner, Qt::LeftDockWidgetArea);
    setCorner(Qt::BottomRightCorner, Qt::RightDockWidgetArea);
    resizeDocks({procedureDock_, masterDock_}, {300, 380}, Qt::Horizontal);
    resizeDocks({masterDock_, statusDock_}, {330, 420}, Qt::Vertical);
    resizeDocks({forceDock_}, {230}, Qt::Vertical);
    resizeDocks({forceDock_, targetingDock_}, {330, 270}, Qt::Horizontal);
    for (auto& [dock, area] : engineerDocks_) {
        dock->setFloating(false);
        removeDockWidget(dock);
        addDockWidget(area, dock);
        dock->setVisible(role_ == ConsoleRole::Engineer);
    }
}

void MainWindow::placeSimulatorDocks()
{
    for (auto& [dock, area] : simulatorDocks_) {
        dock->setFloating(false);
        removeDockWidget(dock);
        placeSimulatorDock(dock, area);
    }
}

void MainWindow::placeSimulatorDock(QDockWidget* dock, Qt::DockWidgetArea area)
{
    // A short screen (1024x640) has no room for the virtual master under the procedure panel
    // without pushing the target boxes out of sight: it then shares the Master dock's place, on top.
    const QScreen* screen = this->screen() ? this->screen() : QGuiApplication::primaryScreen();
    const bool shortScreen = screen && screen->availableGeometry().height() < kShortScreenHeight;
    if (shortScreen && area == Qt::LeftDockWidgetArea && !masterDock_->isFloating()) {
        tabifyDockWidget(masterDock_, dock);
        dock->show();
        dock->raise();
        return;
    }
    addDockWidget(area, dock);
    dock->show();
}

void MainWindow::addSimulatorDock(QDockWidget* dock, Qt::DockWidgetArea area)
{
    dock->setParent(this);
    simulatorDocks_.emplace_back(dock, area);
    placeSimulatorDock(dock, area);
    viewMenu_->insertAction(viewDockSeparator_, dock->toggleViewAction());
}

void MainWindow::addWindowDock(QDockWidget* dock, const QSize& size)
{
    dock->setParent(this);
    addDockWidget(Qt::RightDockWidgetArea, dock);
    dock->setFloating(true);
    dock->resize(size);
    dock->hide();
    viewMenu_->insertAction(viewDockSeparator_, dock->toggleViewAction());
}

void MainWindow::addEngineerDock(QDockWidget* dock, Qt::DockWidgetArea area)
{
    dock->setParent(this);
    engineerDocks_.emplace_back(dock, area);
    addDockWidget(area, dock);
    engineerMenu_->addAction(dock->toggleViewAction());
    setRole(role_); // applies the current role to the new dock
}

void MainWindow::setRole(ConsoleRole role)
{
    role_ = role;
    const bool engineer = role == ConsoleRole::Engineer;
    // The menu stays open to a clinician (it carries "Log in as engineer"); its panels do not.
    for (auto& [dock, area] : engineerDocks_) {
        dock->toggleViewAction()->setEnabled(engineer);
        if (!engineer) dock->hide();
    }
}

void MainWindow::createShortcuts()
{
    const auto shortcut = [this](const QKeySequence& key, Qt::ShortcutContext context, auto&& slot) {
        auto* s = new QShortcut(key, this);
        s->setContext(context);
        connect(s, &QShortcut::activated, this, slot);
        return s;
    };
    // Escape is not a shortcut: the application-wide event filter takes it first (eventFilter).
    qApp->installEventFilter(this);
    shortcut(QKeySequence(Qt::Key_Space), Qt::WindowShortcut, [this] { procedure_->triggerEngage(); });
    shortcut(QKeySequence(Qt::Key_C), Qt::WindowShortcut, [this] { procedure_->triggerClutch(); });
    shortcut(QKeySequence(Qt::Key_L), Qt::WindowShortcut, [this] { procedure_->triggerLockOrientation(); });
    shortcut(QKeySequence(Qt::Key_N), Qt::WindowShortcut, [this] { procedure_->triggerNextStep(); });
    shortcut(QKeySequence(Qt::Key_R), Qt::WindowShortcut, [this] { procedure_->triggerRetract(); });
}

void MainWindow::setSmoothEdges(bool on)
{
    if (smooth_->isChecked() != on) smooth_->setChecked(on); // comes back here through toggled
    slaveScene_->setSmoothEdges(on);
    masterScene_->setSmoothEdges(on);
    slaveView_->requestInsetRender();
    masterView_->requestRender();
}

bool MainWindow::smoothEdges() const
{
    return smooth_->isChecked();
}

void MainWindow::saveLayout() const
{
    QSettings s = layoutSettings();
    s.beginGroup(QStringLiteral("mainWindow"));
    s.setValue(QStringLiteral("geometry"), saveGeometry());
    s.setValue(QStringLiteral("state"), saveState(kLayoutVersion));
    s.setValue(QStringLiteral("smoothEdges"), smooth_->isChecked());
    s.endGroup();
}

bool MainWindow::restoreLayout()
{
    QSettings s = layoutSettings();
    s.beginGroup(QStringLiteral("mainWindow"));
    const QByteArray geometry = s.value(QStringLiteral("geometry")).toByteArray();
    const QByteArray state = s.value(QStringLiteral("state")).toByteArray();
    setSmoothEdges(s.value(QStringLiteral("smoothEdges"), false).toBool());
    s.endGroup();
    if (state.isEmpty()) return false;
    if (!geometry.isEmpty()) restoreGeometry(geometry);
    const bool ok = restoreState(state, kLayoutVersion);
    statusDock_->show(); // whatever was saved, the emergency stop stays on screen
    setRole(role_);      // a saved layout cannot show an engineer panel to a clinician
    return ok;
}

void MainWindow::resetLayout()
{
    placeDocksByDefault();
    restoreState(defaultState_, kLayoutVersion);
    // Not part of the default state (added after the window was built): placed explicitly.
    placeSimulatorDocks();
}

bool MainWindow::eventFilter(QObject* watched, QEvent* event)
{
    // Before any widget, dialog or shortcut sees it: a focused spin box, an open menu or a dialog
    // cannot swallow the stop. The override is taken too, so no shortcut or widget claims the key.
    const QEvent::Type type = event->type();
    if ((type == QEvent::KeyPress || type == QEvent::ShortcutOverride) && !replay_) {
        const auto* key = static_cast<QKeyEvent*>(event);
        if (key->key() == Qt::Key_Escape) {
            if (type == QEvent::KeyPress && !key->isAutoRepeat()) emit emergencyStopRequested();
            event->accept();
            return true;
        }
    }
    return QMainWindow::eventFilter(watched, event);
}

void MainWindow::showEvent(QShowEvent* event)
{
    QMainWindow::showEvent(event);
    // Take the keyboard when shown (no click needed before Esc works), with or without a window manager.
    QTimer::singleShot(0, this, [this] {
        raise();
        activateWindow();
    });
}

bool MainWindow::confirmQuit()
{
    if (quitConfirmed_ || quitWarning_.isEmpty()) return true;
    if (confirmQuit_) return confirmQuit_(quitWarning_);
    QMessageBox box(QMessageBox::Warning, tr("Quit the console?"), quitWarning_, QMessageBox::Cancel, this);
    QPushButton* quit = box.addButton(tr("Quit anyway"), QMessageBox::DestructiveRole);
    box.setDefaultButton(QMessageBox::Cancel);
    box.exec();
    QTimer::singleShot(0, this, [this] { activateWindow(); }); // the keyboard back to the window (Esc)
    return box.clickedButton() == quit;
}

void MainWindow::requestQuit()
{
    if (!confirmQuit()) return;
    quitConfirmed_ = true;
    close();
}

void MainWindow::closeEvent(QCloseEvent* event)
{
    // The window manager's close button asks too; a close by the program (tests, --quit-after) does not.
    if (event->spontaneous() && !confirmQuit()) {
        event->ignore();
        return;
    }
    saveLayout();
    QMainWindow::closeEvent(event);
}

void MainWindow::appendSamples(const ControlSample* samples, std::size_t count)
{
    forcePlot_->appendSamples(samples, count);
    for (std::size_t i = 0; i < count; ++i) {
        const auto& tip = samples[i].tipPosition;
        if (samples[i].needleDepth > 0) slaveScene_->appendTrajectory(Vec3(tip[0], tip[1], tip[2]));
    }
}

void MainWindow::clearTraces()
{
    forcePlot_->clear();
    slaveScene_->clearTrajectory();
    slaveView_->requestInsetRender();
}

void MainWindow::setReplayMode(const QString& file)
{
    replay_ = true;
    setWindowTitle(tr("NeedleSteer console - Replay of %1").arg(file));
    // Nothing to stop: greyed out (their red style sheets would keep them looking armed).
    const QString inactive =
        QStringLiteral("QPushButton { background-color: #9a9ea6; color: #eceef1; font-weight: bold;"
                       " padding: 4px 18px; border-radius: 4px; }");
    for (QPushButton* b : {estop_, status_->emergencyStopButton()}) {
        b->setEnabled(false);
        b->setText(tr("No rig: replay"));
        b->setStyleSheet(inactive);
    }
    sessionNotes_->setEnabled(false);
}

void MainWindow::addEvent(const SessionEvent& event)
{
    forcePlot_->addEvent(event);
}

void MainWindow::setViewState(const ConsoleViewState& state)
{
    // Software GL renders a 3D view in tens of ms: draw on change. A scene takes every new state
    // (its actors' matrices, its texts), and its view renders only when the state moved beyond a
    // pixel from the one last rendered (ui/view_change.hpp), a text changed or the trajectory grew.
    if (!shownOnce_ || !(state.slave == givenSlave_) || slaveScene_->trajectoryPending() ||
        slaveScene_->textPending()) {
        const std::uint64_t texts = slaveScene_->textsShown();
        const bool trail = slaveScene_->trajectoryPending();
        slaveScene_->update(state.slave);
        givenSlave_ = state.slave;
        if (!shownOnce_ || trail || visiblyDifferent(state.slave, shownSlave_)) {
            slaveView_->requestInsetRender(); // the close-up shows the needle, the robot and the trail
            shownSlave_ = state.slave;
        } else if (slaveScene_->textsShown() != texts) {
            slaveView_->requestRender(); // the main view's texts only
        }
    }
    if (!shownOnce_ || !(state.master == givenMaster_) || masterScene_->textPending()) {
        const std::uint64_t texts = masterScene_->textsShown();
        masterScene_->update(state.master);
        givenMaster_ = state.master;
        if (!shownOnce_ || masterScene_->textsShown() != texts || visiblyDifferent(state.master, shownMaster_)) {
            masterView_->requestRender();
            shownMaster_ = state.master;
        }
    }
    shownOnce_ = true;
    procedure_->setState(state.procedure);
    status_->setState(state.status);
    targeting_->setState(state.guidance);
    forcePlot_->setForceLimit(state.forceLimit);
    const QString message = QString::fromStdString(state.status.notice);
    if (message_->text() != message) {
        message_->setText(message);
        message_->setToolTip(message);
    }
    quitWarning_ = QString::fromStdString(state.status.quitWarning);
    const QString session = QString::fromStdString(state.status.session);
    if (session_->text() != session) session_->setText(session);
    liveSummary_->set(
        tr("%1  |  step: %2  |  depth %3 mm")
            .arg(StatusPanel::stateName(state.status.state), ProcedurePanel::stepName(state.procedure.current))
            .arg(state.slave.needleDepth * 1e3, 0, 'f', 1));
}

} // namespace ns::ui
