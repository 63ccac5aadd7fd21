#pragma once
// CAN between processes on this machine, so that the simulated rig can run as its own process
// (`needlesteer rig-sim`) and the console can die and come back while the rig keeps running.
//
// Design (a bus without a hub, so no participant is a single point of failure):
// - A bus is a directory, <base>/needlesteer-bus-<name> (base: LoopbackOptions::directory,
//   else $NEEDLESTEER_BUS_DIR, else /tmp), created 0700 and required to be owned by the user.
// - Every endpoint owns a UDP socket bound to 127.0.0.1:<ephemeral port> and one file in the
//   directory named "<pid>-<n>-<port>", which it holds open with an exclusive flock().
// - send() delivers one datagram per frame to every other endpoint of the directory (one
//   sendmmsg call); the endpoint never receives its own frames, as on a CAN_RAW socket.
// - Membership: the directory is watched with inotify; the peer table is rebuilt (getdents64
//   into a fixed buffer, no allocation) at the next send after a file appears, disappears or
//   is closed. A file whose flock can be taken belongs to a dead process and is removed, so a
//   crashed (SIGKILLed) participant is cleaned up by whoever sends next.
// - Datagrams: a 21-byte little-endian header (magic, version, flags, bus hash, sender token,
//   sender sequence number, id, length) then the payload; datagrams of another bus or malformed
//   ones are dropped and counted. Receivers count gaps in each sender's sequence as rxDropped.
//
// Why UDP and not AF_UNIX datagrams: an AF_UNIX datagram socket accepts at most
// net.unix.max_dgram_qlen (10 by default) queued datagrams, i.e. one 1 ms cycle's worth of frames;
// a UDP socket queues by bytes (SO_RCVBUF, 1 MiB requested here: about a thousand frames).
#include "core/text/result.hpp"
#include "hardware/can/can_clock.hpp"
#include "hardware/can/transport.hpp"

#include <array>
#include <cstdint>
#include <netinet/in.h>
#include <span>
#include <string>
#include <vector>

namespace ns::can {

struct LoopbackOptions {
    /// Parent directory of the bus directories; empty: $NEEDLESTEER_BUS_DIR, else /tmp.
    std::string directory;
    /// Requested SO_RCVBUF (the kernel caps it at net.core.rmem_max).
    int receiveBufferBytes = 1 << 20;
};

struct LoopbackCounters {
    std::uint64_t peerOverruns = 0; ///< deliveries to one peer refused by its full socket (EAGAIN)
    std::uint64_t malformed = 0;    ///< datagrams dropped: wrong magic/version/bus, bad length
    std::uint64_t staleRemoved = 0; ///< files of dead endpoints this endpoint removed
    std::uint64_t rescans = 0;      ///< peer table rebuilds
    std::uint64_t peersIgnored = 0; ///< peers beyond kMaxPeers at the last rebuild
};

/// Not thread-safe: one thread sends and receives. After fork(), the child must not use the
/// parent's endpoint (open its own; the inherited descriptors close at exit).
class LoopbackTransport final : public CanTransport {
public:
    static constexpr std::size_t kMaxPeers = 64;
    static constexpr std::size_t kHeaderBytes = 21;

    LoopbackTransport() = default;
    ~LoopbackTransport() override;
    LoopbackTransport(const LoopbackTransport&) = delete;
    LoopbackTransport& operator=(const LoopbackTransport&) = delete;

    /// Joins bus `bus` ([A-Za-z0-9._-], 1..64 characters), or an Error "loopback bus 'x'" with the
    /// reason (naming the directory or the failed call). Not real-time.
    Status open(const std::string& bus, const LoopbackOptions& options = {});
    /// Leaves the bus (removes this endpoint's file). Safe to call twice.
    void close();
    bool isOpen() const { return socket_ >= 0; }

    /// Real-time safe (no allocation). A frame is Ok once handed to every known peer;
    /// peers whose queue is full miss it (counters().peerOverruns, their rxDropped).
    SendResult send(const CanFrame& frame) override;
    /// Real-time safe. Timestamp: the kernel's receive stamp converted to CLOCK_MONOTONIC.
    bool receive(CanFrame& frame) override;
    void setFilters(std::span<const CanFilter> filters) override;
    void setErrorMask(std::uint32_t mask) override { errorMask_ = mask; }
    TransportStats stats() const override { return stats_; }
    std::string name() const override { return "loop-" + bus_; }
    int pollFd() const override { return socket_; }

    /// Rebuilds the peer table now (also done automatically on membership change). Not real-time.
    void refreshPeers();
    /// Peers in the table (as of the last rebuild).
    std::size_t peerCount() const { return peerCount_; }
    const LoopbackCounters& counters() const { return counters_; }
    /// This endpoint's file and the bus directory.
    std::string endpointPath() const { return directory_ + "/" + fileName_; }
    const std::string& directory() const { return directory_; }
    /// The directory a bus lives in for these options.
    static std::string busDirectory(const std::string& bus, const LoopbackOptions& options = {});

private:
    struct Peer {
        sockaddr_in addr{};
    };
    struct SenderSeq {
        std::uint32_t token = 0;
        std::uint32_t lastSeq = 0;
        bool used = false;
    };

    void drainMembershipEvents();
    void trackSequence(std::uint32_t token, std::uint32_t seq);

    int socket_ = -1;
    int dirFd_ = -1;
    int inotifyFd_ = -1;
    int fileFd_ = -1;
    std::string bus_;
    std::string directory_;
    std::string fileName_;
    std::uint16_t port_ = 0;
    std::uint32_t busHash_ = 0;
    std::uint32_t token_ = 0;
    std::uint32_t seq_ = 0;
    std::uint32_t errorMask_ = 0;
    std::vector<CanFilter> filters_;
    std::array<Peer, kMaxPeers> peers_{};
    std::size_t peerCount_ = 0;
    std::array<SenderSeq, kMaxPeers> senders_{};
    std::size_t nextSenderSlot_ = 0;
    TransportStats stats_;
    ReceiveStampConverter stamps_;
    LoopbackCounters counters_;
    alignas(8) std::array<char, 8192> direntBuffer_{};
};

} // namespace ns::can
