#include "hardware/igtl/igtl_server.hpp"

#include <algorithm>
#include <arpa/inet.h>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <pthread.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

namespace ns::igtl {

namespace {

constexpr std::size_t kInboxCapacity = 4096;
constexpr std::size_t kReadChunk = 64 * 1024;

std::int64_t nowNs()
{
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

std::string errnoText(int e)
{
    return std::strerror(e);
}

std::uint64_t bodySizeAt(std::span<const std::uint8_t> header)
{
    std::uint64_t v = 0;
    for (int i = 42; i < 50; ++i)
        v = (v << 8) | header[static_cast<std::size_t>(i)];
    return v;
}

} // namespace

struct IgtlServer::Client {
    std::uint64_t id = 0;
    int fd = -1;
    std::string peer; // "ADDRESS:PORT"
    StreamFramer framer;
    std::deque<std::vector<std::uint8_t>> queue;
    std::size_t queuedBytes = 0;
    std::size_t headOffset = 0; // bytes of queue.front() already written
    bool closed = false;
    explicit Client(FramerLimits limits) : framer(limits) {}
};

std::vector<std::span<const std::uint8_t>> splitMessages(std::span<const std::uint8_t> bytes)
{
    std::vector<std::span<const std::uint8_t>> out;
    std::size_t pos = 0;
    while (bytes.size() - pos >= kHeaderSize) {
        const std::uint64_t body = bodySizeAt(bytes.subspan(pos, kHeaderSize));
        if (body > bytes.size() - pos - kHeaderSize) break;
        const std::size_t n = kHeaderSize + static_cast<std::size_t>(body);
        out.push_back(bytes.subspan(pos, n));
        pos += n;
    }
    return out;
}

Status parseHostPort(std::string_view text, ServerConfig& config)
{
    const Error bad{"--igtl '" + std::string(text) + "'", ""};
    std::string host = config.host;
    std::string_view portText = text;
    if (const auto colon = text.rfind(':'); colon != std::string_view::npos) {
        host = std::string(text.substr(0, colon));
        portText = text.substr(colon + 1);
        if (host == "localhost") host = "127.0.0.1";
        in_addr addr{};
        if (inet_pton(AF_INET, host.c_str(), &addr) != 1)
            return Error{bad.what, "host '" + host + "' is not a numeric IPv4 address (or localhost)"};
    }
    if (portText.empty() || portText.size() > 5 || portText.find_first_not_of("0123456789") != std::string_view::npos)
        return Error{bad.what, "port '" + std::string(portText) + "' is not a number in [1, 65535]"};
    const unsigned long port = std::stoul(std::string(portText));
    if (port < 1 || port > 65535) return Error{bad.what, "port " + std::to_string(port) + " is not in [1, 65535]"};
    config.host = host;
    config.port = static_cast<std::uint16_t>(port);
    return {};
}

IgtlServer::IgtlServer(ServerConfig config, Source source) : config_(std::move(config)), source_(std::move(source)) {}

IgtlServer::~IgtlServer()
{
    stop();
}

Status IgtlServer::start()
{
    const std::string where = "OpenIGTLink server " + config_.host + ":" + std::to_string(config_.port);
    if (!(config_.rateHz > 0 && config_.rateHz <= 1000))
        return Error{where, "send rate " + std::to_string(config_.rateHz) + " Hz is not in (0, 1000]"};
    in_addr addr{};
    const std::string host = config_.host == "localhost" ? "127.0.0.1" : config_.host;
    if (inet_pton(AF_INET, host.c_str(), &addr) != 1) return Error{where, "host is not a numeric IPv4 address"};
    listenFd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (listenFd_ < 0) return Error{where, "socket() failed: " + errnoText(errno)};
    const int one = 1;
    ::setsockopt(listenFd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in sa{};
    sa.sin_family = AF_INET;
    sa.sin_port = htons(config_.port);
    sa.sin_addr = addr;
    if (::bind(listenFd_, reinterpret_cast<sockaddr*>(&sa), sizeof sa) != 0 || ::listen(listenFd_, 16) != 0) {
        const int e = errno;
        ::close(listenFd_);
        listenFd_ = -1;
        return Error{where, "cannot listen: " + errnoText(e)};
    }
    socklen_t len = sizeof sa;
    ::getsockname(listenFd_, reinterpret_cast<sockaddr*>(&sa), &len);
    boundPort_ = ntohs(sa.sin_port);
    if (host != "127.0.0.1")
        warnings_.push_back("OpenIGTLink server listens on " + host + ":" + std::to_string(boundPort_) +
                            ", reachable from other computers (the default is 127.0.0.1 only)");
    wakeFd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    stopping_ = false;
    thread_ = std::thread([this] { run(); });
    nativeThread_ = thread_.native_handle();
    return {};
}

void IgtlServer::stop()
{
    if (thread_.joinable()) {
        stopping_ = true;
        wake();
        thread_.join();
    }
    for (auto& c : clients_)
        if (c->fd >= 0) ::close(c->fd);
    clients_.clear();
    clientCount_ = 0;
    if (listenFd_ >= 0) ::close(listenFd_);
    if (wakeFd_ >= 0) ::close(wakeFd_);
    listenFd_ = wakeFd_ = -1;
}

void IgtlServer::wake()
{
    const std::uint64_t one = 1;
    if (wakeFd_ >= 0) {
        [[maybe_unused]] const auto n = ::write(wakeFd_, &one, sizeof one);
    }
}

void IgtlServer::post(std::vector<std::uint8_t> messages)
{
    sendTo(0, std::move(messages));
}

void IgtlServer::sendTo(std::uint64_t clientId, std::vector<std::uint8_t> messages)
{
    {
        std::lock_guard lock(mutex_);
        if (inbox_.size() >= kInboxCapacity) {
            ++postDropped_;
            return;
        }
        inbox_.push_back({clientId, std::move(messages)});
    }
    wake();
}

std::vector<ReceivedMessage> IgtlServer::takeReceived()
{
    std::lock_guard lock(mutex_);
    std::vector<ReceivedMessage> out(std::make_move_iterator(received_.begin()),
                                     std::make_move_iterator(received_.end()));
    received_.clear();
    return out;
}

ServerStats IgtlServer::stats() const
{
    ServerStats s;
    s.accepted = accepted_;
    s.refused = refused_;
    s.disconnected = disconnected_;
    s.protocolClosed = protocolClosed_;
    s.skipped = skipped_;
    s.received = receivedCount_;
    s.receivedDropped = receivedDropped_;
    s.sent = sent_;
    s.dropped = dropped_;
    s.postDropped = postDropped_;
    s.ticks = ticks_;
    s.clients = clientCount_;
    std::lock_guard lock(mutex_);
    s.lastError = lastError_;
    return s;
}

double IgtlServer::threadCpuSeconds() const
{
    if (!thread_.joinable()) return -1;
    clockid_t clock{};
    timespec t{};
    if (::pthread_getcpuclockid(nativeThread_, &clock) != 0 || ::clock_gettime(clock, &t) != 0) return -1;
    return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_nsec) * 1e-9;
}

void IgtlServer::run()
{
    pthread_setname_np(pthread_self(), "igtl-server"); // for top -H and the CPU figure in the README
    const auto period = static_cast<std::int64_t>(std::llround(1e9 / config_.rateHz));
    std::int64_t nextTick = nowNs();
    std::vector<pollfd> fds;
    while (!stopping_) {
        const std::int64_t now = nowNs();
        if (now >= nextTick) {
            tick();
            nextTick += period;
            if (nextTick < now) nextTick = now + period; // fell behind: no burst of catch-up ticks
        }
        drainInbox();
        fds.assign({{listenFd_, POLLIN, 0}, {wakeFd_, POLLIN, 0}});
        for (const auto& c : clients_)
            fds.push_back({c->fd, static_cast<short>(POLLIN | (c->queue.empty() ? 0 : POLLOUT)), 0});
        const auto waitMs = static_cast<int>(std::max<std::int64_t>(0, (nextTick - nowNs() + 999999) / 1000000));
        if (::poll(fds.data(), fds.size(), waitMs) < 0 && errno != EINTR) break;
        if (fds[1].revents & POLLIN) {
            std::uint64_t v;
            [[maybe_unused]] auto n = ::read(wakeFd_, &v, sizeof v);
        }
        for (std::size_t i = 0; i < clients_.size(); ++i) {
            Client& c = *clients_[i];
            const short ev = fds[i + 2].revents;
            if (!c.closed && (ev & (POLLIN | POLLHUP | POLLERR))) readClient(c);
            if (!c.closed && (ev & POLLOUT)) writeClient(c);
        }
        std::erase_if(clients_, [](const auto& c) { return c->closed; });
        clientCount_ = clients_.size();
        if (fds[0].revents & POLLIN) acceptClients();
    }
}

void IgtlServer::tick()
{
    ++ticks_;
    if (!source_ || clients_.empty()) return;
    tickBuffer_.clear();
    source_(tickBuffer_);
    for (auto& c : clients_)
        enqueue(*c, tickBuffer_);
}

void IgtlServer::drainInbox()
{
    std::vector<Outgoing> batch;
    {
        std::lock_guard lock(mutex_);
        batch.swap(inbox_);
    }
    for (const Outgoing& o : batch)
        for (auto& c : clients_)
            if (o.clientId == 0 || o.clientId == c->id) enqueue(*c, o.bytes);
}

void IgtlServer::enqueue(Client& c, std::span<const std::uint8_t> messages)
{
    for (const auto m : splitMessages(messages)) {
        if (c.queue.size() >= config_.queueMessages || c.queuedBytes + m.size() > config_.queueBytes) {
            ++dropped_;
            continue;
        }
        c.queue.emplace_back(m.begin(), m.end());
        c.queuedBytes += m.size();
    }
}

void IgtlServer::acceptClients()
{
    for (;;) {
        sockaddr_in from{};
        socklen_t fromLen = sizeof from;
        const int fd = ::accept4(listenFd_, reinterpret_cast<sockaddr*>(&from), &fromLen, SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (fd < 0) return;
        if (clients_.size() >= config_.maxClients) {
            ++refused_; // before the close the client sees
            ::close(fd);
            continue;
        }
        const int one = 1;
        ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        if (config_.socketSendBuffer > 0)
            ::setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &config_.socketSendBuffer, sizeof config_.socketSendBuffer);
        auto c = std::make_unique<Client>(config_.limits);
        c->id = nextClientId_++;
        c->fd = fd;
        char address[INET_ADDRSTRLEN] = "?";
        ::inet_ntop(AF_INET, &from.sin_addr, address, sizeof address);
        c->peer = std::string(address) + ":" + std::to_string(ntohs(from.sin_port));
        clients_.push_back(std::move(c));
        ++accepted_;
        clientCount_ = clients_.size();
    }
}

void IgtlServer::readClient(Client& c)
{
    std::uint8_t buf[kReadChunk];
    for (;;) {
        const ssize_t n = ::recv(c.fd, buf, sizeof buf, MSG_DONTWAIT);
        if (n == 0) return closeClient(c, disconnected_, "");
        if (n < 0) {
            if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return;
            return closeClient(c, disconnected_, "client " + std::to_string(c.id) + ": " + errnoText(errno));
        }
        c.framer.feed({buf, static_cast<std::size_t>(n)});
        for (;;) {
            Message m;
            const FrameStatus s = c.framer.next(m);
            if (s == FrameStatus::NeedMore) break;
            if (s == FrameStatus::Closed)
                return closeClient(c, protocolClosed_, "client " + std::to_string(c.id) + ": " + c.framer.reason());
            std::lock_guard lock(mutex_);
            if (s == FrameStatus::Skipped) {
                ++skipped_;
                lastError_ = "client " + std::to_string(c.id) + ": " + c.framer.reason();
            } else if (received_.size() >= config_.receivedCapacity) {
                ++receivedDropped_;
            } else {
                received_.push_back({c.id, c.peer, std::move(m)});
                ++receivedCount_;
            }
        }
    }
}

void IgtlServer::writeClient(Client& c)
{
    while (!c.queue.empty()) {
        const auto& head = c.queue.front();
        const ssize_t n =
            ::send(c.fd, head.data() + c.headOffset, head.size() - c.headOffset, MSG_DONTWAIT | MSG_NOSIGNAL);
        if (n < 0) {
            if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return;
            return closeClient(c, disconnected_, "client " + std::to_string(c.id) + ": " + errnoText(errno));
        }
        c.headOffset += static_cast<std::size_t>(n);
        if (c.headOffset < head.size()) return;
        c.queuedBytes -= head.size();
        c.queue.pop_front();
        c.headOffset = 0;
        ++sent_;
    }
}

void IgtlServer::closeClient(Client& c, std::atomic<std::uint64_t>& counter, std::string why)
{
    // Explained, and the client out of the count, before the reason's counter moves: whoever sees
    // the counter sees the reason and the client gone. All of it before the close the client sees.
    if (!why.empty()) {
        std::lock_guard lock(mutex_);
        lastError_ = std::move(why);
    }
    --clientCount_;
    ++counter;
    ::close(c.fd);
    c.fd = -1;
    c.closed = true;
}

} // namespace ns::igtl
