#include "hardware/can/virtual_bus.hpp"

#include "hardware/can/bus_load.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <linux/can/error.h>

namespace ns::can {

std::int64_t MonotonicClock::nowNs() const
{
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

std::int64_t frameWireTimeNs(const CanFrame& frame, const BitTiming& timing)
{
    if (!timing.model) return 0;
    // A remote frame carries a DLC but no data field.
    const unsigned payload = frame.rtr ? 0u : frame.len;
    // The same worst-case frame lengths as the bus-load figures (bus_load.hpp), so the
    // simulated wire and check-config agree.
    const double seconds = frame.fd ? fdFrameTimeS(payload, timing.nominalBitrate, timing.dataBitrate, frame.brs,
                                                   frame.extended)
                                    : classicFrameTimeS(payload, timing.nominalBitrate, frame.extended);
    return static_cast<std::int64_t>(seconds * 1e9 + 0.5);
}

std::shared_ptr<VirtualBus> VirtualBus::create(std::string name, BitTiming timing, std::shared_ptr<BusClock> clock,
                                               std::size_t queueCapacity)
{
    if (!clock) clock = std::make_shared<MonotonicClock>();
    if (queueCapacity == 0) queueCapacity = 1; // the rings index modulo their size
    return std::shared_ptr<VirtualBus>(new VirtualBus(std::move(name), timing, std::move(clock), queueCapacity));
}

VirtualBus::VirtualBus(std::string name, BitTiming timing, std::shared_ptr<BusClock> clock, std::size_t capacity)
    : name_(std::move(name)), timing_(timing), clock_(std::move(clock)), inFlight_(capacity), capacity_(capacity)
{
}

std::unique_ptr<VirtualEndpoint> VirtualBus::connect(std::string endpointName)
{
    std::unique_ptr<VirtualEndpoint> ep(new VirtualEndpoint(shared_from_this(), std::move(endpointName), capacity_));
    std::lock_guard lock(mutex_);
    endpoints_.push_back(ep.get());
    if (busOff_) ep->stats_.state = BusState::BusOff;
    return ep;
}

void VirtualBus::detach(VirtualEndpoint* endpoint)
{
    std::lock_guard lock(mutex_);
    endpoints_.erase(std::remove(endpoints_.begin(), endpoints_.end(), endpoint), endpoints_.end());
    // Frames in flight from a closed endpoint still reach the others (they are on the wire).
    for (std::size_t i = 0; i < count_; ++i) {
        InFlight& f = inFlight_[(head_ + i) % inFlight_.size()];
        if (f.from == endpoint) f.from = nullptr;
    }
}

void VirtualBus::setDropProbability(double p, std::uint32_t seed)
{
    std::lock_guard lock(mutex_);
    dropProbability_ = std::clamp(p, 0.0, 1.0);
    rng_.seed(seed);
}

void VirtualBus::setExtraDelay(std::int64_t ns)
{
    std::lock_guard lock(mutex_);
    extraDelayNs_ = std::max<std::int64_t>(0, ns);
}

void VirtualBus::setFaultHook(FaultHook hook)
{
    std::lock_guard lock(mutex_);
    hook_ = std::move(hook);
}

void VirtualBus::setCorruptor(std::function<void(CanFrame&)> corruptor)
{
    std::lock_guard lock(mutex_);
    corruptor_ = std::move(corruptor);
}

void VirtualBus::setBusOff(bool off)
{
    std::lock_guard lock(mutex_);
    if (off == busOff_) return;
    busOff_ = off;
    const std::int64_t now = clock_->nowNs();
    for (auto* ep : endpoints_) {
        ep->stats_.state = off ? BusState::BusOff : BusState::ErrorActive;
        if (off) ++ep->stats_.busOffEvents;
    }
    if (off) count_ = 0; // what was on the wire is lost
    broadcastErrorLocked(off ? CAN_ERR_BUSOFF : CAN_ERR_RESTARTED, now);
}

bool VirtualBus::busOff() const
{
    std::lock_guard lock(mutex_);
    return busOff_;
}

std::int64_t VirtualBus::busyNs() const
{
    std::lock_guard lock(mutex_);
    return busyNs_;
}

std::uint64_t VirtualBus::framesCarried() const
{
    std::lock_guard lock(mutex_);
    return carried_;
}

std::uint64_t VirtualBus::framesDropped() const
{
    std::lock_guard lock(mutex_);
    return dropped_;
}

void VirtualBus::broadcastErrorLocked(std::uint32_t errClass, std::int64_t now)
{
    CanFrame err;
    err.error = true;
    err.id = errClass;
    err.len = CAN_ERR_DLC;
    err.timestampNs = now;
    for (auto* ep : endpoints_) {
        if (ep->errorMask_ & errClass) {
            ++ep->stats_.errorFrames;
            ep->enqueueLocked(err);
        }
    }
}

SendResult VirtualBus::send(const VirtualEndpoint* from, const CanFrame& frame)
{
    // Error frames are made by controllers, not sent; FD has no remote frames; BRS exists only in FD;
    // a classic-only bus (timing.fd false) refuses FD frames as a classic controller would.
    if (frame.len > 64 || (!frame.fd && frame.len > 8) || (frame.fd && !isValidFdLength(frame.len)) || frame.error ||
        (frame.fd && frame.rtr) || (frame.brs && !frame.fd) || (frame.fd && !timing_.fd) ||
        frame.id > (frame.extended ? 0x1FFFFFFFu : 0x7FFu)) {
        return SendResult::Invalid;
    }
    std::lock_guard lock(mutex_);
    const std::int64_t now = clock_->nowNs();
    pumpLocked(now);
    if (busOff_) return SendResult::BusOff;
    if (count_ == inFlight_.size()) return SendResult::WouldBlock;

    FaultDecision decision;
    if (dropProbability_ > 0.0 && std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < dropProbability_) {
        decision.drop = true;
    }
    if (hook_) {
        const FaultDecision h = hook_(frame);
        decision.drop = decision.drop || h.drop;
        decision.extraDelayNs += h.extraDelayNs;
        decision.corrupt = h.corrupt;
    }
    // The frame occupies the wire even when a receiver misses it.
    const std::int64_t wire = frameWireTimeNs(frame, timing_);
    const std::int64_t start = std::max(now, wireFreeAtNs_);
    wireFreeAtNs_ = start + wire;
    busyNs_ += wire;
    if (decision.drop) {
        ++dropped_;
        return SendResult::Ok;
    }
    InFlight& slot = inFlight_[(head_ + count_) % inFlight_.size()];
    slot.frame = frame;
    if (decision.corrupt && corruptor_) corruptor_(slot.frame);
    slot.deliverAtNs = wireFreeAtNs_ + extraDelayNs_ + decision.extraDelayNs;
    slot.from = from;
    ++count_;
    pumpLocked(now);
    return SendResult::Ok;
}

void VirtualBus::pumpLocked(std::int64_t now)
{
    // Deliver in send order; a frame delayed by a fault hook holds back the ones behind it
    // only if they are not yet due themselves (find due frames in order).
    std::size_t i = 0;
    while (i < count_) {
        const std::size_t idx = (head_ + i) % inFlight_.size();
        InFlight& f = inFlight_[idx];
        if (f.deliverAtNs > now) {
            ++i;
            continue;
        }
        deliverLocked(f);
        ++carried_;
        // Remove entry i by shifting the earlier ones forward by one (keeps order, no allocation).
        for (std::size_t k = i; k > 0; --k) {
            inFlight_[(head_ + k) % inFlight_.size()] = inFlight_[(head_ + k - 1) % inFlight_.size()];
        }
        head_ = (head_ + 1) % inFlight_.size();
        --count_;
    }
}

void VirtualBus::deliverLocked(const InFlight& item)
{
    CanFrame f = item.frame;
    f.timestampNs = item.deliverAtNs;
    for (auto* ep : endpoints_) {
        if (ep == item.from) continue;
        if (!passesFilters(f, ep->filters_)) {
            ++ep->stats_.filteredOut;
            continue;
        }
        ep->enqueueLocked(f);
    }
}

VirtualEndpoint::VirtualEndpoint(std::shared_ptr<VirtualBus> bus, std::string name, std::size_t capacity)
    : bus_(std::move(bus)), name_(std::move(name)), rx_(capacity)
{
}

VirtualEndpoint::~VirtualEndpoint()
{
    bus_->detach(this);
}

bool VirtualEndpoint::enqueueLocked(const CanFrame& frame)
{
    if (rxCount_ == rx_.size()) {
        ++stats_.rxDropped;
        return false;
    }
    rx_[(rxHead_ + rxCount_) % rx_.size()] = frame;
    ++rxCount_;
    return true;
}

SendResult VirtualEndpoint::send(const CanFrame& frame)
{
    const SendResult r = bus_->send(this, frame);
    std::lock_guard lock(bus_->mutex_);
    if (r == SendResult::Ok) {
        ++stats_.txFrames;
    } else {
        ++stats_.txDropped;
    }
    return r;
}

bool VirtualEndpoint::receive(CanFrame& frame)
{
    std::lock_guard lock(bus_->mutex_);
    bus_->pumpLocked(bus_->clock_->nowNs());
    if (rxCount_ == 0) return false;
    frame = rx_[rxHead_];
    rxHead_ = (rxHead_ + 1) % rx_.size();
    --rxCount_;
    ++stats_.rxFrames;
    return true;
}

void VirtualEndpoint::setFilters(std::span<const CanFilter> filters)
{
    std::lock_guard lock(bus_->mutex_);
    filters_.assign(filters.begin(), filters.end());
}

void VirtualEndpoint::setErrorMask(std::uint32_t mask)
{
    std::lock_guard lock(bus_->mutex_);
    errorMask_ = mask;
}

TransportStats VirtualEndpoint::stats() const
{
    std::lock_guard lock(bus_->mutex_);
    return stats_;
}

} // namespace ns::can
