#pragma once
// An in-process CAN bus: any number of endpoints, deterministic delivery order (send order),
// an optional bit-rate model (a frame occupies the wire for its bit time, so bus load and
// latency are real), and fault hooks for tests (drop, delay, corrupt, bus-off).
//
// Thread-safe: the simulated rig may run on its own thread. The internal mutex stands for the
// kernel's socket layer; it is never shared with the GUI. All queues are preallocated: send()
// and receive() do not allocate.
#include "hardware/can/transport.hpp"

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <vector>

namespace ns::can {

/// Time source of a bus: CLOCK_MONOTONIC by default, or a simulated clock for faster-than-real-time runs.
class BusClock {
public:
    virtual ~BusClock() = default;
    virtual std::int64_t nowNs() const = 0;
};

class MonotonicClock final : public BusClock {
public:
    std::int64_t nowNs() const override;
};

/// A clock that only moves when told: scenarios step it once per control period.
class ManualClock final : public BusClock {
public:
    std::int64_t nowNs() const override { return now_.load(std::memory_order_acquire); }
    void set(std::int64_t ns) { now_.store(ns, std::memory_order_release); }
    void advance(std::int64_t ns) { now_.fetch_add(ns, std::memory_order_acq_rel); }

private:
    std::atomic<std::int64_t> now_{0};
};

struct BitTiming {
    bool model = false;          ///< false: frames arrive at once and take no wire time
    double nominalBitrate = 1e6; ///< bit/s, arbitration phase (and classic frames)
    double dataBitrate = 5e6;    ///< bit/s, FD data phase when BRS is set
    bool fd = true;              ///< false: a classic-only bus, FD frames are refused (SendResult::Invalid)
};

/// Wire time of one frame (ns) at the given timing, with worst-case bit stuffing.
std::int64_t frameWireTimeNs(const CanFrame& frame, const BitTiming& timing);

/// What a fault hook decides for one frame on its way through the bus.
struct FaultDecision {
    bool drop = false;
    std::int64_t extraDelayNs = 0;
    bool corrupt = false; ///< deliver with the payload changed by `corruptor` (tests of malformed-frame handling)
};
using FaultHook = std::function<FaultDecision(const CanFrame&)>;

class VirtualEndpoint;

class VirtualBus : public std::enable_shared_from_this<VirtualBus> {
public:
    static std::shared_ptr<VirtualBus> create(std::string name, BitTiming timing = {},
                                              std::shared_ptr<BusClock> clock = nullptr,
                                              std::size_t queueCapacity = 4096);

    /// A new endpoint (a node's or the console's socket). Frames are not looped back to the sender.
    std::unique_ptr<VirtualEndpoint> connect(std::string endpointName);

    const std::string& name() const { return name_; }
    const BitTiming& timing() const { return timing_; }
    BusClock& clock() const { return *clock_; }

    // Fault hooks, for tests and fault injection.
    void setDropProbability(double p, std::uint32_t seed = 1);
    void setExtraDelay(std::int64_t ns);
    /// Evaluated for every frame (after drop/delay), with the bus lock held: it must not call the bus.
    void setFaultHook(FaultHook hook);
    void setCorruptor(std::function<void(CanFrame&)> corruptor);
    void setBusOff(bool off); ///< bus-off: sends fail; error frames to listeners
    bool busOff() const;

    /// Time the wire was busy since creation (ns) and frames carried; load = busy / elapsed.
    std::int64_t busyNs() const;
    std::uint64_t framesCarried() const;
    std::uint64_t framesDropped() const;

private:
    friend class VirtualEndpoint;
    struct InFlight {
        CanFrame frame;
        std::int64_t deliverAtNs = 0;
        const VirtualEndpoint* from = nullptr;
    };

    VirtualBus(std::string name, BitTiming timing, std::shared_ptr<BusClock> clock, std::size_t capacity);
    SendResult send(const VirtualEndpoint* from, const CanFrame& frame);
    void pumpLocked(std::int64_t now);
    void deliverLocked(const InFlight& item);
    void broadcastErrorLocked(std::uint32_t errClass, std::int64_t now);
    void detach(VirtualEndpoint* endpoint);

    std::string name_;
    BitTiming timing_;
    std::shared_ptr<BusClock> clock_;
    mutable std::mutex mutex_;
    std::vector<VirtualEndpoint*> endpoints_;
    std::vector<InFlight> inFlight_; ///< ring buffer
    std::size_t head_ = 0, count_ = 0;
    std::int64_t wireFreeAtNs_ = 0;
    std::int64_t busyNs_ = 0;
    std::uint64_t carried_ = 0, dropped_ = 0;
    double dropProbability_ = 0;
    std::mt19937 rng_{1};
    std::int64_t extraDelayNs_ = 0;
    FaultHook hook_;
    std::function<void(CanFrame&)> corruptor_;
    bool busOff_ = false;
    std::size_t capacity_;
};

class VirtualEndpoint final : public CanTransport {
public:
    ~VirtualEndpoint() override;
    SendResult send(const CanFrame& frame) override;
    bool receive(CanFrame& frame) override;
    void setFilters(std::span<const CanFilter> filters) override;
    void setErrorMask(std::uint32_t mask) override;
    TransportStats stats() const override;
    std::string name() const override { return name_; }
    VirtualBus& bus() { return *bus_; }

private:
    friend class VirtualBus;
    VirtualEndpoint(std::shared_ptr<VirtualBus> bus, std::string name, std::size_t capacity);
    bool enqueueLocked(const CanFrame& frame); ///< called by the bus with its mutex held

    std::shared_ptr<VirtualBus> bus_;
    std::string name_;
    std::vector<CanFilter> filters_;
    std::uint32_t errorMask_ = 0;
    std::vector<CanFrame> rx_; ///< ring buffer, guarded by the bus mutex
    std::size_t rxHead_ = 0, rxCount_ = 0;
    TransportStats stats_;
};

} // namespace ns::can
