#pragma once
// The console's backend at run time: the control stack the window is connected to (the
// simulated rig in-process by default; real buses over SocketCAN, or loopback buses to a
// `needlesteer rig-sim` process, with ConsoleRuntimeOptions::canInterfaces), the
// ConsoleController between them, the engineer's diagnostics dock, and on the simulated rig the
// virtual-master dock (the operator's hand). One place owns the stack's
// lifecycle so it can be restarted with a new configuration (the calibration panel's "apply")
// while the robot is not engaged. It presents and wires; the control cycle decides.
//
// Recording (options.record): every start() records a new session file (SessionRecording: the
// recorder thread drains the loop's rings, the window gets its copies). restart() ends the
// running session (result and notes written, file closed) and starts a new file with the new
// configuration: one session holds one configuration. With an explicit session path the
// files of later starts are "stem-2.nss", "stem-3.nss", ... (a session file is never replaced).
#include "core/config/json_reader.hpp"
#include "core/rt/control_loop.hpp"
#include "ui/session_recording.hpp"

#include <QObject>
#include <memory>
#include <string>
#include <vector>

namespace ns::sim {
class SimStack;
}
namespace ns::rig {
class RigStack;
}

namespace ns::ui {

class ConsoleController;
class DiagnosticsPanel;
class MainWindow;
class VirtualMasterDock;

struct ConsoleRuntimeOptions {
    LoopTimeMode timeMode = LoopTimeMode::RealTime;
    bool realTimeScheduling = true;
    std::string tracePath; ///< candump log of every console frame ("" = none)
    /// Empty: the simulated rig in-process. {"loopback"}: loopback buses named after the
    /// configured interfaces (a `needlesteer rig-sim` process on the other side). Otherwise one
    /// SocketCAN interface per configured bus, in the configuration's bus order.
    std::vector<std::string> canInterfaces;
    std::string busDirectory; ///< loopback buses' parent directory ("" = $NEEDLESTEER_BUS_DIR or /tmp)

    bool record = false;             ///< record every run into a session file (needlesteer-console does by default)
    SessionRecordingOptions session; ///< where (default: SessionRecording::defaultDirectory())
};

/// "can0,can1" -> {"can0", "can1"} (empty items dropped).
std::vector<std::string> splitInterfaces(const std::string& text);

class ConsoleRuntime : public QObject {
    Q_OBJECT
public:
    ConsoleRuntime(MainWindow& window, ConsoleRuntimeOptions options = {}, QObject* parent = nullptr);
    ~ConsoleRuntime() override;

    /// Builds the stack for `config`, boots the rig, starts the loop and connects the window.
    /// False with the reason in error() (a bad configuration names its field).
    bool start(const Json& config);
    /// Stops the loop (the rig's drives go to their safe state when the console's heartbeat
    /// stops) and disconnects the window. Idempotent.
    void stop();
    /// stop() then start(config). Refused, with the reason in error() and the running stack
    /// untouched, while the robot is engaged (Align, Insert, Steer, Retract).
    bool restart(const Json& config);

    bool running() const { return controller_ != nullptr; }
    const std::string& error() const { return error_; }
    const Json& config() const { return config_; }
    const ConsoleRuntimeOptions& options() const { return options_; }
    ConsoleController* controller() const { return controller_.get(); }
    ControlLoop* loop() const;
    sim::SimStack* simStack() const { return sim_.get(); } ///< null unless on the simulated rig
    /// The console's side of either backend (monitors, traces, loop); null when stopped.
    rig::RigStack* rigStack() const;
    VirtualMasterDock* virtualMaster() const { return hand_; }
    /// The engineer dock's panel (created at the first start; owned by the window).
    DiagnosticsPanel* diagnostics() const { return diagnostics_; }
    /// The running session's recording (null when not recording or stopped).
    SessionRecording* recording() const { return recording_.get(); }
    /// Operator notes (File > Session notes...): stored in the running session and carried to the
    /// session of a restart.
    void setOperatorNotes(const std::string& notes);
    const std::string& operatorNotes() const { return options_.session.operatorNotes; }

signals:
    /// After every successful (re)start: controller() and loop() are the new ones.
    void started();
    /// Before the stack is torn down (controller() still valid).
    void stopping();

private:
    bool startSimulated(const Json& config);
    bool startHardware(const Json& config);
    void connectDiagnostics();
    /// Before the loop starts: the recorder becomes the consumer of the loop's rings.
    void startRecording(ControlLoop& loop, const Json& config);

    MainWindow& window_;
    ConsoleRuntimeOptions options_;
    Json config_;
    std::unique_ptr<sim::SimStack> sim_;
    struct Hardware;
    std::unique_ptr<Hardware> hw_;
    std::unique_ptr<SessionRecording> recording_;
    std::unique_ptr<ConsoleController> controller_;
    VirtualMasterDock* hand_ = nullptr;       ///< owned by the window
    DiagnosticsPanel* diagnostics_ = nullptr; ///< owned by the window (in an engineer dock)
    QMetaObject::Connection handConnection_;
    std::string error_;
};

} // namespace ns::ui
