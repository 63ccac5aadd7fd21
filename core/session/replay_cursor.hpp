#pragma once
// Replays a recorded session for the GUI: a session clock that can be sought, advanced (by the
// GUI's frame time times the replay speed), paused and played; gives the sample in force at the
// current time and the events that have happened up to it. Decodes one block at a time.
#include "core/session/session_reader.hpp"

#include <span>
#include <vector>

namespace ns {

class ReplayCursor {
public:
    /// Starts paused at the first sample. The reader must outlive the cursor.
    explicit ReplayCursor(const SessionReader& reader);

    /// Moves to session time t (s), clamped to [first sample, last sample].
    void seek(double t);
    /// Moves by dt session seconds (negative goes back); returns false when clamped at an end.
    bool advance(double dt);
    /// For a GUI timer: advances by wallDt * speed() when playing; pauses at the end.
    void tick(double wallDt);

    void play() { playing_ = !empty(); }
    void pause() { playing_ = false; }
    bool playing() const { return playing_; }
    /// Replay speed factor (> 0; e.g. 0.25, 1, 4).
    void setSpeed(double speed) { speed_ = speed > 0 ? speed : speed_; }
    double speed() const { return speed_; }

    bool empty() const { return reader_.blocks().empty(); }
    double time() const { return time_; }
    double startTime() const { return reader_.info().firstSampleTime; }
    double endTime() const { return reader_.info().lastSampleTime; }
    bool atEnd() const { return empty() || time_ >= endTime(); }

    /// The newest sample with sample.time <= time() (the first sample before the start).
    const ControlSample& current() const;
    /// Every event with event.time <= time(), in time order.
    std::span<const SessionEvent> eventsUpToNow() const;
    /// Events with t0 < event.time <= time() (e.g. those since the previous frame).
    std::span<const SessionEvent> eventsSince(double t0) const;
    /// The error of the last block the cursor read, if it was damaged (current() is then the
    /// first sample's neutral value until the cursor moves into a sound block); ok otherwise.
    const Status& blockStatus() const { return blockStatus_; }

private:
    void locate();

    const SessionReader& reader_;
    double time_ = 0;
    double speed_ = 1;
    bool playing_ = false;
    std::size_t blockIndex_ = static_cast<std::size_t>(-1);
    std::vector<ControlSample> block_;
    std::size_t sampleIndex_ = 0;
    std::size_t eventCount_ = 0;
    ControlSample none_{};
    Status blockStatus_;
};

} // namespace ns
