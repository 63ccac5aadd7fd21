#pragma once
// Sends a recorded trace's frames onto a transport: as fast as the transport takes them, or
// with the trace's original timing (scaled by `speed`). Not real-time: runs on its own thread.
#include "hardware/can/candump_log.hpp"
#include "hardware/can/transport.hpp"

#include <chrono>
#include <span>
#include <string>

namespace ns::can {

struct ReplayOptions {
    bool originalTiming = false; ///< wait between frames as the trace's timestamps say
    double speed = 1.0;          ///< with originalTiming: 2.0 replays twice as fast
    /// Only records of this direction (Unknown: all). Replaying a console trace into the console
    /// offline takes the Rx records, the frames the bus delivered to it.
    TraceDirection only = TraceDirection::Unknown;
    std::string interface;           ///< only records of this interface (empty: all)
    bool includeErrorFrames = false; ///< error frames are skipped unless asked for
    /// A send answered WouldBlock is retried (with a short sleep) for at most this long.
    std::chrono::milliseconds retryFor{1000};
};

struct ReplayResult {
    std::size_t sent = 0;
    std::size_t skipped = 0; ///< filtered out by the options
    std::size_t failed = 0;  ///< refused by the transport (after retries)
    double elapsedS = 0.0;
};

ReplayResult replayTrace(std::span<const TraceRecord> records, CanTransport& out, const ReplayOptions& options = {});

} // namespace ns::can
