#pragma once
// Replays a recorded session in the console's window, no rig: a ReplayCursor over the session
// file gives the sample in force and the events so far at the replay time; at display rate the
// controller turns them into the ConsoleViewState the window draws (through the live path's
// fillViewState, from a snapshot rebuilt from the recorded sample and plan) and hands the
// window the samples and events since the previous frame (force plot, trajectory). Play advances
// the replay time by speed x wall time (an injectable clock); seeking back, or far forward,
// clears the force plot and the trajectory and refills them from the window before the new
// time. The plan drawn is the one in force at the replay time (core/session/session_summary's
// sessionPlans: each "target set" event), none before the first was set. Stepping to the
// previous/next event says which event it was (lastEventLine(), eventReached()). Non-widget
// logic: runs offscreen without a window.
#include "core/control/control_cycle.hpp"
#include "core/session/replay_cursor.hpp"
#include "core/session/session_reader.hpp"
#include "core/session/session_summary.hpp"
#include "ui/view_state.hpp"

#include <QObject>
#include <QTimer>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace ns::ui {
class MainWindow;
} // namespace ns::ui

namespace ns::app {

/// The loop's snapshot as far as a recorded sample tells it: state, clutch, clamps, step from
/// the sample; the target and the procedure's measurements from the plan; faults not included.
ControlSnapshot snapshotFromSample(const ControlSample& sample, const SessionPlan& plan, int corrections,
                                   double forceLimit);

class ReplayController : public QObject {
    Q_OBJECT
public:
    static constexpr int kDisplayIntervalMs = 33;  ///< ~30 Hz
    static constexpr double kRefillSeconds = 60.0; ///< history refilled after a seek (plot and trajectory)
    static constexpr double kMinSpeed = 0.25;
    static constexpr double kMaxSpeed = 8.0;
    /// Monotonic wall-clock seconds.
    using Clock = std::function<double()>;

    /// Replays the session `reader` opened (SessionReader::open says why a file cannot be).
    explicit ReplayController(SessionReader reader, QObject* parent = nullptr);
    ~ReplayController() override;

    /// Replaces the wall clock (tests drive time by hand).
    void setClock(Clock clock);
    /// Puts the window in replay mode and draws the current time into it on every tick().
    void attach(ui::MainWindow* window);
    /// Ticks at display rate on a QTimer.
    void start(int intervalMs = kDisplayIntervalMs);
    void stop();

    const SessionReader& reader() const { return *reader_; }
    const ReplayCursor& cursor() const { return *cursor_; }
    const std::string& path() const { return reader_->path(); }
    /// The state drawn by the last tick() (or the last seek when not ticking).
    const ui::ConsoleViewState& viewState() const { return view_; }
    double time() const { return cursor_->time(); }
    double startTime() const { return cursor_->startTime(); }
    double endTime() const { return cursor_->endTime(); }
    bool playing() const { return cursor_->playing(); }
    double speed() const { return cursor_->speed(); }
    bool atEnd() const { return cursor_->atEnd(); }
    std::span<const SessionEvent> eventsSoFar() const { return cursor_->eventsUpToNow(); }
    const ControlSample& currentSample() const { return cursor_->current(); }
    /// Samples handed to the window since its traces were last cleared, and how often they were.
    std::uint64_t samplesShown() const { return samplesShown_; }
    int refills() const { return refills_; }
    double forceLimit() const { return forceLimit_; }
    /// The plan in force at session time t (invalid before the first plan was set).
    SessionPlan planAt(double t) const;
    /// The last event stepped to with previous/next, in words (empty before any step).
    const QString& lastEventLine() const { return lastEventLine_; }
    /// The operator's notes of the session ("" when none).
    QString notes() const { return QString::fromStdString(reader_->info().operatorNotes); }

public slots:
    /// Reads the clock; when playing advances by speed x the wall time since the last tick
    /// (pausing at the end); presents the state of the replay time.
    void tick();
    void play();
    void pause();
    void togglePlay();
    /// Goes to session time t (s, clamped to the recording) and presents it.
    void seek(double t);
    /// Clamped to [kMinSpeed, kMaxSpeed].
    void setSpeed(double speed);
    /// Goes to the next (previous) event's time.
    void stepToNextEvent();
    void stepToPreviousEvent();
    /// Seeks to event i of reader().events() and says which it was.
    void seekToEvent(int index);

signals:
    void timeChanged(double t);
    void playingChanged(bool playing);
    void speedChanged(double speed);
    /// Playing reached the end of the recording.
    void finished();
    /// Previous/next event or seekToEvent() went to event `index`, described by `line`.
    void eventReached(int index, const QString& line);

private:
    void present();
    void feedWindow(double t);
    void refillWindow(double t);
    void updateViewState();

    std::unique_ptr<SessionReader> reader_;
    std::unique_ptr<ReplayCursor> cursor_;
    Clock clock_;
    double lastWall_ = 0;
    ui::MainWindow* window_ = nullptr;
    QTimer timer_;
    ui::ConsoleViewState view_;
    double forceLimit_ = 4.0;
    double shownUpTo_ = 0;   ///< samples with time <= this are in the window's traces
    bool needRefill_ = true; ///< the traces must be rebuilt for the current time
    std::uint64_t samplesShown_ = 0;
    int refills_ = 0;
    std::vector<ControlSample> buffer_;
    std::vector<TimedPlan> plans_;
    QString lastEventLine_;
    int lastEventIndex_ = -1;
};

} // namespace ns::app
