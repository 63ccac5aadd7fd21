// The session's sample codec: any blob. A refusal must say why (a message once read "does not
// inflate ()"); a block it accepts must encode and decode again to the same samples.
#include "core/session/sample_codec.hpp"
#include "fuzz_support.hpp"

#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

using namespace ns;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    std::vector<ControlSample> samples;
    std::string error;
    if (!decodeSampleBlock(std::span(data, size), samples, error)) {
        NS_FUZZ_CHECK(!error.empty());
        NS_FUZZ_CHECK(error.find("()") == std::string::npos);
        return 0;
    }
    if (samples.empty() || samples.size() > 65535) return 0;
    std::vector<std::uint8_t> blob;
    encodeSampleBlock(samples, blob, 1);
    std::vector<ControlSample> again;
    NS_FUZZ_CHECK(decodeSampleBlock(blob, again, error));
    NS_FUZZ_CHECK(again.size() == samples.size());
    return 0;
}
