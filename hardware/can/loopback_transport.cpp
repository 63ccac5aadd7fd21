#include "hardware/can/loopback_transport.hpp"

#include "hardware/can/can_clock.hpp"
#include "hardware/can/can_error.hpp"
#include "hardware/can/socket_receive.hpp"

#include <arpa/inet.h>
#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/inotify.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <unistd.h>

namespace ns::can {
namespace {

constexpr std::uint16_t kMagic = 0x534E; // "NS" little-endian
constexpr std::uint8_t kVersion = 1;
constexpr std::uint8_t kFlagExtended = 0x01, kFlagRtr = 0x02, kFlagFd = 0x04, kFlagBrs = 0x08, kFlagError = 0x10;

std::atomic<unsigned> endpointCounter{0};

std::uint32_t fnv1a(const std::string& s)
{
    std::uint32_t h = 2166136261u;
    for (unsigned char c : s) {
        h ^= c;
        h *= 16777619u;
    }
    return h;
}

void put16(std::uint8_t* p, std::uint16_t v)
{
    p[0] = static_cast<std::uint8_t>(v);
    p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put32(std::uint8_t* p, std::uint32_t v)
{
    for (int i = 0; i < 4; ++i)
        p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint16_t get16(const std::uint8_t* p)
{
    return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
std::uint32_t get32(const std::uint8_t* p)
{
    return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
           (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

std::string errnoText(int e)
{
    return std::string(strerrorname_np(e) ? strerrorname_np(e) : "?") + " (" + std::strerror(e) + ")";
}

bool validBusName(const std::string& bus)
{
    if (bus.empty() || bus.size() > 64 || bus[0] == '.') return false;
    for (char c : bus) {
        const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
                        c == '_' || c == '-';
        if (!ok) return false;
    }
    return true;
}

/// "<pid>-<n>-<port>" -> port, 0 when the name is not an endpoint file.
std::uint16_t portOfEndpointName(const char* name)
{
    int dashes = 0;
    const char* portStart = nullptr;
    for (const char* p = name; *p; ++p) {
        if (*p == '-') {
            ++dashes;
            if (dashes == 2) portStart = p + 1;
        } else if (*p < '0' || *p > '9') {
            return 0;
        }
    }
    if (dashes != 2 || !portStart || !*portStart) return 0;
    unsigned long v = 0;
    for (const char* p = portStart; *p; ++p) {
        v = v * 10 + static_cast<unsigned long>(*p - '0');
        if (v > 65535) return 0;
    }
    return static_cast<std::uint16_t>(v);
}

bool validFrame(const CanFrame& f)
{
    if (f.error) return f.len <= 8 && !f.fd;
    if (f.id & ~(f.extended ? 0x1FFFFFFFu : 0x7FFu)) return false;
    if (f.fd) return !f.rtr && isValidFdLength(f.len);
    return f.len <= 8;
}

} // namespace

std::string LoopbackTransport::busDirectory(const std::string& bus, const LoopbackOptions& options)
{
    std::string base = options.directory;
    if (base.empty()) {
        const char* env = std::getenv("NEEDLESTEER_BUS_DIR");
        base = env && *env ? env : "/tmp";
    }
    while (base.size() > 1 && base.back() == '/')
        base.pop_back();
    return base + "/needlesteer-bus-" + bus;
}

LoopbackTransport::~LoopbackTransport()
{
    close();
}

void LoopbackTransport::close()
{
    if (dirFd_ >= 0 && !fileName_.empty()) ::unlinkat(dirFd_, fileName_.c_str(), 0);
    for (int* fd : {&socket_, &dirFd_, &inotifyFd_, &fileFd_}) {
        if (*fd >= 0) ::close(*fd);
        *fd = -1;
    }
    fileName_.clear();
    peerCount_ = 0;
}

namespace {

/// Creates the bus directory if needed (0700) and checks that it is a directory of this user.
Status prepareBusDirectory(const std::string& directory)
{
    if (::mkdir(directory.c_str(), 0700) < 0 && errno != EEXIST) {
        return Error{{}, "cannot create the bus directory " + directory + ": " + errnoText(errno)};
    }
    struct stat st {};
    if (::lstat(directory.c_str(), &st) < 0)
        return Error{{}, "cannot stat the bus directory " + directory + ": " + errnoText(errno)};
    if (!S_ISDIR(st.st_mode)) return Error{{}, "bus path " + directory + " exists and is not a directory"};
    if (st.st_uid != ::geteuid())
        return Error{{},
                     "bus directory " + directory + " belongs to another user (uid " + std::to_string(st.st_uid) + ")"};
    return {};
}

} // namespace

Status LoopbackTransport::open(const std::string& bus, const LoopbackOptions& options)
{
    close();
    stats_ = {};
    stamps_ = {};
    counters_ = {};
    senders_ = {};
    seq_ = 0;
    const std::string what = "loopback bus '" + bus + "'";
    if (!validBusName(bus)) {
        return Error{what, "invalid name (1 to 64 of A-Z a-z 0-9 . _ -, not starting with '.')"};
    }
    bus_ = bus;
    busHash_ = fnv1a(bus);
    directory_ = busDirectory(bus, options);

    if (Status dir = prepareBusDirectory(directory_); !dir.ok()) return Error{what, dir.error().why};

    const auto fail = [&](std::string why) -> Status {
        close();
        return Error{what, std::move(why)};
    };
    dirFd_ = ::open(directory_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dirFd_ < 0) return fail("cannot open the bus directory " + directory_ + ": " + errnoText(errno));
    // Watch before the first scan so that no join or leave between the two is missed.
    inotifyFd_ = ::inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
    if (inotifyFd_ < 0) return fail("inotify_init1 failed: " + errnoText(errno));
    if (::inotify_add_watch(inotifyFd_, directory_.c_str(),
                            IN_CREATE | IN_DELETE | IN_CLOSE_WRITE | IN_MOVED_FROM | IN_MOVED_TO | IN_DELETE_SELF) <
        0) {
        return fail("cannot watch the bus directory " + directory_ + ": " + errnoText(errno));
    }

    socket_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (socket_ < 0) return fail("socket(AF_INET, SOCK_DGRAM) failed: " + errnoText(errno));
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    addr.sin_port = 0;
    if (::bind(socket_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) {
        return fail("cannot bind a UDP socket to 127.0.0.1 (is the loopback interface up?): " + errnoText(errno));
    }
    socklen_t len = sizeof addr;
    ::getsockname(socket_, reinterpret_cast<sockaddr*>(&addr), &len);
    port_ = ntohs(addr.sin_port);
    const int one = 1;
    ::setsockopt(socket_, SOL_SOCKET, SO_TIMESTAMP, &one, sizeof one);
    if (options.receiveBufferBytes > 0) {
        ::setsockopt(socket_, SOL_SOCKET, SO_RCVBUF, &options.receiveBufferBytes, sizeof options.receiveBufferBytes);
    }

    // Create under a hidden name, lock, then rename: a scanner never sees an unlocked live file.
    const unsigned n = endpointCounter.fetch_add(1);
    const std::string base = std::to_string(::getpid()) + "-" + std::to_string(n);
    const std::string tmpName = "." + base + ".tmp";
    fileFd_ = ::openat(dirFd_, tmpName.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOFOLLOW, 0600);
    if (fileFd_ < 0) return fail("cannot create an endpoint file in " + directory_ + ": " + errnoText(errno));
    if (::flock(fileFd_, LOCK_EX | LOCK_NB) < 0) {
        ::unlinkat(dirFd_, tmpName.c_str(), 0);
        return fail("cannot lock the endpoint file in " + directory_ + ": " + errnoText(errno));
    }
    const std::string finalName = base + "-" + std::to_string(port_);
    if (::renameat(dirFd_, tmpName.c_str(), dirFd_, finalName.c_str()) < 0) {
        ::unlinkat(dirFd_, tmpName.c_str(), 0);
        return fail("cannot publish the endpoint file in " + directory_ + ": " + errnoText(errno));
    }
    fileName_ = finalName;
    token_ = fnv1a(finalName) ^ static_cast<std::uint32_t>(monotonicNs());
    if (token_ == 0) token_ = 1;
    refreshPeers();
    return {};
}

void LoopbackTransport::refreshPeers()
{
    if (dirFd_ < 0) return;
    ++counters_.rescans;
    peerCount_ = 0;
    counters_.peersIgnored = 0;
    if (::lseek(dirFd_, 0, SEEK_SET) < 0) return;
    for (;;) {
        const ssize_t n = ::getdents64(dirFd_, direntBuffer_.data(), direntBuffer_.size());
        if (n <= 0) break;
        for (ssize_t off = 0; off < n;) {
            const auto* d = reinterpret_cast<const dirent64*>(direntBuffer_.data() + off);
            off += d->d_reclen;
            const char* name = d->d_name;
            if (name[0] == '.' || fileName_ == name) continue;
            const std::uint16_t port = portOfEndpointName(name);
            if (port == 0) continue;
            const int fd = ::openat(dirFd_, name, O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
            if (fd < 0) continue;
            if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {
                // Nobody holds it: its process is gone.
                if (::unlinkat(dirFd_, name, 0) == 0) ++counters_.staleRemoved;
                ::close(fd);
                continue;
            }
            ::close(fd);
            if (port == port_) continue;
            if (peerCount_ == kMaxPeers) {
                ++counters_.peersIgnored;
                continue;
            }
            Peer& p = peers_[peerCount_++];
            p.addr = {};
            p.addr.sin_family = AF_INET;
            p.addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
            p.addr.sin_port = htons(port);
        }
    }
}

void LoopbackTransport::drainMembershipEvents()
{
    alignas(inotify_event) char buf[1024];
    bool changed = false;
    while (::read(inotifyFd_, buf, sizeof buf) > 0)
        changed = true;
    if (changed) refreshPeers();
}

SendResult LoopbackTransport::send(const CanFrame& frame)
{
    if (socket_ < 0) return SendResult::Error;
    if (!validFrame(frame)) return SendResult::Invalid;
    drainMembershipEvents();

    std::uint8_t buf[kHeaderBytes + 64];
    put16(buf, kMagic);
    buf[2] = kVersion;
    buf[3] = static_cast<std::uint8_t>((frame.extended ? kFlagExtended : 0) | (frame.rtr ? kFlagRtr : 0) |
                                       (frame.fd ? kFlagFd : 0) | (frame.fd && frame.brs ? kFlagBrs : 0) |
                                       (frame.error ? kFlagError : 0));
    put32(buf + 4, busHash_);
    put32(buf + 8, token_);
    put32(buf + 12, ++seq_);
    put32(buf + 16, frame.id);
    buf[20] = frame.len;
    std::memcpy(buf + kHeaderBytes, frame.data.data(), frame.len);

    iovec iov{buf, kHeaderBytes + frame.len};
    std::array<mmsghdr, kMaxPeers> msgs;
    for (std::size_t i = 0; i < peerCount_; ++i) {
        msgs[i] = {};
        msgs[i].msg_hdr.msg_name = &peers_[i].addr;
        msgs[i].msg_hdr.msg_namelen = sizeof(sockaddr_in);
        msgs[i].msg_hdr.msg_iov = &iov;
        msgs[i].msg_hdr.msg_iovlen = 1;
    }
    std::size_t done = 0;
    while (done < peerCount_) {
        const int r = ::sendmmsg(socket_, msgs.data() + done, static_cast<unsigned>(peerCount_ - done), MSG_DONTWAIT);
        if (r > 0) {
            done += static_cast<std::size_t>(r);
            continue;
        }
        if (r < 0 && errno == EINTR) continue;
        // msgs[done] failed: a full peer (EAGAIN / ENOBUFS) or a vanished one; skip it.
        ++counters_.peerOverruns;
        ++done;
    }
    ++stats_.txFrames;
    return SendResult::Ok;
}

void LoopbackTransport::trackSequence(std::uint32_t token, std::uint32_t seq)
{
    for (auto& s : senders_) {
        if (s.used && s.token == token) {
            const std::uint32_t gap = seq - s.lastSeq - 1;
            if (gap != 0 && gap < 0x80000000u) stats_.rxDropped += gap;
            if (seq - s.lastSeq < 0x80000000u) s.lastSeq = seq;
            return;
        }
    }
    SenderSeq& s = senders_[nextSenderSlot_];
    nextSenderSlot_ = (nextSenderSlot_ + 1) % senders_.size();
    s = {token, seq, true};
}

bool LoopbackTransport::receive(CanFrame& frame)
{
    if (socket_ < 0) return false;
    std::uint8_t buf[kHeaderBytes + 64 + 1];
    for (int attempt = 0; attempt < 256; ++attempt) {
        sockaddr_in from{};
        const ReceivedDatagram got = receiveDatagram(socket_, buf, sizeof buf, &from);
        if (got.size < 0) return false;
        const std::size_t size = static_cast<std::size_t>(got.size);
        if (size < kHeaderBytes || get16(buf) != kMagic || buf[2] != kVersion || get32(buf + 4) != busHash_ ||
            from.sin_addr.s_addr != htonl(INADDR_LOOPBACK) || buf[20] > 64 || size != kHeaderBytes + buf[20]) {
            ++counters_.malformed;
            continue;
        }
        const std::uint32_t token = get32(buf + 8);
        if (token == token_) continue; // our own frame through a stale entry
        trackSequence(token, get32(buf + 12));

        const std::uint8_t flags = buf[3];
        CanFrame f;
        f.extended = flags & kFlagExtended;
        f.rtr = flags & kFlagRtr;
        f.fd = flags & kFlagFd;
        f.brs = flags & kFlagBrs;
        f.error = flags & kFlagError;
        f.id = get32(buf + 16);
        f.len = buf[20];
        if (!validFrame(f)) {
            ++counters_.malformed;
            continue;
        }
        std::memcpy(f.data.data(), buf + kHeaderBytes, f.len);
        f.timestampNs = stamps_.toMonotonic(got.wallStampNs);
        if (f.error) {
            applyErrorFrame(stats_, decodeErrorFrame(f));
            if ((f.id & errorMask_) == 0) continue;
            frame = f;
            return true;
        }
        if (!passesFilters(f, filters_)) {
            ++stats_.filteredOut;
            continue;
        }
        ++stats_.rxFrames;
        frame = f;
        return true;
    }
    return false;
}

void LoopbackTransport::setFilters(std::span<const CanFilter> filters)
{
    filters_.assign(filters.begin(), filters.end());
}

} // namespace ns::can
