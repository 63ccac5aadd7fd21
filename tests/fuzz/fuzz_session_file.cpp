// The session reader on any file: the bytes written to a file and opened with SessionReader
// (SQLite's own parser, the meta/config/events/sample_blocks tables, every block through the
// sample codec, verify(), the stored configuration through the checked JSON parser). A damaged
// file is an Error of open() or of a block read that names the file, and the stored
// configuration's parse an Error with a reason: no exception may escape.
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
        const Status read = reader.readBlock(i, out);
        NS_FUZZ_CHECK(read.ok() || (read.error().what == reader.path() && !read.error().why.empty() && out.empty()));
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
    const Result<SessionReader> reader = SessionReader::open(path);
    if (reader)
        readEverything(*reader);
    else
        NS_FUZZ_CHECK(reader.error().what == path && !reader.error().why.empty());
    ::unlink(path.c_str());
    return 0;
}
