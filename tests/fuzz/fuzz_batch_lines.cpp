// The batch kinematics reader (`needlesteer master-fk`, `master-ik`, `slave-ik` ... lines): any
// text, line by line, through parseNumberLine and MasterFkLines (parse, solve, write the JSON
// line). Issue 16: a NUL inside a token, hex, "10,5", an out-of-range or subnormal number were
// read silently or named wrongly, and a refused token was echoed whole (10 MB on stderr, escape
// sequences reaching the terminal). The oracle: a refused line raises only UsageError, with a
// short message of printable ASCII that names the field; an accepted line is one JSON object.
#include "app/cli/cli_common.hpp"
#include "app/cli/master_fk_line.hpp"
#include "fuzz_check.hpp"

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

using namespace ns;

namespace {

void checkRefusal(const cli::UsageError& e)
{
    const std::string_view m = e.what();
    NS_FUZZ_CHECK(!m.empty() && m.size() <= 400);
    for (const char c : m)
        NS_FUZZ_CHECK(c >= 0x20 && c < 0x7f); // no control bytes, nothing raw
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    cli::MasterFkLines fk(MasterGeometry::defaults(), MasterFkOptions{});
    const std::vector<std::string>& names = cli::MasterFkLines::fieldNames();
    std::string out;
    std::size_t start = 0;
    while (start <= text.size()) {
        std::size_t end = text.find('\n', start);
        if (end == std::string_view::npos) end = text.size();
        const std::string line(text.substr(start, end - start));
        start = end + 1;
        try {
            const auto numbers = cli::parseNumberLine(line, names);
            if (numbers) NS_FUZZ_CHECK(numbers->size() <= 64 * 1024);
        } catch (const cli::UsageError& e) {
            checkRefusal(e);
        }
        out.clear();
        try {
            fk.run(line, out);
        } catch (const cli::UsageError& e) {
            checkRefusal(e);
            NS_FUZZ_CHECK(out.empty()); // nothing appended for a refused line
            continue;
        }
        if (out.empty()) continue; // blank or comment
        NS_FUZZ_CHECK(out.back() == '\n');
        const auto j = nlohmann::json::parse(out, nullptr, false);
        NS_FUZZ_CHECK(!j.is_discarded() && j.is_object());
    }
    return 0;
}
