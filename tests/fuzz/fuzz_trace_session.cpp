// The trace-to-session decoder: any candump text through the TraceRebuilder with the shipped
// configuration (the console's CanopenManager dispatch, fillRigState / decodeRigCommand, the
// kinematics of every SYNC period). The report must stay consistent whatever the trace holds:
// no negative duration (a 12-digit timestamp used to overflow int64), finite start time.
#include "fuzz_support.hpp"
#include "hardware/rig/trace_session.hpp"

#include <cmath>
#include <cstdint>
#include <sstream>

using namespace ns;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    if (size == 0) return 0;
    std::uint64_t samples = 0;
    double lastTime = -1;
    bool ordered = true;
    auto made = rig::TraceRebuilder::create(
        fuzz::shippedConfig(),
        [&](const ControlSample& s) {
            ++samples;
            ordered = ordered && s.time >= lastTime;
            lastTime = s.time;
        },
        [](const SessionEvent&) {});
    NS_FUZZ_CHECK(made.ok()); // the shipped configuration
    rig::TraceRebuilder& rebuilder = **made;
    rebuilder.setUseDirectionMarks(data[0] & 1);
    std::istringstream in(std::string(reinterpret_cast<const char*>(data) + 1, size - 1));
    rebuilder.feedCandump(in);
    rebuilder.finish();
    const rig::TraceRebuildReport& rep = rebuilder.report();
    NS_FUZZ_CHECK(rep.samples == samples);
    NS_FUZZ_CHECK(ordered);
    NS_FUZZ_CHECK(rep.duration >= 0 && std::isfinite(rep.duration));
    NS_FUZZ_CHECK(std::isfinite(rep.startWallTime));
    return 0;
}
