#pragma once
// A decorator that watches a transport's traffic for the diagnostics, on the real-time thread
// without locks or allocation: it counts frames in and out, send failures, error frames and their
// classes, the time the frames occupy the wire (bus_load's worst-case frame lengths at the bus's
// bit rates) and measures the bus load over a window; and it pushes a compact record of every
// frame into a preallocated single-producer / single-consumer ring (FrameMonitorRing) that the GUI
// drains at display rate. A full ring drops the record (never the frame) and counts it.
#include "core/rig/rig_diagnostics.hpp"
#include "core/rt/spsc_ring.hpp"
#include "hardware/can/transport.hpp"
#include "hardware/can/virtual_bus.hpp"

#include <array>
#include <cstdint>
#include <string>

namespace ns::can {

/// Flag bits of MonitorRecord::flags.
namespace monitor {
constexpr std::uint8_t kTx = 0x01; ///< sent by the console (else received)
constexpr std::uint8_t kFd = 0x02;
constexpr std::uint8_t kBrs = 0x04;
constexpr std::uint8_t kExtended = 0x08;
constexpr std::uint8_t kRtr = 0x10;
constexpr std::uint8_t kError = 0x20; ///< error frame: id holds the CAN_ERR_* classes
} // namespace monitor

/// One frame as the monitor saw it: 32 bytes (payloads longer than 8 bytes keep their first 8;
/// len is the frame's real length).
struct MonitorRecord {
    std::int64_t timestampNs = 0; ///< bus clock (receive stamp, or the send time)
    std::uint32_t id = 0;
    std::uint8_t len = 0;
    std::uint8_t bus = 0; ///< index of the bus in the rig layout
    std::uint8_t flags = 0;
    std::uint8_t reserved = 0;
    std::array<std::uint8_t, 8> data{};
    bool tx() const { return flags & monitor::kTx; }
};
static_assert(sizeof(MonitorRecord) == 24);

/// ~2.8 s of both default buses' traffic (about 24 000 frames/s) between two GUI drains (1.5 MiB).
using FrameMonitorRing = SpscRing<MonitorRecord, 1u << 16>;

struct MonitorBusInfo {
    std::uint8_t index = 0;
    std::string name;            ///< copied (truncated to 15 characters) into BusDiagnostics::name
    bool fd = false;             ///< a CAN FD bus (informative: each frame says its own format)
    double nominalBitrate = 1e6; ///< bit/s
    double dataBitrate = 5e6;    ///< bit/s, FD data phase (BRS)
    double loadWindow = 0.25;    ///< s of bus clock per load measurement
};

/// send() / receive() / fillDiagnostics() run on the one real-time thread (the ring's producer).
class MonitorTransport final : public ForwardingTransport {
public:
    /// ring may be null (counters only). clock stamps sent frames and times the load window.
    MonitorTransport(CanTransport& inner, const BusClock& clock, MonitorBusInfo info, FrameMonitorRing* ring = nullptr);

    SendResult send(const CanFrame& frame) override;
    bool receive(CanFrame& frame) override;

    /// Copies the counters into out and updates the load measurement (at nowNs, bus clock).
    /// Real-time safe.
    void fillDiagnostics(BusDiagnostics& out, std::int64_t nowNs);
    /// Worst-case time a frame occupies the wire at these bit rates, s (error frames: 0).
    double wireTime(const CanFrame& frame) const;

    const MonitorBusInfo& info() const { return info_; }

private:
    void record(const CanFrame& frame, std::uint8_t flags);

    const BusClock& clock_;
    MonitorBusInfo info_;
    FrameMonitorRing* ring_;
    std::array<double, 9> classicTime_{}; ///< by payload length, 11-bit id
    std::uint64_t framesIn_ = 0;
    std::uint64_t framesOut_ = 0;
    std::uint64_t sendFailures_ = 0;
    std::uint64_t errorFrames_ = 0;
    std::uint32_t errorClasses_ = 0;
    double busyTime_ = 0;
    double windowBusy_ = 0;
    std::int64_t windowStartNs_ = -1;
    double load_ = 0;
};

/// Builds a MonitorRecord (exposed for tests and offline tools).
MonitorRecord makeMonitorRecord(const CanFrame& frame, std::uint8_t bus, bool tx);

} // namespace ns::can
