#include "core/session/replay_cursor.hpp"

#include <algorithm>

namespace ns {

ReplayCursor::ReplayCursor(const SessionReader& reader) : reader_(reader)
{
    time_ = startTime();
    locate();
}

void ReplayCursor::seek(double t)
{
    time_ = empty() ? 0 : std::clamp(t, startTime(), endTime());
    locate();
}

bool ReplayCursor::advance(double dt)
{
    const double wanted = time_ + dt;
    seek(wanted);
    return time_ == wanted;
}

void ReplayCursor::tick(double wallDt)
{
    if (!playing_) return;
    advance(wallDt * speed_);
    if (atEnd()) playing_ = false;
}

void ReplayCursor::locate()
{
    const auto& events = reader_.events();
    eventCount_ =
        static_cast<std::size_t>(std::upper_bound(events.begin(), events.end(), time_,
                                                  [](double t, const SessionEvent& e) { return t < e.time; }) -
                                 events.begin());
    if (empty()) return;
    const auto& blocks = reader_.blocks();
    std::size_t want = blockIndex_;
    // Play forward usually stays in the block or moves to the next: check those before searching.
    if (want >= blocks.size() || time_ < blocks[want].tStart ||
        (want + 1 < blocks.size() && time_ >= blocks[want + 1].tStart)) {
        if (want + 1 < blocks.size() && time_ >= blocks[want + 1].tStart &&
            (want + 2 >= blocks.size() || time_ < blocks[want + 2].tStart)) {
            ++want;
        } else {
            want = reader_.blockAt(time_);
        }
    }
    if (want != blockIndex_) {
        block_.clear();
        blockStatus_ = reader_.readBlock(want, block_); // damaged: block_ stays empty, not read again
        blockIndex_ = want;
        sampleIndex_ = 0;
    }
    const auto it = std::upper_bound(block_.begin(), block_.end(), time_,
                                     [](double t, const ControlSample& s) { return t < s.time; });
    sampleIndex_ = it == block_.begin() ? 0 : static_cast<std::size_t>(it - block_.begin()) - 1;
}

const ControlSample& ReplayCursor::current() const
{
    return block_.empty() ? none_ : block_[sampleIndex_];
}

std::span<const SessionEvent> ReplayCursor::eventsUpToNow() const
{
    return std::span<const SessionEvent>(reader_.events().data(), eventCount_);
}

std::span<const SessionEvent> ReplayCursor::eventsSince(double t0) const
{
    const auto all = eventsUpToNow();
    const auto it =
        std::upper_bound(all.begin(), all.end(), t0, [](double t, const SessionEvent& e) { return t < e.time; });
    return all.subspan(static_cast<std::size_t>(it - all.begin()));
}

} // namespace ns
