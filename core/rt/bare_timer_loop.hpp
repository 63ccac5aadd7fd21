#pragma once
// The floor: a bare clock_nanosleep loop with nothing in it, on its own thread with the same
// scheduling request as the control loop. Run it in the same session as the loop and report
// both: the loop's own overhead is the difference (ARCHITECTURE.md, "Know the floor").
#include "core/rt/loop_stats.hpp"
#include "core/rt/rt_thread_setup.hpp"

namespace ns {

struct BareTimerLoopResult {
    LoopStatsSummary stats; ///< periodError = wake - deadline; computeTime ~ 0
    RtSetupStatus setup;
};

/// Runs for `duration` seconds at `period` seconds with the given spin margin (0 = off) and
/// real-time request. Not real-time itself to call (it starts and joins a thread). Throws
/// std::invalid_argument for a non-positive period or duration or a margin outside [0, period).
BareTimerLoopResult measureBareTimerLoop(double period, double duration, double spinMargin,
                                         const RtRequest& request = {});

} // namespace ns
