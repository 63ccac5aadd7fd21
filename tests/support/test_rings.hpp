#pragma once
// The control loop's own sample and event rings (core/rt/spsc_ring.hpp) behind the recorder's
// source interfaces (the adapters of core/session/ring_source.hpp), for the session tests and
// benchmark.
#include "core/rt/spsc_ring.hpp"
#include "core/session/ring_source.hpp"
#include "core/session/session_types.hpp"

#include <cstddef>
#include <thread>

namespace ns::test {

/// Producer side: waits (yielding) until the ring has room, then pushes (nothing is counted as
/// an overflow); for accelerated runs that must not lose a sample.
template <class Ring, class T> void pushWaiting(Ring& ring, const T& v)
{
    while (ring.size() >= Ring::capacity())
        std::this_thread::yield();
    ring.push(v);
}

/// Sample and event rings seen by the recorder through its source interfaces.
template <std::size_t SampleCapacity = 4096, std::size_t EventCapacity = 256>
struct TestRings : SampleSource, EventSource {
    SpscRing<ControlSample, SampleCapacity> samples;
    SpscRing<SessionEvent, EventCapacity> events;
    RingSampleSource<SpscRing<ControlSample, SampleCapacity>> sampleSource{samples};
    RingEventSource<SpscRing<SessionEvent, EventCapacity>> eventSource{events};
    std::size_t pop(std::span<ControlSample> out) override { return sampleSource.pop(out); }
    std::size_t pop(std::span<SessionEvent> out) override { return eventSource.pop(out); }
    std::uint64_t overflowCount() const override { return samples.overflowCount() + events.overflowCount(); }
};

} // namespace ns::test
