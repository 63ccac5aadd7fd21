#include "hardware/can/monitor_transport.hpp"

#include "hardware/can/bus_load.hpp"
#include "hardware/can/can_error.hpp"

#include <algorithm>
#include <cstring>

namespace ns::can {

MonitorRecord makeMonitorRecord(const CanFrame& frame, std::uint8_t bus, bool tx)
{
    MonitorRecord r;
    r.timestampNs = frame.timestampNs;
    r.id = frame.id;
    r.len = frame.len;
    r.bus = bus;
    r.flags = static_cast<std::uint8_t>((tx ? monitor::kTx : 0) | (frame.fd ? monitor::kFd : 0) |
                                        (frame.brs ? monitor::kBrs : 0) | (frame.extended ? monitor::kExtended : 0) |
                                        (frame.rtr ? monitor::kRtr : 0) | (frame.error ? monitor::kError : 0));
    std::memcpy(r.data.data(), frame.data.data(), std::min<std::size_t>(frame.len, r.data.size()));
    return r;
}

MonitorTransport::MonitorTransport(CanTransport& inner, const BusClock& clock, MonitorBusInfo info,
                                   FrameMonitorRing* ring)
    : ForwardingTransport(inner), clock_(clock), info_(std::move(info)), ring_(ring)
{
    for (unsigned n = 0; n < classicTime_.size(); ++n)
        classicTime_[n] = classicFrameTimeS(n, info_.nominalBitrate);
}

double MonitorTransport::wireTime(const CanFrame& f) const
{
    if (f.error) return 0;
    if (f.fd) return fdFrameTimeS(f.len, info_.nominalBitrate, info_.dataBitrate, f.brs, f.extended);
    const unsigned n = f.rtr ? 0u : std::min<unsigned>(f.len, 8);
    return f.extended ? classicFrameTimeS(n, info_.nominalBitrate, true) : classicTime_[n];
}

void MonitorTransport::record(const CanFrame& frame, std::uint8_t flags)
{
    if (!ring_) return;
    MonitorRecord r = makeMonitorRecord(frame, info_.index, flags & monitor::kTx);
    ring_->push(r); // a full ring counts the loss itself
}

SendResult MonitorTransport::send(const CanFrame& frame)
{
    const SendResult r = inner_.send(frame);
    if (r != SendResult::Ok) {
        ++sendFailures_;
        return r;
    }
    ++framesOut_;
    const double t = wireTime(frame);
    busyTime_ += t;
    windowBusy_ += t;
    if (ring_) {
        CanFrame stamped = frame;
        stamped.timestampNs = clock_.nowNs();
        record(stamped, monitor::kTx);
    }
    return r;
}

bool MonitorTransport::receive(CanFrame& frame)
{
    if (!inner_.receive(frame)) return false;
    if (frame.timestampNs == 0) frame.timestampNs = clock_.nowNs();
    if (frame.error) {
        ++errorFrames_;
        errorClasses_ |= frame.id & err::kAllClasses;
    } else {
        ++framesIn_;
        const double t = wireTime(frame);
        busyTime_ += t;
        windowBusy_ += t;
    }
    record(frame, 0);
    return true;
}

void MonitorTransport::fillDiagnostics(BusDiagnostics& out, std::int64_t nowNs)
{
    if (windowStartNs_ < 0) {
        windowStartNs_ = nowNs;
        windowBusy_ = 0;
    } else if (const std::int64_t elapsed = nowNs - windowStartNs_;
               elapsed >= static_cast<std::int64_t>(info_.loadWindow * 1e9)) {
        load_ = windowBusy_ / (static_cast<double>(elapsed) * 1e-9);
        windowStartNs_ = nowNs;
        windowBusy_ = 0;
    }
    const std::size_t n = std::min(info_.name.size(), sizeof(out.name) - 1);
    std::memcpy(out.name, info_.name.data(), n);
    out.name[n] = '\0';
    const TransportStats s = inner_.stats();
    out.framesIn = framesIn_;
    out.framesOut = framesOut_;
    out.sendFailures = sendFailures_;
    out.errorFrames = errorFrames_;
    out.errorClasses = errorClasses_;
    out.busOffEvents = s.busOffEvents;
    out.kernelDrops = s.rxDropped;
    out.state = static_cast<std::uint8_t>(s.state);
    out.bitrate = info_.nominalBitrate;
    out.busyTime = busyTime_;
    out.load = load_;
    out.monitorOverflow = ring_ ? ring_->overflowCount() : 0;
}

} // namespace ns::can
