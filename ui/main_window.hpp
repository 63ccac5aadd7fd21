#pragma once
// The console's main window: the slave view in the centre; the master view, the force plot,
// the procedure panel and the status panel as docks (layout kept in QSettings); keyboard
// shortcuts (Space engage, C clutch, L lock orientation, N next step, R retract; Esc emergency
// stop, caught by an application-wide event filter whatever has the focus) and a permanent
// emergency-stop button and status message in the status bar; quitting with the needle in or
// the robot engaged asks first. It presents a
// ConsoleViewState and re-emits the panels' requests; it decides nothing.
#include "core/kinematics/master_geometry.hpp"
#include "core/kinematics/slave_geometry.hpp"
#include "ui/live_text.hpp"
#include "ui/phantom_geometry.hpp"
#include "ui/view_state.hpp"

#include <QMainWindow>
#include <functional>
#include <memory>
#include <utility>
#include <vector>

class QAction;
class QDockWidget;
class QLabel;
class QMenu;
class QPushButton;

namespace ns::ui {

class ForcePlot;
class MasterScene;
class ProcedurePanel;
class SlaveScene;
class StatusPanel;
class TargetingPanel;
class VtkView;

/// Who is at the console: the clinician runs procedures; the engineer (PIN-checked before the
/// window is given this role) also gets the engineer panels (calibration, diagnostics).
enum class ConsoleRole { Clinician, Engineer };

/// What the 3D views are built from.
struct ConsoleGeometry {
    MasterGeometry master = MasterGeometry::defaults();
    SlaveGeometry slave = SlaveGeometry::defaults();
    sim::PhantomParams phantom = sim::PhantomParams::defaults();
};

class MainWindow : public QMainWindow {
    Q_OBJECT
public:
    /// Screens shorter than this (available px) put the simulator's dock beside the Master view.
    static constexpr int kShortScreenHeight = 720;
    static constexpr int kLayoutVersion = 1;

    explicit MainWindow(QWidget* parent = nullptr);
    /// restoreSavedLayout: read the layout saved by the last session (tests pass false).
    explicit MainWindow(const ConsoleGeometry& geometry, QWidget* parent = nullptr, bool restoreSavedLayout = true);
    ~MainWindow() override;

    VtkView* slaveView() const { return slaveView_; }
    VtkView* masterView() const { return masterView_; }
    SlaveScene& slaveScene() const { return *slaveScene_; }
    MasterScene& masterScene() const { return *masterScene_; }
    ForcePlot* forcePlot() const { return forcePlot_; }
    /// The master state the master view last rendered for (the measurement's latency probe).
    const MasterViewState& shownMasterState() const { return shownMaster_; }
    ProcedurePanel* procedurePanel() const { return procedure_; }
    StatusPanel* statusPanel() const { return status_; }
    QDockWidget* masterDock() const { return masterDock_; }
    QDockWidget* forceDock() const { return forceDock_; }
    QDockWidget* procedureDock() const { return procedureDock_; }
    QDockWidget* statusDock() const { return statusDock_; }
    QDockWidget* targetingDock() const { return targetingDock_; } ///< guidance (ui/targeting_view)
    TargetingPanel* targetingPanel() const { return targeting_; }
    QPushButton* statusBarEmergencyStop() const { return estop_; }
    /// The status bar's permanent message: the latest refusal or announcement (the Now panel's notice).
    QLabel* statusMessageLabel() const { return message_; }
    /// What quitting now would do to the rig (from the view state; empty: quit without asking).
    const QString& quitWarning() const { return quitWarning_; }
    /// Who answers the quit question (tests): true = quit. Default: a message box, Cancel default.
    void setQuitConfirmer(std::function<bool(const QString&)> confirm) { confirmQuit_ = std::move(confirm); }

    /// Layout persistence (QSettings "NeedleSteer"/"console", group "mainWindow").
    void saveLayout() const;
    bool restoreLayout();
    void resetLayout();
    /// Antialiasing of the 3D views (View menu; kept with the layout).
    void setSmoothEdges(bool on);
    bool smoothEdges() const;

    /// Engineer panels: docks shown only in the engineer role. For a clinician they are hidden,
    /// absent from the View menu's effect (their toggle actions disabled) and cannot be opened.
    /// The window takes ownership; area is where the dock goes by default (and on Reset layout).
    void addEngineerDock(QDockWidget* dock, Qt::DockWidgetArea area = Qt::RightDockWidgetArea);
    /// Simulator docks (e.g. the virtual master on the simulated rig): shown in every role, listed
    /// in the View menu and put back at `area` by Reset layout. The window takes ownership.
    void addSimulatorDock(QDockWidget* dock, Qt::DockWidgetArea area = Qt::LeftDockWidgetArea);
    /// A dock in its own window (floating, `size`), hidden until chosen in the View menu; the
    /// default layout and Reset layout leave it where the person put it (the image views: six
    /// views want a screen of their own, and docked they would crowd a short screen's panels).
    void addWindowDock(QDockWidget* dock, const QSize& size);
    void setRole(ConsoleRole role);
    ConsoleRole role() const { return role_; }
    /// The "Engineer" menu the engineer docks are listed in (their entries disabled for a
    /// clinician; the menu itself stays enabled for the role's login action).
    QMenu* engineerMenu() const { return engineerMenu_; }

