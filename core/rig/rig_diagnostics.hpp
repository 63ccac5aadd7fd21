#pragma once
// What the rig reports about its buses each cycle, as plain counters the loop copies into the
// ControlSnapshot (trivially copyable, fixed size): frames in/out, error frames and their classes,
// send failures, kernel drops, measured bus load, malformed frames and the latest EMCY messages.
// Filled on the loop thread by RigInterface::fillDiagnostics (no allocation, no locks).
#include <array>
#include <cstdint>

namespace ns {

constexpr std::size_t kMaxRigBuses = 4;
constexpr std::size_t kRigEmcyKept = 8;

struct BusDiagnostics {
    char name[16] = {};             ///< configured bus name ("master"), NUL-terminated
    std::uint64_t framesIn = 0;     ///< data frames received
    std::uint64_t framesOut = 0;    ///< data frames sent (accepted by the transport)
    std::uint64_t sendFailures = 0; ///< sends the transport refused
    std::uint64_t errorFrames = 0;  ///< error frames received
    std::uint32_t errorClasses = 0; ///< CAN_ERR_* class bits seen since start (OR)
    std::uint64_t busOffEvents = 0;
    std::uint64_t kernelDrops = 0;     ///< receive-queue overflow reported by the transport
    std::uint8_t state = 0;            ///< can::BusState (0 error-active .. 3 bus-off)
    double bitrate = 0;                ///< nominal bit/s
    double busyTime = 0;               ///< s on the wire since start (worst-case frame lengths, in and out)
    double load = 0;                   ///< busy fraction over the last measurement window (1 = 100 %)
    std::uint64_t monitorOverflow = 0; ///< frame-monitor records lost (ring full); the frames were not
};

struct EmcyDiagnostics {
    double time = 0; ///< s, bus clock
    std::uint8_t bus = 0;
    std::uint8_t nodeId = 0;
    std::uint16_t errorCode = 0;
    std::uint8_t errorRegister = 0;
    std::array<std::uint8_t, 5> vendor{};
};

struct RigDiagnostics {
    std::uint8_t busCount = 0;
    std::array<BusDiagnostics, kMaxRigBuses> buses{};
    std::uint64_t malformedFrames = 0; ///< discarded by the CANopen decoder since start (all buses)
    std::uint64_t sdoAborts = 0;
    std::uint64_t sdoTimeouts = 0;
    std::uint64_t emcyTotal = 0; ///< EMCY frames since start; the latest are in emcy[]
    std::uint8_t emcyCount = 0;  ///< valid entries of emcy[], oldest first
    std::array<EmcyDiagnostics, kRigEmcyKept> emcy{};
};

} // namespace ns
