#pragma once
// Adapters from the control loop's lock-free SPSC rings to the recorder's sources. Any ring with
// a consumer-side `std::size_t popBatch(T* out, std::size_t maxCount)` and an
// `std::uint64_t overflowCount() const` fits (core/rt's SpscRing does).
#include "core/session/sample_source.hpp"

namespace ns {

template <class Ring> class RingSampleSource : public SampleSource {
public:
    explicit RingSampleSource(Ring& ring) : ring_(ring) {}
    std::size_t pop(std::span<ControlSample> out) override { return ring_.popBatch(out.data(), out.size()); }
    std::uint64_t overflowCount() const override { return ring_.overflowCount(); }

private:
    Ring& ring_;
};

template <class Ring> class RingEventSource : public EventSource {
public:
    explicit RingEventSource(Ring& ring) : ring_(ring) {}
    std::size_t pop(std::span<SessionEvent> out) override { return ring_.popBatch(out.data(), out.size()); }
    std::uint64_t overflowCount() const override { return ring_.overflowCount(); }

private:
    Ring& ring_;
};

} // namespace ns
