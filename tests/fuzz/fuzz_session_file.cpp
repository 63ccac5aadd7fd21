// The session reader on any file: the bytes written to a file and opened with SessionReader
// (SQLite's own parser, the meta/config/events/sample_blocks tables, every block through the
// sample codec, verify(), the stored configuration through the checked JSON parser). The
// only exception a damaged file may raise is SessionError (the stored configuration's parse
// comes back as an Error).
#include "core/session/session_error.hpp"
#include "core/session/session_reader.hpp"
#include "fuzz_support.hpp"

#include <cstdint>
#include <cstdio>
#include <fcntl.h>
#include <string>
#include <unistd.h>

using namespace ns;

namespace {

const std::string& scratchPath()
{
    static const std::string path = [] {
        const char* dir = std::getenv("NS_FUZZ_TMP");
        return std::string(dir ? dir : "/dev/shm") + "/ns-fuzz-session-" + std::to_string(::getpid()) + ".nssession";
    }();
    return path;
}

void writeFile(const std::string& path, const std::uint8_t* data, std::size_t size)
{
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    NS_FUZZ_CHECK(fd >= 0);
    NS_FUZZ_CHECK(::write(fd, data, size) == static_cast<ssize_t>(size));
    ::close(fd);
}

void readEverything(const SessionReader& reader)
{
    (void)reader.info().duration();
    std::vector<ControlSample> out;
    for (std::size_t i = 0; i < reader.blocks().size() && i < 64; ++i) {
        out.clear();
        try {
            reader.readBlock(i, out);
        } catch (const SessionError&) {
        }
    }
    (void)reader.verify();
    if (!reader.configJson().empty()) {
        const Result<Json> stored = parseJsonText(reader.configJson(), reader.path() + " (configuration)");
        if (!stored) NS_FUZZ_CHECK(!stored.error().why.empty());
    }
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    const std::string& path = scratchPath();
    writeFile(path, data, size);
    try {
        const SessionReader reader(path);
        readEverything(reader);
    } catch (const SessionError& e) {
        NS_FUZZ_CHECK(std::string(e.what()).size() > path.size());
    }
    ::unlink(path.c_str());
    return 0;
}
