#pragma once
// The OpenIGTLink server: one non-real-time thread of its own, poll(2) over non-blocking TCP
// sockets. At the send rate it asks its source for the current messages (the source runs on this
// thread: it reads the loop's snapshot, never the loop itself) and queues them to every client;
// post() adds messages from any other thread (events); sendTo() answers one client. Each client has
// a bounded queue: a slow or dead client loses messages (counted), it never blocks a producer.
// Whole messages received from clients are framed (igtl_framer) and queued for the application,
// which decides what they mean: nothing here acts on them. A client whose stream cannot be framed
// is disconnected (counted, with the reason).
#include "core/text/result.hpp"
#include "hardware/igtl/igtl_framer.hpp"

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <pthread.h>
#include <span>
#include <string>
#include <thread>
#include <vector>

namespace ns::igtl {

inline constexpr std::uint16_t kDefaultPort = 18944;

struct ServerConfig {
    std::string host = "127.0.0.1";     ///< numeric IPv4 ("localhost" is 127.0.0.1); another address is warned about
    std::uint16_t port = kDefaultPort;  ///< 0: any free port (see IgtlServer::port())
    double rateHz = 30;                 ///< how often the source is asked, (0, 1000]
    std::size_t maxClients = 8;         ///< more are accepted and closed at once (counted)
    std::size_t queueMessages = 256;    ///< per client; a full queue drops the new message
    std::size_t queueBytes = 1u << 20;  ///< per client
    std::size_t receivedCapacity = 256; ///< messages waiting for the application
    int socketSendBuffer = 0;           ///< SO_SNDBUF of each client's socket, bytes; 0: the system's
    FramerLimits limits{};
};

/// One message from a client, for the application.
struct ReceivedMessage {
    std::uint64_t clientId = 0;
    std::string peer; ///< the client's address, "127.0.0.1:40512"
    Message message;
};

struct ServerStats {
    std::uint64_t accepted = 0;        ///< connections accepted (reconnects count again)
    std::uint64_t refused = 0;         ///< closed at once: maxClients reached
    std::uint64_t disconnected = 0;    ///< closed by the peer or by a socket error
    std::uint64_t protocolClosed = 0;  ///< closed because the stream could not be framed
    std::uint64_t skipped = 0;         ///< whole messages skipped (bad CRC, unknown type, ...)
    std::uint64_t received = 0;        ///< whole messages queued for the application
    std::uint64_t receivedDropped = 0; ///< ... or dropped because the application's queue was full
    std::uint64_t sent = 0;            ///< messages written to sockets
    std::uint64_t dropped = 0;         ///< messages not queued to a client whose queue was full
    std::uint64_t postDropped = 0;     ///< post()/sendTo() messages over the inbox's capacity
    std::uint64_t ticks = 0;           ///< times the source was asked
    std::size_t clients = 0;           ///< connected now
    std::string lastError;             ///< the last protocol / socket reason, "" when none
};

class IgtlServer {
public:
    /// Appends the messages to send now (whole encoded messages, any number) to `out`.
    using Source = std::function<void(std::vector<std::uint8_t>& out)>;

    explicit IgtlServer(ServerConfig config, Source source = {});
    ~IgtlServer();
    IgtlServer(const IgtlServer&) = delete;
    IgtlServer& operator=(const IgtlServer&) = delete;

    /// Binds, listens and starts the thread. Errors name the address and the reason.
    Status start();
    void stop();

    std::uint16_t port() const { return boundPort_; }
    /// "OpenIGTLink server listens on 0.0.0.0:18944, not only this computer" and the like.
    const std::vector<std::string>& warnings() const { return warnings_; }

    /// Queues whole encoded messages for every client (any thread but the real-time one).
    void post(std::vector<std::uint8_t> messages);
    /// Queues whole encoded messages for one client (a reply).
    void sendTo(std::uint64_t clientId, std::vector<std::uint8_t> messages);
    /// What clients sent since the last call, oldest first.
    std::vector<ReceivedMessage> takeReceived();
    ServerStats stats() const;
    /// The CPU time the server's thread has used so far (its CLOCK_THREAD_CPUTIME_ID, read with
    /// pthread_getcpuclockid from any thread), s; -1 when the thread is not running. For the
    /// benchmark (`needlesteer bench-igtl`): the server's own cost, not the process's.
    double threadCpuSeconds() const;

private:
    struct Client;
    struct Outgoing {
        std::uint64_t clientId; ///< 0: every client
        std::vector<std::uint8_t> bytes;
    };

    void run();
    void tick();
    void acceptClients();
    void readClient(Client& c);
    void writeClient(Client& c);
    void drainInbox();
    void enqueue(Client& c, std::span<const std::uint8_t> messages);
    void closeClient(Client& c, std::atomic<std::uint64_t>& counter, std::string why);
    void wake();

    ServerConfig config_;
    Source source_;
    int listenFd_ = -1;
    int wakeFd_ = -1;
    std::uint16_t boundPort_ = 0;
    std::vector<std::string> warnings_;
    std::thread thread_;
    pthread_t nativeThread_{}; // thread_'s, for threadCpuSeconds() (a const read)
    std::atomic<bool> stopping_{false};
    std::vector<std::unique_ptr<Client>> clients_; // the server thread's own
    std::uint64_t nextClientId_ = 1;
    std::vector<std::uint8_t> tickBuffer_;

    mutable std::mutex mutex_; // guards inbox_, received_, lastError_
    std::vector<Outgoing> inbox_;
    std::deque<ReceivedMessage> received_;
    std::string lastError_;

    std::atomic<std::uint64_t> accepted_{0}, refused_{0}, disconnected_{0}, protocolClosed_{0}, skipped_{0},
        receivedCount_{0}, receivedDropped_{0}, sent_{0}, dropped_{0}, postDropped_{0}, ticks_{0};
    std::atomic<std::size_t> clientCount_{0};
};

/// Splits a buffer of whole encoded messages at their headers (a truncated tail is ignored).
std::vector<std::span<const std::uint8_t>> splitMessages(std::span<const std::uint8_t> bytes);

/// "[HOST:]PORT" (HOST numeric IPv4 or "localhost"; PORT 1..65535) into `config`'s host and port.
Status parseHostPort(std::string_view text, ServerConfig& config);

} // namespace ns::igtl