    /// 1 kHz samples for the force plot (the loop's sample stream, drained on the GUI thread).
    void appendSamples(const ControlSample* samples, std::size_t count);
    /// Forgets the force plot's data and markers and the drawn tip trajectory (replay seeks).
    void clearTraces();

    /// Replay of a recorded session: the title says "Replay of FILE", the emergency-stop buttons
    /// are disabled (nothing to stop; the procedure panel's buttons follow the replayed state's
    /// enabled actions, which a replay leaves empty) and Session notes is unavailable.
    void setReplayMode(const QString& file);
    bool replayMode() const { return replay_; }
    /// File menu: Open session... (emits openSessionRequested) and Session notes...
    /// (emits sessionNotesRequested).
    QAction* openSessionAction() const { return openSession_; }
    QAction* sessionNotesAction() const { return sessionNotes_; }
    QLabel* sessionStatusLabel() const { return session_; }

public slots:
    /// Ctrl+Q and File > Quit: asks first when the needle is in or the robot engaged, then closes.
    void requestQuit();
    /// Updates every view and panel (call at display rate).
    void setViewState(const ns::ui::ConsoleViewState& state);
    /// Puncture and fault events are marked on the force plot.
    void addEvent(const ns::SessionEvent& event);

signals:
    void engageRequested(bool engage);
    void clutchRequested(bool clutch);
    void lockOrientationRequested(bool lock);
    void nextStepRequested();
    void retractRequested();
    void setTargetRequested(double x, double y, double z);
    void emergencyStopRequested();
    void rearmRequested();
    void releaseStopRequested();
    void openSessionRequested();
    void sessionNotesRequested();

protected:
    void closeEvent(QCloseEvent* event) override;
    void showEvent(QShowEvent* event) override;
    /// Escape stops the robot whatever has the focus (installed on the application).
    bool eventFilter(QObject* watched, QEvent* event) override;

private:
    void build(const ConsoleGeometry& geometry);
    /// build()'s parts: the scenes and their views (the slave's central), the docks and their
    /// panels, the panels' signals forwarded, the status bar (with the second emergency stop), the
    /// menus.
    void buildViews(const ConsoleGeometry& geometry);
    void buildDocks();
    void connectPanels();
    void buildStatusBar();
    void buildMenus();
    void placeDocksByDefault();
    void createShortcuts();

    std::unique_ptr<SlaveScene> slaveScene_;
    std::unique_ptr<MasterScene> masterScene_;
    VtkView* slaveView_ = nullptr;
    VtkView* masterView_ = nullptr;
    ForcePlot* forcePlot_ = nullptr;
    ProcedurePanel* procedure_ = nullptr;
    StatusPanel* status_ = nullptr;
    QDockWidget* masterDock_ = nullptr;
    QDockWidget* forceDock_ = nullptr;
    QDockWidget* procedureDock_ = nullptr;
    QDockWidget* statusDock_ = nullptr;
    TargetingPanel* targeting_ = nullptr;
    QDockWidget* targetingDock_ = nullptr;
    QPushButton* estop_ = nullptr;
    QLabel* summary_ = nullptr;
    std::unique_ptr<LiveText> liveSummary_; ///< with the needle's depth
    QLabel* message_ = nullptr;
    QString quitWarning_;
    std::function<bool(const QString&)> confirmQuit_;
    bool quitConfirmed_ = false;
    bool confirmQuit(); ///< true: go on quitting
    QLabel* session_ = nullptr;
    QAction* openSession_ = nullptr;
    QAction* sessionNotes_ = nullptr;
    bool replay_ = false;
    QAction* smooth_ = nullptr;
    QMenu* engineerMenu_ = nullptr;
    std::vector<std::pair<QDockWidget*, Qt::DockWidgetArea>> engineerDocks_;
    std::vector<std::pair<QDockWidget*, Qt::DockWidgetArea>> simulatorDocks_;
    QMenu* viewMenu_ = nullptr;
    QAction* viewDockSeparator_ = nullptr; ///< simulator docks' toggles go before it
    void placeSimulatorDocks();
    void placeSimulatorDock(QDockWidget* dock, Qt::DockWidgetArea area);
    ConsoleRole role_ = ConsoleRole::Clinician;
    QByteArray defaultState_;
    // Draw on change: the states last given to the scenes, and last rendered by their views.
    SlaveViewState givenSlave_, shownSlave_;
    MasterViewState givenMaster_, shownMaster_;
    bool shownOnce_ = false;
};

} // namespace ns::ui
