#pragma once
// The console's side of the control loop (Qt Core, no widgets): operator requests (its slots)
// become OperatorCommands on the loop's command queue, and at display rate (a QTimer on the GUI
// thread) the loop's snapshot becomes the ConsoleViewState the widgets draw (signals; the window
// is connected by app/window/console_window.hpp's connectWindow), with the 1 kHz
// samples and the events drained from the loop's rings (the GUI thread is their single
// consumer), or, while a session is recorded, from the recorder's copies of them
// (setRecording(): the recorder thread is then the rings' single consumer). It translates; the
// control cycle decides; the notices, ticked steps and allowed actions are the app layer's
// (operator_text, view_state_builder), read from the supervisor's table.
#include "app/console/operator_text.hpp"
#include "app/console/view_state_builder.hpp"
#include "core/control/control_cycle.hpp"
#include "core/rt/control_loop.hpp"

#include <QElapsedTimer>
#include <QObject>
#include <QTimer>
#include <array>
#include <functional>
#include <string>
#include <vector>

namespace ns::app {

class SessionRecording;

class ConsoleController : public QObject {
    Q_OBJECT
public:
    static constexpr int kDisplayIntervalMs = 33; ///< ~30 Hz
    /// After an operator input (inputArrived) the snapshot is polled this often (ms) for
    /// kInputBurstMs, so that the first frame showing the input's effect is not held back by up
    /// to a whole display interval; then the display rate again.
    static constexpr int kInputPollIntervalMs = 8;
    static constexpr int kInputBurstMs = 300;

    explicit ConsoleController(ControlLoop& loop, QObject* parent = nullptr);

    void setBackendName(const std::string& name) { view_.status.backend = name; }
    /// The configured tolerances and guards the snapshot does not carry (defaults: the defaults).
    void setLimits(const OperatorLimits& limits) { limits_ = limits; }
    /// Reads the limits from the cycle's configuration.
    void setLimits(const ControlCycleConfig& config)
    {
        limits_.procedure = config.control.procedure.steps;
        limits_.retractedDepth = config.control.safety.retractedDepth;
    }
    /// The targeting view's tolerance and scaling (app/console/guidance), from the configuration.
    void setGuidanceParams(const ui::GuidanceParams& params) { view_.guidance.params = params; }
    /// Drain the recording's display copies instead of the loop's rings, feed it the snapshots
    /// and events (plan, result) and show its state (session line, recording fault). Null: the
    /// loop's rings. Set before start(); the recording must outlive the controller's polling.
    void setRecording(SessionRecording* recording) { recording_ = recording; }
    /// Fills more of the status view state every poll, after the recording's lines (the
    /// OpenIGTLink link's counters); empty: none.
    void setStatusSource(std::function<void(ui::StatusViewState&)> fill) { statusSource_ = std::move(fill); }
    /// Polls at display rate (kDisplayIntervalMs by default).
    void start(int intervalMs = kDisplayIntervalMs);
    void stop();
    /// The interval the poll timer runs at now (ms): the display rate, or kInputPollIntervalMs
    /// during an input burst; 0 when stopped.
    int pollIntervalMs() const { return timer_.isActive() ? timer_.interval() : 0; }

    const ControlSnapshot& snapshot() const { return snapshot_; }
    /// Restarts the loop statistics' window (e.g. at a measurement phase); the snapshots published
    /// after it carry the returned epoch in `loop.window.epoch`.
    std::uint64_t restartLoopStatsWindow() { return loop_.restartStatsWindow(); }
    const ui::ConsoleViewState& viewState() const { return view_; }
    std::uint64_t commandsRefused() const { return refused_; } ///< queue full
    std::uint64_t samplesDrained() const { return samplesDrained_; }
    std::uint64_t eventsDrained() const { return eventsDrained_; }
    /// The latest operator-action event (e.g. why a request was refused), plain words.
    const std::string& lastOperatorMessage() const { return lastOperatorMessage_; }

public slots:
    /// Reads the snapshot, drains the rings, builds the view state; emits samplesTaken, eventTaken, polled.
    void poll();
    /// The operator moved the master or pressed a control (the virtual master's keys, a button):
    /// poll at kInputPollIntervalMs for the next kInputBurstMs (each input extends it).
    void inputArrived();

    void engage(bool on);
    void clutch(bool held);
    void lockOrientation(bool lock);
    void nextStep();
    void retract();
    void setTarget(double x, double y, double z); ///< m, RCM frame
    void emergencyStop();
    /// Releases the latched emergency stop (a deliberate action of its own; Re-arm follows).
    void releaseEmergencyStop();
    void rearm();
    void send(const ns::OperatorCommand& command);

signals:
    /// Every poll, after the snapshot was read and the view state built (viewState()).
    void polled();
    /// The 1 kHz samples drained in this poll (the force plot), before polled().
    void samplesTaken(const ns::ControlSample* samples, std::size_t count);
    /// Each event drained in this poll (marks, the event list), before polled().
    void eventTaken(const ns::SessionEvent& event);

private:
    void send(OperatorAction action, std::uint8_t arg = 0, std::array<double, 3> value = {});
    void takeEvent(const SessionEvent& e);
    /// Step completion and the notice of one procedure / operator event (after the snapshot).
    void readEvent(const SessionEvent& e);
    std::size_t popSamples();
    void drainEvents();

    ControlLoop& loop_;
    SessionRecording* recording_ = nullptr;
    std::function<void(ui::StatusViewState&)> statusSource_;
    QTimer timer_;
    int intervalMs_ = kDisplayIntervalMs; ///< the display rate given to start()
    QElapsedTimer burstClock_;            ///< since the last input of a burst (invalid: no burst)
    ControlSnapshot snapshot_{};
    OperatorLimits limits_{};
    OperatorState op_{}; ///< snapshot_ with the limits and guard facts
    ui::ConsoleViewState view_;
    std::array<ControlSample, 256> sampleBuffer_{};
    std::uint64_t refused_ = 0;
    std::uint64_t samplesDrained_ = 0;
    std::uint64_t eventsDrained_ = 0;
    std::uint32_t completed_ = 0;
    std::uint32_t epoch_ = 0;
    std::string lastReason_;
    std::string lastOperatorMessage_;
    std::vector<SessionEvent> toNotice_; ///< this poll's procedure and operator events
    std::string notice_;                 ///< shown in the Now panel and the status bar
    bool noticeFollowsState_ = false;    ///< cleared when the safety state changes (else: the step)
    int noticeAge_ = 0;                  ///< polls since set; the state/step it belongs to is taken at 3
    SafetyState noticeState_ = SafetyState::Off;
    ProcedureStep noticeStep_ = ProcedureStep::SetTargetAndEntry;
    void setNotice(std::string text, bool followsState);
    void ageNotice();
    QElapsedTimer rateClock_;
    std::uint64_t rateCycles_ = 0;
    double rateHz_ = 0;
};

} // namespace ns::app
