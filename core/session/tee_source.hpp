#pragma once
// A source that hands on what it pops and leaves a copy in a second SPSC ring: the recorder
// thread stays the single consumer of the control loop's rings (every sample stored) and
// re-publishes each one for another reader (the console's display). The copy ring's producer is
// the thread that calls pop() (the recorder's); when it is full the copy is dropped and counted
// by that ring (the display may lose samples under load, the recorder never does).
#include "core/session/sample_source.hpp"

namespace ns {

/// `Ring` has a producer-side `bool push(const T&)` and `std::uint64_t overflowCount() const`
/// (core/rt's SpscRing).
template <class Source, class Item, class Ring> class TeeSource : public Source {
public:
    TeeSource(Source& upstream, Ring& copy) : upstream_(upstream), copy_(copy) {}
    std::size_t pop(std::span<Item> out) override
    {
        const std::size_t n = upstream_.pop(out);
        for (std::size_t i = 0; i < n; ++i)
            copy_.push(out[i]);
        return n;
    }
    /// The upstream's losses (the recorder's); the copy's are copyDropped().
    std::uint64_t overflowCount() const override { return upstream_.overflowCount(); }
    std::uint64_t copyDropped() const { return copy_.overflowCount(); }

private:
    Source& upstream_;
    Ring& copy_;
};

template <class Ring> using TeeSampleSource = TeeSource<SampleSource, ControlSample, Ring>;
template <class Ring> using TeeEventSource = TeeSource<EventSource, SessionEvent, Ring>;

} // namespace ns
