// The console's OpenIGTLink link without widgets: needlesteer-console's --igtl / --igtl-rate
// options (app/console/console_options) and ConsoleStack with options.igtl (app/console/igtl_link):
// a client gets the live needle pose from the simulated rig's loop at the send rate; a target
// sent in the planning step waits for the clinician ("awaiting-confirm") in the stack's plan
// review (app/console/plan_review), never applied by itself; a malformed one is refused with the reason; a port in use
// becomes a warning.
#include "app/console/console_controller.hpp"
#include "app/console/console_options.hpp"
#include "app/console/console_stack.hpp"
#include "app/console/igtl_link.hpp"
#include "app/console/plan_review.hpp"
#include "core/config/config_paths.hpp"
#include "hardware/igtl/igtl_codec.hpp"
#include "hardware/igtl/igtl_framer.hpp"
#include "support/test_support.hpp"
#include "support/verify_ok.hpp"

#include <QtTest>
#include <arpa/inet.h>
#include <chrono>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

using namespace ns;
namespace nig = ns::igtl;

namespace {

struct Client {
    int fd = -1;
    nig::StreamFramer framer;
    std::vector<nig::Message> messages;
    explicit Client(int port)
    {
        fd = ::socket(AF_INET, SOCK_STREAM, 0);
        sockaddr_in sa{};
        sa.sin_family = AF_INET;
        sa.sin_port = htons(static_cast<std::uint16_t>(port));
        sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        QVERIFY(::connect(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0);
    }
    ~Client() { ::close(fd); }
    /// Reads for ms of wall-clock time. (It counted 10 ms per poll, also for the polls that found
    /// data at once, so under load it stopped early: 19 ticks where 1 s holds 30, a CI failure.)
    void read(int ms)
    {
        std::uint8_t buf[65536];
        const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
        while (std::chrono::steady_clock::now() < end) {
            pollfd p{fd, POLLIN, 0};
            if (::poll(&p, 1, 10) <= 0) continue;
            const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
            if (n <= 0) return;
            framer.feed({buf, static_cast<std::size_t>(n)});
            nig::Message m;
            while (framer.next(m) == nig::FrameStatus::Message)
                messages.push_back(m);
        }
    }
    std::optional<nig::StatusMessage> statusFor(const std::string& device) const
    {
        for (const auto& m : messages)
            if (m.header.type == "STATUS" && m.header.device == device) return *nig::decodeStatus(m);
        return std::nullopt;
    }
};

app::ConsoleOptionsResult parse(const QStringList& args)
{
    return app::parseConsoleOptions(QStringList{"needlesteer-console"} + args);
}

} // namespace

class TstIgtlConsole : public QObject {
    Q_OBJECT
    Json config_;

private slots:
    void initTestCase() { config_ = parseJsonText(test::readFile(defaultRigConfigPath()), "default").value(); }
    void options();
    void liveStackServesAndHoldsPlans();
    void portInUseIsAWarning();
};

void TstIgtlConsole::options()
{
    auto r = parse({"--igtl", "18944"});
    QVERIFY(r.options);
    QCOMPARE(r.options->igtl, std::string("18944"));
    QCOMPARE(r.options->igtlRateHz, 30.0);
    r = parse({"--igtl", "0.0.0.0:2000", "--igtl-rate", "60"});
    QVERIFY(r.options);
    QCOMPARE(r.options->igtlRateHz, 60.0);
    QVERIFY(parse({}).options->igtl.empty());
    r = parse({"--igtl", "99999"});
    QCOMPARE(r.exitCode, 2);
    QVERIFY2(r.error.find("port 99999 is not in [1, 65535]") != std::string::npos, r.error.c_str());
    r = parse({"--igtl", "18944", "--igtl-rate", "0"});
    QCOMPARE(r.exitCode, 2);
    QVERIFY2(r.error.find("--igtl-rate") != std::string::npos, r.error.c_str());
    r = parse({"--igtl", "18944", "--demo"});
    QCOMPARE(r.exitCode, 2);
    QVERIFY2(r.error.find("live rig") != std::string::npos, r.error.c_str());
}

void TstIgtlConsole::liveStackServesAndHoldsPlans()
{
    const int port = test::freeTcpPort();
    app::ConsoleStackOptions o;
    o.realTimeScheduling = false;
    o.igtl = std::to_string(port);
    app::ConsoleStack stack(o);
    NS_VERIFY_OK(stack.start(config_));
    QVERIFY(stack.igtl());
    QCOMPARE(int(stack.igtl()->port()), port);
    Client c(port);
    c.read(1000);
    std::size_t tips = 0;
    for (const auto& m : c.messages)
        tips += m.header.device == "NeedleTipToRobot";
    QVERIFY2(tips >= 20 && tips <= 40, std::to_string(tips).c_str()); // 30 Hz for 1 s
    QVERIFY(stack.controller()->snapshot().step == ProcedureStep::SetTargetAndEntry);

    std::vector<std::uint8_t> b;
    nig::Transform target;
    target.translationM = {0.006, -0.004, -0.04};
    nig::encodeTransform(b, "TargetToRobot", 0, target);
    nig::Transform skew = target;
    skew.rotation[1] = 0.4;
    nig::encodeTransform(b, "ImageToRobot", 0, skew);
    QCOMPARE(::send(c.fd, b.data(), b.size(), MSG_NOSIGNAL), ssize_t(b.size()));
    c.read(500);
    const auto accepted = c.statusFor("TargetToRobot");
    QVERIFY(accepted.has_value());
    QVERIFY2(accepted->errorName == "awaiting-confirm", (accepted->errorName + ": " + accepted->message).c_str());
    const auto refused = c.statusFor("ImageToRobot");
    QVERIFY(refused.has_value());
    QCOMPARE(refused->errorName, std::string("malformed"));
    stack.controller()->poll(); // the review takes the link's plans at the controller's poll
    const auto& plans = stack.planReview()->held();
    QCOMPARE(plans.size(), std::size_t{1});
    QCOMPARE(plans[0].device, std::string("TargetToRobot"));
    QCOMPARE(plans[0].kind, app::PlanKind::TargetToRobot);
    QVERIFY2(plans[0].peer.rfind("127.0.0.1:", 0) == 0, plans[0].peer.c_str());
    QVERIFY((plans[0].target - Vec3(0.006, -0.004, -0.04)).norm() < 1e-6);
    QVERIFY2(plans[0].check.rfind("reachable", 0) == 0, plans[0].check.c_str());
    QCOMPARE(stack.igtl()->stats().plansRefused, std::uint64_t{1});
    QCOMPARE(stack.igtl()->stats().plansReceived, std::uint64_t{2});
    c.read(200);
    QVERIFY(!stack.controller()->snapshot().targetSet); // held for the clinician, not applied
    stack.stop();
    QVERIFY(!stack.igtl());
}

void TstIgtlConsole::portInUseIsAWarning()
{
    const int port = test::freeTcpPort();
    nig::ServerConfig taken;
    taken.port = static_cast<std::uint16_t>(port);
    nig::IgtlServer squatter(taken);
    NS_VERIFY_OK(squatter.start());
    app::ConsoleStackOptions o;
    o.realTimeScheduling = false;
    o.igtl = "127.0.0.1:" + std::to_string(port);
    app::ConsoleStack stack(o);
    NS_VERIFY_OK(stack.start(config_));
    QVERIFY(!stack.igtl());
    bool warned = false;
    for (const auto& w : stack.warnings())
        warned = warned || w.find("OpenIGTLink off: ") != std::string::npos;
    QVERIFY(warned);
}

QTEST_GUILESS_MAIN(TstIgtlConsole)
#include "tst_igtl_console.moc"
