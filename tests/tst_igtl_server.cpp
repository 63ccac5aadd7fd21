// The OpenIGTLink server (hardware/igtl/igtl_server) over loopback TCP: four clients at the send
// rate, a client that never reads (its drops counted, another client loses nothing), a client
// sending garbage (closed, counted, the others unaffected), reconnects, the client limit, what
// clients send queued for the application and a reply to one client, the [HOST:]PORT option.
#include "hardware/igtl/igtl_codec.hpp"
#include "hardware/igtl/igtl_framer.hpp"
#include "hardware/igtl/igtl_server.hpp"

#include <QtTest>
#include <arpa/inet.h>
#include <chrono>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <thread>
#include <unistd.h>

namespace nig = ns::igtl;
using Bytes = std::vector<std::uint8_t>;
using Clock = std::chrono::steady_clock;

namespace {

/// A test client on plain sockets and the project's framer.
class TestClient {
public:
    explicit TestClient(std::uint16_t port, int receiveBuffer = 0)
    {
        fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
        if (receiveBuffer > 0) ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receiveBuffer, sizeof receiveBuffer);
        sockaddr_in sa{};
        sa.sin_family = AF_INET;
        sa.sin_port = htons(port);
        sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0;
    }
    ~TestClient() { close(); }
    void close()
    {
        if (fd_ >= 0) ::close(fd_);
        fd_ = -1;
    }
    bool connected() const { return connected_; }
    void send(const Bytes& b) { QCOMPARE(::send(fd_, b.data(), b.size(), MSG_NOSIGNAL), ssize_t(b.size())); }

    /// Reads for `seconds` (or until the peer closes); returns false when the peer closed.
    bool readFor(double seconds)
    {
        const auto end = Clock::now() + std::chrono::duration<double>(seconds);
        std::uint8_t buf[65536];
        while (Clock::now() < end) {
            pollfd p{fd_, POLLIN, 0};
            if (::poll(&p, 1, 20) <= 0) continue;
            const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
            if (n <= 0) return false;
            framer_.feed({buf, static_cast<std::size_t>(n)});
            nig::Message m;
            while (framer_.next(m) == nig::FrameStatus::Message)
                messages.push_back(m);
        }
        return true;
    }
    std::size_t count(const std::string& device) const
    {
        return static_cast<std::size_t>(
            std::count_if(messages.begin(), messages.end(), [&](const auto& m) { return m.header.device == device; }));
    }

    std::vector<nig::Message> messages;

private:
    int fd_ = -1;
    bool connected_ = false;
    nig::StreamFramer framer_;
};

/// A source like the console's: a pose and a numbered STRING per tick (optionally padded).
struct CountingSource {
    std::atomic<int> tick{0};
    std::size_t padding = 0;
    std::size_t extraStrings = 0;
    void operator()(Bytes& out)
    {
        const int n = tick++;
        nig::Transform t;
        t.translationM = {0.001 * n, 0, 0};
        nig::encodeTransform(out, "NeedleTipToRobot", n / 30.0, t);
        nig::encodeString(out, "Tick", n / 30.0, std::to_string(n) + std::string(padding, ' '));
        for (std::size_t i = 0; i < extraStrings; ++i)
            nig::encodeString(out, "Pad", n / 30.0, std::string(padding, 'x'));
    }
};

nig::ServerConfig testConfig(double rateHz)
{
    nig::ServerConfig c;
    c.port = 0; // any free port
    c.rateHz = rateHz;
    return c;
}

bool waitFor(const std::function<bool()>& cond, double seconds = 2.0)
{
    const auto end = Clock::now() + std::chrono::duration<double>(seconds);
    while (Clock::now() < end) {
        if (cond()) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return cond();
}

} // namespace

class TstIgtlServer : public QObject {
    Q_OBJECT
private slots:
    void fourClientsAtTheRate();
    void slowClientDropsOnlyItsOwn();
    void garbageClientIsClosed();
    void clientsReconnect();
    void clientLimit();
    void receivedIsQueuedAndRepliesGoToOneClient();
    void hostPortOption();
    void otherAddressWarns();
};

void TstIgtlServer::fourClientsAtTheRate()
{
    CountingSource source;
    nig::IgtlServer server(testConfig(30), std::ref(source));
    QVERIFY(server.start().ok());
    std::vector<std::unique_ptr<TestClient>> clients;
    for (int i = 0; i < 4; ++i) {
        clients.push_back(std::make_unique<TestClient>(server.port()));
        QVERIFY(clients.back()->connected());
    }
    QVERIFY(waitFor([&] { return server.stats().clients == 4; }));
    std::vector<std::thread> readers;
    for (auto& c : clients)
        readers.emplace_back([&c] { c->readFor(2.0); });
    for (auto& t : readers)
        t.join();
    for (auto& c : clients) {
        const std::size_t n = c->count("NeedleTipToRobot");
        qInfo("client: %zu transforms in 2 s", n);
        QVERIFY2(n >= 50 && n <= 66, std::to_string(n).c_str());     // 60 at 30 Hz
        QVERIFY(c->count("Tick") + 1 >= n && c->count("Tick") <= n); // the last tick may be cut by the end
        QVERIFY(nig::decodeTransform(c->messages.front()).ok());
    }
    const nig::ServerStats s = server.stats();
    QCOMPARE(s.dropped, std::uint64_t{0});
    QCOMPARE(s.accepted, std::uint64_t{4});
}

