// The candump log reader: any text, line by line. A line it accepts must format back to a
// line it accepts with the same frame (what the trace writer and canplayer rely on).
#include "fuzz_support.hpp"
#include "hardware/can/candump_log.hpp"

#include <cstdint>
#include <sstream>

using namespace ns;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
    can::CandumpReader reader(in);
    can::TraceRecord r;
    for (;;) {
        const Result<bool> more = reader.next(r);
        if (!more) {
            NS_FUZZ_CHECK(!more.error().why.empty());
            continue; // a refused line: the reader goes on with the next one
        }
        if (!*more) break;
        char buf[can::kMaxCandumpLine];
        const std::size_t n = can::formatCandumpFrame(r.frame, buf, sizeof buf);
        if (n == 0) continue;
        can::CanFrame back;
        NS_FUZZ_CHECK(can::parseCandumpFrame(std::string_view(buf, n), back).ok());
        NS_FUZZ_CHECK(back.id == r.frame.id && back.len == r.frame.len && back.fd == r.frame.fd &&
                      back.extended == r.frame.extended && back.rtr == r.frame.rtr && back.error == r.frame.error);
        for (std::size_t i = 0; i < back.len && !back.rtr; ++i)
            NS_FUZZ_CHECK(back.data[i] == r.frame.data[i]);
    }
    return 0;
}
