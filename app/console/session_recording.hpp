#pragma once
// The console's session recording: one session file per run of the control stack. The
// Recorder thread is the single consumer of the loop's sample and event rings (every sample
// stored, ring overflow counted by the loop) and re-publishes each sample and event into the
// display rings the ConsoleController drains on the GUI thread (TeeSampleSource): a slow GUI
// loses display samples (counted, displayDropped()), never recorded ones. Watches the loop's
// snapshots for the plan (the target when the operator sets it) and the result (target reached,
// final tip-to-target distance, final depth), written when the run ends. A write error (disk
// full) becomes a fault in the status panel; control goes on.
#include "core/config/json_reader.hpp"
#include "core/control/control_cycle.hpp"
#include "core/rt/control_loop.hpp"
#include "core/rt/spsc_ring.hpp"
#include "core/session/recorder.hpp"
#include "core/session/ring_source.hpp"
#include "core/session/tee_source.hpp"
#include "ui/view_state.hpp"

#include <ctime>
#include <memory>
#include <string>

namespace ns::app {

struct SessionRecordingOptions {
    std::string path;              ///< the file ("" = a new file in `directory`, named by the UTC start time)
    std::string directory;         ///< "" = defaultDirectory()
    std::string operatorNotes;     ///< the notes the session starts with
    std::int64_t maxPageCount = 0; ///< > 0: cap the file's size (tests: a "full disk")
};

class SessionRecording {
public:
    static constexpr std::size_t kDisplaySampleRing = 1u << 13; ///< 8 s at 1 kHz
    static constexpr std::size_t kDisplayEventRing = 1u << 10;
    using DisplaySampleRing = SpscRing<ControlSample, kDisplaySampleRing>;
    using DisplayEventRing = SpscRing<SessionEvent, kDisplayEventRing>;

    /// $XDG_DATA_HOME/needlesteer/sessions, else ~/.local/share/needlesteer/sessions.
    static std::string defaultDirectory();
    /// "session-YYYYMMDD-HHMMSSZ.nss" for a UTC time.
    static std::string fileNameFor(std::time_t utc);
    /// `wanted` if no such file exists, else the first free "stem-2.ext", "stem-3.ext", ...
    /// (a recording never replaces a session file).
    static std::string unusedPath(const std::string& wanted);

    /// The loop must not have started yet (or its rings are drained by nobody else).
    SessionRecording(ControlLoop& loop, const Json& config, SessionRecordingOptions options);
    ~SessionRecording();
    SessionRecording(const SessionRecording&) = delete;
    SessionRecording& operator=(const SessionRecording&) = delete;

    /// Creates the file (and its folder) and starts the recorder thread. False with error() if
    /// the file cannot be created: the console runs on unrecorded and shows it as a fault (the
    /// display then drains the loop's rings directly).
    bool start();
    /// Writes the result, stops the recorder (drains what is left) and closes the file. The
    /// loop must have stopped. Idempotent.
    void finish();

    /// GUI thread, every poll: the plan when the target is set or changes, the result's numbers.
    void observe(const ControlSnapshot& snapshot);
    /// GUI thread: every event the display drains (target reached is an event).
    void observeEvent(const SessionEvent& event);
    void setOperatorNotes(const std::string& notes);
    /// The navigation link's log (app/console/plan_review): a Note event at `time` (s), its text
    /// starting "navigation link "; a text over an event's 119 bytes goes on in further notes
    /// "navigation link ... REST". GUI thread.
    void recordNavigation(double time, const std::string& text);
    /// The image guidance's records (issue 12): a JSON text at `time` (s) in Note events under
    /// `prefix` (core/session/session_notes: kImagePlanNote, kImageRegistrationNote), read back
    /// whole by imageGuidanceOf(). GUI thread; nothing without a recording.
    void recordImageGuidance(double time, const char* prefix, const std::string& json);
    const std::string& operatorNotes() const { return notes_; }

    /// What the display drains: the copies (recording) or the loop's rings (not recording).
    SampleSource& displaySamples();
    EventSource& displayEvents();
    std::uint64_t displayDropped() const; ///< samples the display ring could not take

    bool recording() const { return recorder_ != nullptr; }
    const std::string& path() const { return path_; }
    const std::string& error() const { return error_; }
    RecorderStatus status() const;
    /// The result as it stands (written by finish()).
    SessionResult result() const;
    /// The session line and, after a recording fault, a fault row (control is not affected).
    void fillStatus(ui::StatusViewState& status) const;

private:
    Json config_;
    SessionRecordingOptions options_;
    std::string path_, error_, notes_;
    double targetTolerance_ = 0.001;
    RingSampleSource<ControlLoop::SampleRing> loopSamples_;
    RingEventSource<ControlLoop::EventRing> loopEvents_;
    std::unique_ptr<DisplaySampleRing> displaySampleRing_;
    std::unique_ptr<DisplayEventRing> displayEventRing_;
    std::unique_ptr<RingSampleSource<DisplaySampleRing>> displaySamples_;
    std::unique_ptr<RingEventSource<DisplayEventRing>> displayEvents_;
    std::unique_ptr<TeeSampleSource<DisplaySampleRing>> teeSamples_;
    std::unique_ptr<TeeEventSource<DisplayEventRing>> teeEvents_;
    std::unique_ptr<Recorder> recorder_;
    // Plan and result.
    bool planSet_ = false;
    std::array<double, 3> plannedTarget_{};
    bool targetReached_ = false;
    bool inserted_ = false;  ///< the needle went in under this plan
    double deepest_ = 0;     ///< m, deepest needle depth under this plan
    double tipToTarget_ = 0; ///< m, at the deepest point (or now, before any insertion)
    double finalDepth_ = 0;  ///< m
    bool finished_ = false;
};

} // namespace ns::app
