#pragma once
// The one transport interface: send, non-blocking receive with a timestamp, filters,
// error frames and statistics. Implementations: SocketCAN, the in-process virtual bus,
// and a loopback between processes on this machine.
#include "hardware/can/can_frame.hpp"

#include <cstdint>
#include <span>
#include <string>

namespace ns::can {

/// As SocketCAN's struct can_filter: a frame passes when (frame.id & mask) == (id & mask).
/// `extendedOnly` / `standardOnly` are expressed by setting CAN_EFF_FLAG bits in id and mask
/// the way SocketCAN does; here a plain 11/29-bit match is enough for the console.
struct CanFilter {
    std::uint32_t id = 0;
    std::uint32_t mask = 0;
    bool invert = false; ///< CAN_INV_FILTER
};

enum class BusState : std::uint8_t { ErrorActive, ErrorWarning, ErrorPassive, BusOff };
const char* toString(BusState s);

struct TransportStats {
    std::uint64_t txFrames = 0;
    std::uint64_t rxFrames = 0;
    std::uint64_t txDropped = 0; ///< send refused (queue full, bus-off, would block)
    std::uint64_t rxDropped = 0; ///< receive queue overflow / kernel drops
    std::uint64_t errorFrames = 0;
    std::uint64_t busOffEvents = 0;
    std::uint64_t filteredOut = 0; ///< frames that did not pass the filters (where counted)
    BusState state = BusState::ErrorActive;
};

enum class SendResult : std::uint8_t { Ok, WouldBlock, BusOff, Invalid, Error };

class CanTransport {
public:
    virtual ~CanTransport() = default;
    /// Queues one frame for the bus; never blocks.
    virtual SendResult send(const CanFrame& frame) = 0;
    /// Takes one received frame if there is one (returns false otherwise); never blocks.
    virtual bool receive(CanFrame& frame) = 0;
    /// Replaces the receive filters; an empty list receives everything.
    virtual void setFilters(std::span<const CanFilter> filters) = 0;
    /// CAN_ERR_* class bits whose error frames are delivered (0 = none).
    virtual void setErrorMask(std::uint32_t mask) = 0;
    virtual TransportStats stats() const = 0;
    /// Interface name for traces (e.g. "can0", "vbus-master").
    virtual std::string name() const = 0;
    /// A file descriptor to poll for readability, or -1 when the transport has none.
    virtual int pollFd() const { return -1; }
};

/// A transport that forwards everything to another one: the base of the decorators (tracing,
/// monitoring), which override what they watch.
class ForwardingTransport : public CanTransport {
public:
    explicit ForwardingTransport(CanTransport& inner) : inner_(inner) {}
    SendResult send(const CanFrame& frame) override { return inner_.send(frame); }
    bool receive(CanFrame& frame) override { return inner_.receive(frame); }
    void setFilters(std::span<const CanFilter> filters) override { inner_.setFilters(filters); }
    void setErrorMask(std::uint32_t mask) override { inner_.setErrorMask(mask); }
    TransportStats stats() const override { return inner_.stats(); }
    std::string name() const override { return inner_.name(); }
    int pollFd() const override { return inner_.pollFd(); }
    CanTransport& inner() { return inner_; }

protected:
    CanTransport& inner_;
};

/// True when the frame passes the filter list (empty list passes everything).
bool passesFilters(const CanFrame& frame, std::span<const CanFilter> filters);

} // namespace ns::can
