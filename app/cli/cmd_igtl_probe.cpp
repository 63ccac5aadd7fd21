// needlesteer igtl-probe HOST:PORT: an OpenIGTLink client on the project's codec (hardware/igtl)
// that prints what a server sends: each message name and type, how many and at what rate.
#include "app/cli/cli_common.hpp"
#include "app/cli/cli_options.hpp"
#include "hardware/igtl/igtl_framer.hpp"
#include "hardware/igtl/igtl_server.hpp"

#include <arpa/inet.h>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <map>
#include <netinet/in.h>
#include <ostream>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

namespace ns::cli {

namespace {

using Clock = std::chrono::steady_clock;

struct Tally {
    std::map<std::pair<std::string, std::string>, std::uint64_t> counts; ///< (type, device) -> messages
    std::uint64_t skipped = 0;
    std::string closed; ///< why the stream ended early, "" when it did not
};

/// A blocking connect with a 2 s limit; the socket, or -1 with `why` set.
int connectTo(const igtl::ServerConfig& where, std::string& why)
{
    const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    sockaddr_in sa{};
    sa.sin_family = AF_INET;
    sa.sin_port = htons(where.port);
    ::inet_pton(AF_INET, where.host.c_str(), &sa.sin_addr);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) != 0 && errno != EINPROGRESS) {
        why = std::strerror(errno);
        ::close(fd);
        return -1;
    }
    pollfd p{fd, POLLOUT, 0};
    int err = 0;
    socklen_t len = sizeof err;
    if (::poll(&p, 1, 2000) != 1 || ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len) != 0 || err != 0) {
        why = err != 0 ? std::strerror(err) : "no answer within 2 s";
        ::close(fd);
        return -1;
    }
    return fd;
}

/// Reads for `seconds` (or until the server closes); the elapsed time.
double readFor(int fd, double seconds, Tally& tally)
{
    igtl::StreamFramer framer;
    const auto start = Clock::now();
    const auto end = start + std::chrono::duration<double>(seconds);
    std::vector<std::uint8_t> buf(64 * 1024);
    while (Clock::now() < end) {
        pollfd p{fd, POLLIN, 0};
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now()).count();
        if (::poll(&p, 1, static_cast<int>(std::max<long long>(1, left))) <= 0) continue;
        const ssize_t n = ::recv(fd, buf.data(), buf.size(), 0);
        if (n <= 0) {
            tally.closed = n == 0 ? "the server closed the connection" : std::strerror(errno);
            break;
        }
        framer.feed({buf.data(), static_cast<std::size_t>(n)});
        igtl::Message m;
        for (igtl::FrameStatus s; (s = framer.next(m)) != igtl::FrameStatus::NeedMore;) {
            if (s == igtl::FrameStatus::Closed) {
                tally.closed = framer.reason();
                return std::chrono::duration<double>(Clock::now() - start).count();
            }
            if (s == igtl::FrameStatus::Skipped) ++tally.skipped;
            if (s == igtl::FrameStatus::Message) ++tally.counts[{m.header.type, m.header.device}];
        }
    }
    return std::chrono::duration<double>(Clock::now() - start).count();
}

Json report(const std::string& address, double elapsed, const Tally& tally)
{
    Json j;
    j["server"] = address;
    j["seconds"] = tidy(elapsed);
    j["messages"] = Json::array();
    for (const auto& [key, count] : tally.counts)
        j["messages"].push_back({{"type", key.first},
                                 {"name", key.second},
                                 {"count", count},
                                 {"rate_hz", tidy(elapsed > 0 ? static_cast<double>(count) / elapsed : 0)}});
    j["skipped"] = tally.skipped;
    j["closed"] = tally.closed.empty() ? Json(nullptr) : Json(tally.closed);
    return j;
}

void printText(std::ostream& out, const Json& j)
{
    out << "OpenIGTLink server " << j["server"].get<std::string>() << ", " << j["seconds"].dump() << " s:\n";
    for (const auto& m : j["messages"]) {
        const std::string type = m["type"], name = m["name"];
        out << "  " << type << std::string(type.size() < 10 ? 10 - type.size() : 1, ' ') << name
            << std::string(name.size() < 20 ? 20 - name.size() : 1, ' ') << m["count"].dump() << " messages, "
            << m["rate_hz"].dump() << " Hz\n";
    }
    if (j["messages"].empty()) out << "  (nothing received)\n";
    if (j["skipped"].get<std::uint64_t>() > 0) out << "  skipped: " << j["skipped"].dump() << "\n";
    if (!j["closed"].is_null()) out << "  ended early: " << j["closed"].get<std::string>() << "\n";
}

int runProbe(CommandContext& ctx)
{
    const Options o = parseOptions(ctx.args, {"--seconds"}, {"--json"});
    if (o.positional.size() != 1) throw UsageError("expected one HOST:PORT");
    igtl::ServerConfig where;
    if (const Status s = igtl::parseHostPort(o.positional[0], where); !s.ok())
        throw UsageError("HOST:PORT '" + o.positional[0] + "': " + s.error().why);
    const double seconds = numberOption(o, "--seconds", 0.1, 3600).value_or(3);
    const std::string address = where.host + ":" + std::to_string(where.port);
    std::string why;
    const int fd = connectTo(where, why);
    if (fd < 0) {
        ctx.err << "needlesteer igtl-probe: cannot connect to " << address << ": " << why << "\n";
        return kExitRefused;
    }
    Tally tally;
    const double elapsed = readFor(fd, seconds, tally);
    ::close(fd);
    const Json j = report(address, elapsed, tally);
    if (o.has("--json"))
        ctx.out << j.dump() << "\n";
    else
        printText(ctx.out, j);
    return kExitOk;
}

const CommandRegistration kIgtlProbe{
    Command{"igtl-probe", "connect to an OpenIGTLink server and print the messages it sends (names, types, rates)",
            "usage: needlesteer igtl-probe HOST:PORT [--seconds S] [--json]\n"
            "  Connects to the OpenIGTLink server at HOST:PORT (numeric IPv4 or localhost; e.g. the console's\n"
            "  --igtl 127.0.0.1:18944), reads for S seconds (default 3, 0.1..3600) and prints every message\n"
            "  name (DEVICE_NAME) with its type, count and rate, the messages skipped (bad CRC, unknown type)\n"
            "  and why the stream ended early, if it did. --json: one JSON object. Exit 1 when it cannot connect.",
            runProbe}};

} // namespace

} // namespace ns::cli
