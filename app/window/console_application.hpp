#pragma once
// needlesteer-console as one application object: the window and, by ConsoleOptions::mode, Live
// (the ConsoleRuntime on the simulated or the real rig, the engineer's access, --script), Replay
// (a recorded session, no rig) or Demo (a synthetic procedure, no rig); the screenshot / quit
// timer and the --measure-fps harness for any mode. File > Open session switches Live to Replay.
#include "app/console/console_options.hpp"
#include "core/config/json_reader.hpp"
#include "core/rt/control_loop.hpp"
#include "core/session/session_types.hpp"
#include "ui/main_window.hpp"

#include <QElapsedTimer>
#include <QTimer>
#include <memory>
#include <string>
#include <vector>

namespace ns::scenario {
class Scenario;
}

class QDockWidget;
class QToolBar;

namespace ns::ui {
class DemoScenario;
}

namespace ns::app {

class ConsoleRuntime;
class EngineerAccess;
class ImageGuidance;
class ReplayController;

class ConsoleApplication {
public:
    explicit ConsoleApplication(ConsoleOptions options);
    ~ConsoleApplication();

    /// Loads the configuration (and the replayed session), shows the window and starts the mode.
    /// 0, or the exit status with the reason printed on stderr (2: a bad input; 3: the rig did not boot).
    int start();
    /// Runs the event loop; stops the rig on the way out. The exit status.
    int exec();

private:
    int loadConfiguration();
    int openReplay();
    void showWindow();
    void startDemo();
    void advanceDemo();
    void enterReplay(std::unique_ptr<ReplayController> next);
    int startLive();
    void connectSessionMenu();
    void openSession();
    int startRoles();
    void startMeasuring();
    void scheduleQuit();
    /// The Images dock: the phantom on the simulated rig (and in the demo), the slave state fed.
    void attachImages();
    void loadStartImages();
    /// The phantom of `config` to the Images window (its CT offered); an unreadable section is said
    /// on stderr and none offered.
    void offerPhantom(const Json& config);

    ConsoleOptions options_;
    std::string configPath_;
    Json config_;     ///< what runs (with the script's target)
    Json fileConfig_; ///< as read from the file: what the calibration panel edits and saves
    ui::ConsoleGeometry geometry_;
    std::unique_ptr<ui::MainWindow> window_;
    std::unique_ptr<ImageGuidance> images_; ///< the Images dock (app/window/image_guidance)
    std::unique_ptr<ConsoleRuntime> runtime_;
    std::unique_ptr<EngineerAccess> engineer_;
    std::unique_ptr<ui::DemoScenario> demo_;
    std::vector<ControlSample> samples_;
    std::vector<SessionEvent> events_;
    QElapsedTimer demoClock_;
    std::unique_ptr<ReplayController> replay_;
    QToolBar* replayBar_ = nullptr;
    QDockWidget* replayDock_ = nullptr; ///< the event list and the session notes
    QTimer frameTimer_;
    QTimer scriptTimer_;
    std::shared_ptr<scenario::Scenario> script_; ///< --script's operator (app/scenario)
};

} // namespace ns::app