void TstIgtlServer::slowClientDropsOnlyItsOwn()
{
    CountingSource source;
    source.padding = 400;
    source.extraStrings = 6;
    nig::ServerConfig config = testConfig(200);
    config.queueMessages = 32;
    config.socketSendBuffer = 4096;
    nig::IgtlServer server(config, std::ref(source));
    QVERIFY(server.start().ok());
    TestClient slow(server.port(), 4096); // connects and never reads
    TestClient good(server.port());
    QVERIFY(slow.connected() && good.connected());
    QVERIFY(waitFor([&] { return server.stats().clients == 2; }));
    const auto started = Clock::now();
    QVERIFY(good.readFor(1.5));
    const double elapsed = std::chrono::duration<double>(Clock::now() - started).count();
    const nig::ServerStats s = server.stats();
    qInfo("after %.2f s: %llu dropped (the slow client), %llu sent, good client %zu ticks", elapsed,
          static_cast<unsigned long long>(s.dropped), static_cast<unsigned long long>(s.sent), good.count("Tick"));
    QVERIFY(s.dropped > 100);
    // The good client got every tick, in order: none of the drops were its own.
    int expect = -1;
    for (const auto& m : good.messages) {
        if (m.header.device != "Tick") continue;
        const auto text = nig::decodeString(m);
        QVERIFY(text.ok());
        const int n = std::stoi(text->text);
        if (expect >= 0) QCOMPARE(n, expect);
        expect = n + 1;
    }
    QVERIFY2(good.count("Tick") > 150, std::to_string(good.count("Tick")).c_str()); // ~300 at 200 Hz in 1.5 s
    QVERIFY(good.count("Pad") + 6 >= 6 * good.count("Tick") && good.count("Pad") <= 6 * good.count("Tick"));
}

void TstIgtlServer::garbageClientIsClosed()
{
    CountingSource source;
    nig::IgtlServer server(testConfig(30), std::ref(source));
    QVERIFY(server.start().ok());
    TestClient good(server.port());
    TestClient bad(server.port());
    QVERIFY(waitFor([&] { return server.stats().clients == 2; }));
    const std::string http = "GET / HTTP/1.1\r\nHost: localhost\r\n\r\nand more bytes to fill a whole header.....";
    bad.send(Bytes(http.begin(), http.end()));
    QVERIFY(!bad.readFor(2.0)); // the server closed it
    QVERIFY(waitFor([&] { return server.stats().protocolClosed == 1; }));
    const nig::ServerStats s = server.stats();
    QVERIFY2(s.lastError.find("header version") != std::string::npos, s.lastError.c_str());
    QCOMPARE(s.clients, std::size_t{1});
    // An oversized announcement from another client: closed on the header alone.
    TestClient huge(server.port());
    Bytes m;
    nig::encodeString(m, "Huge", 0, "x");
    m.resize(nig::kHeaderSize);
    m[42] = 0x80;
    huge.send(m);
    QVERIFY(!huge.readFor(2.0));
    QVERIFY(waitFor([&] { return server.stats().protocolClosed == 2; }));
    const std::size_t before = good.messages.size();
    QVERIFY(good.readFor(1.0));
    QVERIFY(good.messages.size() > before);
    QVERIFY2(good.count("NeedleTipToRobot") >= 25, std::to_string(good.count("NeedleTipToRobot")).c_str());
    QCOMPARE(server.stats().clients, std::size_t{1}); // the good client went on
}

void TstIgtlServer::clientsReconnect()
{
    CountingSource source;
    nig::IgtlServer server(testConfig(30), std::ref(source));
    QVERIFY(server.start().ok());
    for (int round = 0; round < 3; ++round) {
        TestClient c(server.port());
        QVERIFY(c.connected());
        QVERIFY(c.readFor(0.3));
        QVERIFY2(c.count("NeedleTipToRobot") >= 4, std::to_string(c.count("NeedleTipToRobot")).c_str());
    } // each one vanishes here
    QVERIFY(waitFor([&] { return server.stats().disconnected == 3; }));
    const nig::ServerStats s = server.stats();
    QCOMPARE(s.accepted, std::uint64_t{3});
    QCOMPARE(s.clients, std::size_t{0});
}

