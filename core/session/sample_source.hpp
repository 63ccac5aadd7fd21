#pragma once
// Where the recorder pulls its data from: the control loop's sample ring (and event ring), or
// a generator in tests and in `needlesteer session synth`. Only the consumer side is seen here,
// so any lock-free SPSC ring fits behind a three-line adapter.
#include "core/session/session_types.hpp"

#include <cstddef>
#include <cstdint>
#include <span>

namespace ns {

/// Consumer end of the per-cycle sample stream. Called from the recorder thread only.
class SampleSource {
public:
    virtual ~SampleSource() = default;
    /// Moves up to out.size() samples, oldest first, into out; returns how many (0 = none now).
    virtual std::size_t pop(std::span<ControlSample> out) = 0;
    /// Samples the producer could not hand over (ring full) since the start; 0 if not counted.
    virtual std::uint64_t overflowCount() const { return 0; }
};

/// Consumer end of the event stream of the real-time side (state transitions, faults, punctures).
class EventSource {
public:
    virtual ~EventSource() = default;
    virtual std::size_t pop(std::span<SessionEvent> out) = 0;
    virtual std::uint64_t overflowCount() const { return 0; }
};

} // namespace ns
