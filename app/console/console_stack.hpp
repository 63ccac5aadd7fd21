#pragma once
// The console's control stack without widgets: the simulated rig in-process by default; real
// buses over SocketCAN, or loopback buses to a `needlesteer rig-sim` process
// (ConsoleStackOptions::canInterfaces). One start() builds the transports and the stack, boots the
// rig, starts the session recording and the loop, and makes the ConsoleController the window is
// connected to; warnings (real-time set-up, recording) are returned in warnings(), not printed.
//
// Recording (options.record): every start() records a new session file (SessionRecording: the
// recorder thread drains the loop's rings, the window gets its copies). One session holds one
// configuration; with an explicit session path the files of later starts are "stem-2.nss",
// "stem-3.nss", ... (a session file is never replaced).
#include "app/console/session_recording.hpp"
#include "core/config/json_reader.hpp"
#include "core/rt/control_loop.hpp"
#include "core/text/result.hpp"

#include <memory>
#include <string>
#include <vector>

namespace ns::sim {
class SimStack;
}
namespace ns::rig {
class RigStack;
}

namespace ns::app {

class ConsoleController;
class IgtlLink;
class PlanReview;

struct ConsoleStackOptions {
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

    std::string igtl;       ///< "[HOST:]PORT": serve OpenIGTLink (app/console/igtl_link); "" = off
    double igtlRateHz = 30; ///< its send rate
};

/// "can0,can1" -> {"can0", "can1"} (empty items dropped).
std::vector<std::string> splitInterfaces(const std::string& text);

class ConsoleStack {
public:
    explicit ConsoleStack(ConsoleStackOptions options = {});
    ~ConsoleStack();
    ConsoleStack(const ConsoleStack&) = delete;
    ConsoleStack& operator=(const ConsoleStack&) = delete;

    /// Stops what runs, then builds the stack for `config`, boots the rig, starts the recording
    /// and the loop and makes the controller (not yet polling). An Error when it cannot: a bad
    /// configuration names its field, a bus that cannot be opened is named with why ("bus
    /// master: CAN interface 'can7': not found"), a failed boot is "boot failed: <the rig's reason>".
    Status start(const Json& config);
    /// Stops the controller's polling and the loop (the drives of the real rig are switched
    /// off), finishes the recording (result written, file closed). Idempotent.
    void stop();
    /// Why a restart with a new configuration is refused now ("" = it is not): the robot is engaged.
    std::string restartRefusal() const;

    bool active() const { return controller_ || sim_ || hw_; }
    /// What the last start() warned about (real-time scheduling refused, not recording): the
    /// caller shows them; each a sentence without a trailing newline.
    const std::vector<std::string>& warnings() const { return warnings_; }
    const ConsoleStackOptions& options() const { return options_; }
    ConsoleController* controller() const { return controller_.get(); }
    ControlLoop* loop() const;
    sim::SimStack* simStack() const { return sim_.get(); } ///< null unless on the simulated rig
    /// The console's side of either backend (monitors, traces, loop); null when stopped.
    rig::RigStack* rigStack() const;
    SessionRecording* recording() const { return recording_.get(); }
    /// The OpenIGTLink link (options.igtl), null when off or when it could not listen (warnings()).
    IgtlLink* igtl() const { return igtl_.get(); }
    /// The clinician's review of the plans the link received (app/console/plan_review), polled
    /// with the controller; null when the link is off.
    PlanReview* planReview() const { return planReview_.get(); }
    /// The simulated hand's handle position before the loop ran (m; 0 on the real rig).
    double initialHandlePosition() const { return handle0_; }
    /// Operator notes: stored in the running session and carried to the session of the next start.
    void setOperatorNotes(const std::string& notes);
    const std::string& operatorNotes() const { return options_.session.operatorNotes; }

private:
    Status startSimulated(const Json& config);
    Status startHardware(const Json& config);
    /// The common tail: recording, loop, controller.
    template <class Stack> void startLoop(Stack& stack, const Json& config, std::string backend);
    void startIgtl(const ControlLoop& loop, const ControlCycleConfig& cycle);

    ConsoleStackOptions options_;
    std::unique_ptr<sim::SimStack> sim_;
    struct Hardware;
    std::unique_ptr<Hardware> hw_;
    std::unique_ptr<SessionRecording> recording_;
    std::unique_ptr<ConsoleController> controller_;
    std::unique_ptr<IgtlLink> igtl_;         // reads the loop's snapshot: reset before the stack
    std::unique_ptr<PlanReview> planReview_; // uses igtl_, controller_ and recording_: reset first
    std::vector<std::string> warnings_;
    double handle0_ = 0;
};

} // namespace ns::app