void TstIgtlServer::clientLimit()
{
    nig::ServerConfig config = testConfig(30);
    config.maxClients = 4;
    CountingSource source;
    nig::IgtlServer server(config, std::ref(source));
    QVERIFY(server.start().ok());
    std::vector<std::unique_ptr<TestClient>> clients;
    for (int i = 0; i < 4; ++i)
        clients.push_back(std::make_unique<TestClient>(server.port()));
    QVERIFY(waitFor([&] { return server.stats().clients == 4; }));
    TestClient fifth(server.port());
    QVERIFY(!fifth.readFor(1.0)); // closed at once
    QCOMPARE(server.stats().refused, std::uint64_t{1});
    QCOMPARE(server.stats().clients, std::size_t{4});
}

void TstIgtlServer::receivedIsQueuedAndRepliesGoToOneClient()
{
    nig::IgtlServer server(testConfig(30)); // no source: only what is posted
    QVERIFY(server.start().ok());
    TestClient a(server.port());
    TestClient b(server.port());
    QVERIFY(waitFor([&] { return server.stats().clients == 2; }));
    Bytes msgs;
    nig::Transform t;
    t.translationM = {0.005, -0.004, -0.04};
    nig::encodeTransform(msgs, "TargetToRobot", 1.0, t);
    Bytes bad;
    nig::encodeString(bad, "Bad", 1.0, "crc");
    bad.back() ^= 0xFF;
    msgs.insert(msgs.end(), bad.begin(), bad.end());
    a.send(msgs);
    std::vector<nig::ReceivedMessage> got;
    QVERIFY(waitFor([&] {
        for (auto& r : server.takeReceived())
            got.push_back(std::move(r));
        return !got.empty() && server.stats().skipped == 1;
    }));
    QCOMPARE(got.size(), std::size_t{1});
    QCOMPARE(got[0].message.header.device, std::string("TargetToRobot"));
    const auto target = nig::decodeTransform(got[0].message);
    QVERIFY(target.ok());
    QVERIFY(std::abs(target->translationM[2] + 0.04) < 1e-7);
    QVERIFY(server.stats().lastError.find("CRC-64 mismatch") != std::string::npos);

    Bytes reply;
    nig::encodeStatus(reply, "TargetToRobot", 1.0, {nig::kStatusAccessDenied, 0, "wrong-step", "not in planning"});
    server.sendTo(got[0].clientId, reply);
    Bytes all;
    nig::encodeString(all, "Event", 1.0, "to everyone");
    server.post(all);
    QVERIFY(a.readFor(0.5));
    QVERIFY(b.readFor(0.1));
    QCOMPARE(a.messages.size(), std::size_t{2});
    QCOMPARE(a.messages[0].header.type, std::string("STATUS"));
    QCOMPARE(nig::decodeStatus(a.messages[0])->errorName, std::string("wrong-step"));
    QCOMPARE(b.messages.size(), std::size_t{1});
    QCOMPARE(b.messages[0].header.device, std::string("Event"));
}

void TstIgtlServer::hostPortOption()
{
    nig::ServerConfig c;
    QVERIFY(nig::parseHostPort("18945", c).ok());
    QCOMPARE(c.host, std::string("127.0.0.1"));
    QCOMPARE(c.port, std::uint16_t{18945});
    QVERIFY(nig::parseHostPort("localhost:2000", c).ok());
    QCOMPARE(c.host, std::string("127.0.0.1"));
    QVERIFY(nig::parseHostPort("0.0.0.0:18944", c).ok());
    QCOMPARE(c.host, std::string("0.0.0.0"));
    const auto refused = [](const char* text, const char* why) {
        nig::ServerConfig x;
        const ns::Status s = nig::parseHostPort(text, x);
        QVERIFY2(!s.ok() && s.error().why.find(why) != std::string::npos, text);
    };
    refused("0", "not in [1, 65535]");
    refused("65536", "not in [1, 65535]");
    refused("18944x", "not a number");
    refused("slicer.local:18944", "not a numeric IPv4");
    refused("127.0.0.1:", "not a number");
}

void TstIgtlServer::otherAddressWarns()
{
    nig::ServerConfig config = testConfig(30);
    config.host = "127.0.0.2"; // loopback, but not the default address
    nig::IgtlServer server(config);
    QVERIFY(server.start().ok());
    QCOMPARE(server.warnings().size(), std::size_t{1});
    QVERIFY(server.warnings()[0].find("127.0.0.2") != std::string::npos);
    nig::IgtlServer plain(testConfig(30));
    QVERIFY(plain.start().ok());
    QVERIFY(plain.warnings().empty());
    nig::ServerConfig taken = testConfig(30);
    taken.port = plain.port();
    nig::IgtlServer second(taken);
    const ns::Status s = second.start();
    QVERIFY(!s.ok());
    QVERIFY2(s.error().why.find("cannot listen") != std::string::npos, s.error().message().c_str());
}

QTEST_APPLESS_MAIN(TstIgtlServer)
#include "tst_igtl_server.moc"
