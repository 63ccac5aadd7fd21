#pragma once
// The console's backend at run time, composed with its window: the app layer's ConsoleStack
// (the simulated rig in-process by default; real buses over SocketCAN, or loopback buses to a
// `needlesteer rig-sim` process, with ConsoleRuntimeOptions::canInterfaces) and its
// ConsoleController connected to the window, the engineer's diagnostics dock, and on the
// simulated rig the virtual-master dock (the operator's hand). One place owns the stack's
// lifecycle so it can be restarted with a new configuration (the calibration panel's "apply")
// while the robot is not engaged. It composes and wires; the control cycle decides.
//
// restart() ends the running session (result and notes written, file closed) and starts a new
// file with the new configuration (ConsoleStack: one session holds one configuration).
#include "app/console/console_stack.hpp"

#include <QObject>
#include <QString>
#include <string>
#include <vector>

class QDockWidget;

namespace ns::ui {
class DiagnosticsPanel;
class MainWindow;
class PlanReviewPanel;
class VirtualMasterDock;
} // namespace ns::ui

namespace ns::app {

using ConsoleRuntimeOptions = ConsoleStackOptions;

class ConsoleRuntime : public QObject {
    Q_OBJECT
public:
    ConsoleRuntime(ui::MainWindow& window, ConsoleRuntimeOptions options = {}, QObject* parent = nullptr);
    ~ConsoleRuntime() override;

    /// Builds the stack for `config`, boots the rig, starts the loop and connects the window.
    /// False with the reason in error() (a bad configuration names its field). The start's
    /// warnings are emitted (warning()) and kept in warnings().
    bool start(const Json& config);
    /// Stops the loop (the rig's drives go to their safe state when the console's heartbeat
    /// stops) and disconnects the window. Idempotent.
    void stop();
    /// stop() then start(config). Refused, with the reason in error() and the running stack
    /// untouched, while the robot is engaged (Align, Insert, Steer, Retract).
    bool restart(const Json& config);

    bool running() const { return stack_.controller() != nullptr; }
    const std::string& error() const { return error_; }
    const std::vector<std::string>& warnings() const { return stack_.warnings(); }
    const Json& config() const { return config_; }
    const ConsoleRuntimeOptions& options() const { return stack_.options(); }
    ConsoleController* controller() const { return stack_.controller(); }
    ControlLoop* loop() const { return stack_.loop(); }
    sim::SimStack* simStack() const { return stack_.simStack(); } ///< null unless on the simulated rig
    /// The console's side of either backend (monitors, traces, loop); null when stopped.
    rig::RigStack* rigStack() const { return stack_.rigStack(); }
    ui::VirtualMasterDock* virtualMaster() const { return hand_; }
    /// The engineer dock's panel (created at the first start; owned by the window).
    ui::DiagnosticsPanel* diagnostics() const { return diagnostics_; }
    /// The review of plans received over OpenIGTLink (null when the link is off or stopped), and
    /// its panel: the "Navigation plans" window dock, made at the first start with the link,
    /// shown when a plan arrives (and from the View menu).
    PlanReview* planReview() const { return stack_.planReview(); }
    ui::PlanReviewPanel* planReviewPanel() const { return planPanel_; }
    QDockWidget* planReviewDock() const { return planDock_; }
    /// The running session's recording (null when not recording or stopped).
    SessionRecording* recording() const { return stack_.recording(); }
    /// Operator notes (File > Session notes...): stored in the running session and carried to the
    /// session of a restart.
    void setOperatorNotes(const std::string& notes) { stack_.setOperatorNotes(notes); }
    const std::string& operatorNotes() const { return stack_.operatorNotes(); }

signals:
    /// After every successful (re)start: controller() and loop() are the new ones.
    void started();
    /// Before the stack is torn down (controller() still valid).
    void stopping();
    /// A start's warning (real-time scheduling refused, not recording), one sentence.
    void warning(const QString& text);

private:
    void connectHand();
    void connectDiagnostics();
    void attachPlanReview();

    ui::MainWindow& window_;
    ConsoleStack stack_;
    Json config_;
    ui::VirtualMasterDock* hand_ = nullptr;       ///< owned by the window
    ui::DiagnosticsPanel* diagnostics_ = nullptr; ///< owned by the window (in an engineer dock)
    QDockWidget* planDock_ = nullptr;             ///< owned by the window
    ui::PlanReviewPanel* planPanel_ = nullptr;    ///< in planDock_
    QMetaObject::Connection handConnection_;
    std::string error_;
};

} // namespace ns::app
