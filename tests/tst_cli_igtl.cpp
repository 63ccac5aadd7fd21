// `needlesteer scenario insertion --igtl PORT` with `needlesteer igtl-probe` against it: the
// message names and types the console sends, their rate near the configured one, no drops; a plan
// sent to the headless scenario is answered with a refusal STATUS and counted; the options'
// refusals.
#include "hardware/igtl/igtl_codec.hpp"
#include "hardware/igtl/igtl_framer.hpp"
#include "support/test_support.hpp"

#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QProcess>
#include <QtTest>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

namespace nig = ns::igtl;

namespace {

/// A port that was free a moment ago (bound to port 0, read back, closed).
int freePort()
{
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in sa{};
    sa.sin_family = AF_INET;
    sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa);
    socklen_t len = sizeof sa;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&sa), &len);
    ::close(fd);
    return ntohs(sa.sin_port);
}

QJsonObject json(const std::string& text)
{
    return QJsonDocument::fromJson(QByteArray::fromStdString(text)).object();
}

/// Connects (retrying while the scenario boots), sends a target, reads until a STATUS answers it.
std::optional<nig::StatusMessage> sendPlan(int port)
{
    int fd = -1;
    for (int attempt = 0; attempt < 100 && fd < 0; ++attempt) {
        fd = ::socket(AF_INET, SOCK_STREAM, 0);
        sockaddr_in sa{};
        sa.sin_family = AF_INET;
        sa.sin_port = htons(static_cast<std::uint16_t>(port));
        sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        if (::connect(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) != 0) {
            ::close(fd);
            fd = -1;
            QThread::msleep(50);
        }
    }
    if (fd < 0) return std::nullopt;
    std::vector<std::uint8_t> b;
    nig::Transform t;
    t.translationM = {0.006, -0.004, -0.04};
    nig::encodeTransform(b, "TargetToRobot", 0, t);
    ::send(fd, b.data(), b.size(), MSG_NOSIGNAL);
    nig::StreamFramer f;
    std::uint8_t buf[65536];
    for (int i = 0; i < 200; ++i) {
        pollfd p{fd, POLLIN, 0};
        if (::poll(&p, 1, 20) <= 0) continue;
        const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
        if (n <= 0) break;
        f.feed({buf, static_cast<std::size_t>(n)});
        nig::Message m;
        while (f.next(m) == nig::FrameStatus::Message)
            if (m.header.type == "STATUS" && m.header.device == "TargetToRobot") {
                ::close(fd);
                auto s = nig::decodeStatus(m);
                return s.ok() ? std::optional(*s) : std::nullopt;
            }
    }
    ::close(fd);
    return std::nullopt;
}

} // namespace

class TstCliIgtl : public QObject {
    Q_OBJECT
private slots:
    void scenarioServesAndProbeSees();
    void optionsRefused();
};

void TstCliIgtl::scenarioServesAndProbeSees()
{
    const int port = freePort();
    QProcess scenario;
    scenario.start(NEEDLESTEER_CLI, {"scenario", "insertion", "--speed", "1", "--json", "--igtl", QString::number(port),
                                     "--igtl-rate", "30"});
    QVERIFY(scenario.waitForStarted());
    const auto reply = sendPlan(port); // also waits until the server listens
    QVERIFY(reply.has_value());
    QCOMPARE(reply->code, std::uint16_t{nig::kStatusAccessDenied});
    QVERIFY2(!reply->message.empty(), reply->errorName.c_str());

    const auto probe =
        ns::test::runCli({"igtl-probe", "127.0.0.1:" + std::to_string(port), "--seconds", "2", "--json"});
    QCOMPARE(probe.exitCode, 0);
    const QJsonObject p = json(probe.out);
    QVERIFY2(p["closed"].isNull(), probe.out.c_str());
    QCOMPARE(p["skipped"].toInt(), 0);
    QMap<QString, QString> types;
    for (const auto& v : p["messages"].toArray()) {
        const QJsonObject m = v.toObject();
        types[m["name"].toString()] = m["type"].toString();
        if (m["name"] == "NeedleTipToRobot" || m["name"] == "RigState") {
            const double rate = m["rate_hz"].toDouble();
            qInfo("%s: %.2f Hz", qPrintable(m["name"].toString()), rate);
            QVERIFY2(rate > 27 && rate < 33, probe.out.c_str()); // configured 30 Hz
        }
    }
    QCOMPARE(types["NeedleTipToRobot"], QString("TRANSFORM"));
    QCOMPARE(types["NeedleBaseToRobot"], QString("TRANSFORM"));
    QCOMPARE(types["Plan"], QString("POINT"));
    QCOMPARE(types["RigState"], QString("STATUS"));
    QCOMPARE(types["NeedleForce"], QString("SENSOR"));
    QCOMPARE(types["NeedleDepth"], QString("SENSOR"));

    QVERIFY(scenario.waitForFinished(60000));
    QCOMPARE(scenario.exitCode(), 0);
    const QJsonObject igtl = json(scenario.readAllStandardOutput().toStdString())["igtl"].toObject();
    QCOMPARE(igtl["port"].toInt(), port);
    QCOMPARE(igtl["clients_accepted"].toInt(), 2);
    QCOMPARE(igtl["messages_dropped"].toInt(), 0);
    QCOMPARE(igtl["plans_refused"].toInt(), 1);
    QCOMPARE(igtl["received"].toInt(), 1);
    QVERIFY(igtl["messages_sent"].toInt() > 300);
}

void TstCliIgtl::optionsRefused()
{
    auto r = ns::test::runCli({"scenario", "insertion", "--igtl", "70000"});
    QCOMPARE(r.exitCode, 2);
    QVERIFY2(r.err.find("port 70000 is not in [1, 65535]") != std::string::npos, r.err.c_str());
    r = ns::test::runCli({"igtl-probe", "nohost:1"});
    QCOMPARE(r.exitCode, 2);
    QVERIFY2(r.err.find("not a numeric IPv4") != std::string::npos, r.err.c_str());
    r = ns::test::runCli({"igtl-probe", "127.0.0.1:" + std::to_string(freePort()), "--seconds", "0.5"});
    QCOMPARE(r.exitCode, 1);
    QVERIFY2(r.err.find("cannot connect to 127.0.0.1:") != std::string::npos, r.err.c_str());
}

QTEST_GUILESS_MAIN(TstCliIgtl)
#include "tst_cli_igtl.moc"
