// `needlesteer scenario insertion --igtl PORT` with `needlesteer igtl-probe` against it: the
// message names and types the console sends, their rate near the configured one, no drops; a plan
// sent to the headless scenario is answered with a refusal STATUS and counted; the options'
// refusals; libopenigtlink's own ClientSocket and message classes receive the poses of a session
// being recorded and each matches the recorded sample of the same time stamp within 0.01 mm and
// 0.01 deg; `needlesteer bench-igtl` measures both phases with every field, the clients receiving
// one pose per tick.
#include "core/kinematics/rotations.hpp"
#include "core/session/session_reader.hpp"
#include "hardware/igtl/igtl_codec.hpp"
#include "hardware/igtl/igtl_framer.hpp"
#include "support/test_support.hpp"
#include "support/verify_ok.hpp"

#include <QElapsedTimer>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QProcess>
#include <QTemporaryDir>
#include <QtTest>
#include <algorithm>
#include <arpa/inet.h>
#include <atomic>
#include <cmath>
#include <igtlClientSocket.h>
#include <igtlMessageHeader.h>
#include <igtlStatusMessage.h>
#include <igtlTransformMessage.h>
#include <map>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <thread>
#include <unistd.h>

namespace nig = ns::igtl;

namespace {

/// A port that was free a moment ago (bound to port 0, read back, closed).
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

/// A NeedleTipToRobot pose as libopenigtlink's own client received it.
struct LibraryPose {
    double time = 0; ///< s, from the header's time stamp
    ::igtl::Matrix4x4 m;
};

/// libopenigtlink's ClientSocket and message classes only (not the project's code): connects
/// (retrying while the scenario boots), reads for `seconds`, keeps every NeedleTipToRobot and
/// counts the types it could unpack (CRC checked by the library).
std::vector<LibraryPose> receiveWithLibrary(int port, double seconds, std::map<std::string, int>& types)
{
    auto socket = ::igtl::ClientSocket::New();
    bool connected = false;
    for (int attempt = 0; attempt < 100 && !connected; ++attempt) {
        connected = socket->ConnectToServer("127.0.0.1", port) == 0;
        if (!connected) QThread::msleep(50);
    }
    std::vector<LibraryPose> poses;
    if (!connected) return poses;
    socket->SetReceiveTimeout(1000);
    QElapsedTimer timer;
    timer.start();
    while (timer.elapsed() < seconds * 1000) {
        auto header = ::igtl::MessageHeader::New();
        header->InitPack();
        if (socket->Receive(header->GetPackPointer(), header->GetPackSize()) != header->GetPackSize()) {
            qInfo("library client: stream ended after %lld ms", static_cast<long long>(timer.elapsed()));
            break;
        }
        header->Unpack();
        const std::string type = header->GetDeviceType(), device = header->GetDeviceName();
        ::igtl::MessageBase::Pointer body;
        auto transform = ::igtl::TransformMessage::New();
        if (type == "TRANSFORM") body = transform;
        if (type == "STATUS") body = ::igtl::StatusMessage::New();
        if (!body) {
            socket->Skip(header->GetBodySizeToRead(), 0);
            continue;
        }
        body->SetMessageHeader(header);
        body->AllocatePack();
        socket->Receive(body->GetPackBodyPointer(), body->GetPackBodySize());
        if (!(body->Unpack(1) & ::igtl::MessageHeader::UNPACK_BODY)) continue;
        ++types[type];
        if (device != "NeedleTipToRobot") continue;
        LibraryPose p;
        unsigned sec = 0, frac = 0;
        transform->GetTimeStamp(&sec, &frac);
        p.time = sec + frac / 4294967296.0;
        transform->GetMatrix(p.m);
        poses.push_back(p);
    }
    qInfo("library client: %zu poses, %lld ms", poses.size(), static_cast<long long>(timer.elapsed()));
    socket->CloseSocket();
    return poses;
}

/// How many poses the server sent per second while the client was connected, by the poses' own
/// time stamps (the sample's time: the loop's scheduled monotonic time since it started, seconds of
/// wall clock whatever --speed is): counted against the span from the first to the last pose
/// received, not against the client's reading time. A loaded machine that boots the scenario late,
/// connects the client late or ends the run early changes how long the client was connected, not
/// the rate the server sent at; a server that sends slower or loses ticks still fails.
double stampRate(const std::vector<LibraryPose>& poses, double& spanSeconds)
{
    spanSeconds = poses.size() < 2 ? 0 : poses.back().time - poses.front().time;
    return spanSeconds > 0 ? static_cast<double>(poses.size() - 1) / spanSeconds : 0;
}

/// Connects, sends one kind of bad input (0 garbage, 1 a 2^63 body, 2 bad CRCs and unknown types),
/// reads until the server closes or 200 ms pass, and does it again until `stop`.
void flood(int port, int kind, const std::atomic<bool>& stop, std::atomic<int>& rounds)
{
    std::vector<std::uint8_t> bytes;
    if (kind == 0) bytes.assign(600, 0xA5);
    if (kind == 1) {
        nig::encodeString(bytes, "Huge", 0, "x");
        bytes.resize(nig::kHeaderSize);
        bytes[42] = 0x80;
    }
    if (kind == 2)
        for (int i = 0; i < 50; ++i) {
            nig::encodeMessage(bytes, "IMAGE", "CT", 0, std::vector<std::uint8_t>(2000, 1));
            nig::encodeString(bytes, "Bad", 0, "crc");
            bytes.back() ^= 1;
        }
    while (!stop) {
        const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
        sockaddr_in sa{};
        sa.sin_family = AF_INET;
        sa.sin_port = htons(static_cast<std::uint16_t>(port));
        sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        if (::connect(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0) {
            ::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL);
            std::uint8_t buf[65536];
            for (int i = 0; i < 20; ++i) {
                pollfd p{fd, POLLIN, 0};
                if (::poll(&p, 1, 10) > 0 && ::recv(fd, buf, sizeof buf, 0) <= 0) break;
            }
            ++rounds;
        } else {
            QThread::msleep(20);
        }
        ::close(fd);
    }
}

} // namespace

class TstCliIgtl : public QObject {
    Q_OBJECT
private slots:
    void scenarioServesAndProbeSees();
    void optionsRefused();
    void libraryClientPosesMatchTheSession();
    void floodOfMalformedClients();
    void benchIgtlMeasuresBothPhases();
};

void TstCliIgtl::scenarioServesAndProbeSees()
{
    const int port = ns::test::freeTcpPort();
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
    r = ns::test::runCli({"igtl-probe", "127.0.0.1:" + std::to_string(ns::test::freeTcpPort()), "--seconds", "0.5"});
    QCOMPARE(r.exitCode, 1);
    QVERIFY2(r.err.find("cannot connect to 127.0.0.1:") != std::string::npos, r.err.c_str());
}

void TstCliIgtl::libraryClientPosesMatchTheSession()
{
    QTemporaryDir dir;
    const QString session = dir.filePath("igtl.nss");
    const int port = ns::test::freeTcpPort();
    QProcess scenario;
    // rcm-steering tilts the needle (left, straight, right): the rotations are not the identity.
    // --speed 2 (the loop at twice its configured rate) keeps the run short; the sends stay at 30 Hz.
    scenario.start(NEEDLESTEER_CLI, {"scenario", "rcm-steering", "--speed", "2", "--json", "--session", session,
                                     "--igtl", QString::number(port)});
    QVERIFY(scenario.waitForStarted());
    std::map<std::string, int> types;
    const std::vector<LibraryPose> poses = receiveWithLibrary(port, 20.0, types); // until the run ends
    QVERIFY(scenario.waitForFinished(60000));
    QCOMPARE(scenario.exitCode(), 0);
    double span = 0;
    const double rate = stampRate(poses, span);
    qInfo("%zu poses over %.2f s of time stamps: %.1f Hz", poses.size(), span, rate);
    // Served to the run's end, however late the client connected (the pose-by-pose check needs only some);
    // sim_time_s counts cycles of the configured period, twice the wall clock's at --speed 2.
    const double end = json(scenario.readAllStandardOutput().toStdString())["sim_time_s"].toDouble() / 2;
    QVERIFY2(span > 1, std::to_string(span).c_str());
    QVERIFY2(!poses.empty() && end - poses.back().time < 0.5, std::to_string(end).c_str());
    QVERIFY2(rate > 24, std::to_string(rate).c_str());              // the configured 30 Hz, less what load costs
    QVERIFY(types["STATUS"] + 1 >= static_cast<int>(poses.size())); // RigState with each pose (the last tick cut)

    const ns::SessionReader reader = ns::test::valueOf(ns::SessionReader::open(session.toStdString()));
    double worstMm = 0, worstDeg = 0, largestTilt = 0;
    int matched = 0;
    for (const LibraryPose& p : poses) {
        const auto samples = ns::test::valueOf(reader.samples(p.time - 0.002, p.time + 0.002));
        const auto it = std::find_if(samples.begin(), samples.end(),
                                     [&](const ns::ControlSample& x) { return std::abs(x.time - p.time) < 1e-6; });
        if (it == samples.end()) continue;
        ++matched;
        const ns::Mat3 r = ns::eulerXyz(ns::Vec3(it->slaveMu[0], it->slaveMu[1], it->slaveMu[2]));
        largestTilt = std::max(largestTilt, std::acos(std::min(1.0, double(p.m[2][2]))) * 180 / M_PI);
        for (int i = 0; i < 3; ++i) {
            worstMm = std::max(worstMm, std::abs(p.m[i][3] - it->tipPosition[static_cast<std::size_t>(i)] * 1000));
            for (int j = 0; j < 3; ++j) // a matrix element's error bounds the angle's (small angles, radians)
                worstDeg = std::max(worstDeg, std::abs(p.m[i][j] - r(i, j)) * 180 / M_PI);
        }
    }
    qInfo("%d of %zu poses matched to a sample at the same time stamp: worst %.2g mm, %.2g deg", matched, poses.size(),
          worstMm, worstDeg);
    QCOMPARE(matched, static_cast<int>(poses.size()));
    QVERIFY(worstMm < 0.01);
    QVERIFY(worstDeg < 0.01);
    if (!poses.empty()) qInfo("poses from %.3f to %.3f s", poses.front().time, poses.back().time);
    QVERIFY(largestTilt > 2); // the comparison covered real rotations
}

void TstCliIgtl::floodOfMalformedClients()
{
    const int port = ns::test::freeTcpPort();
    QProcess scenario;
    scenario.start(NEEDLESTEER_CLI,
                   {"scenario", "insertion", "--speed", "1", "--json", "--igtl", QString::number(port)});
    QVERIFY(scenario.waitForStarted());
    std::atomic<bool> stop{false};
    std::atomic<int> rounds{0};
    std::vector<std::thread> flooders;
    for (int kind = 0; kind < 3; ++kind)
        flooders.emplace_back(flood, port, kind, std::cref(stop), std::ref(rounds));
    std::map<std::string, int> types;
    const std::vector<LibraryPose> poses = receiveWithLibrary(port, 20.0, types); // a good client meanwhile
    stop = true;
    for (auto& t : flooders)
        t.join();
    QVERIFY(scenario.waitForFinished(60000));
    QCOMPARE(scenario.exitCode(), 0);
    const QJsonObject summary = json(scenario.readAllStandardOutput().toStdString());
    const QJsonObject igtl = summary["igtl"].toObject();
    const QJsonObject loop = summary["loop"].toObject();
    qInfo("%d malformed connections; server: %d closed for protocol errors, %d skipped; good client %zu poses; "
          "loop p99 %.0f us, %d deadline misses",
          rounds.load(), igtl["protocol_closed"].toInt(), igtl["skipped"].toInt(), poses.size(),
          loop["period_error_us"].toObject()["p99"].toDouble(), loop["deadline_misses"].toInt());
    // A run that ends early says why (once, on this loaded machine, it ended after 3 s not in
    // insert; the state alone did not say why): the state and the faults of the summary.
    const QByteArray faults = QJsonDocument(summary["faults"].toArray()).toJson(QJsonDocument::Compact);
    QVERIFY2(summary["final_state"].toString() == "insert",
             qPrintable(summary["final_state"].toString() + ", faults " + QString::fromUtf8(faults)));
    QVERIFY(rounds > 30);
    QVERIFY(igtl["protocol_closed"].toInt() >= 10);
    QVERIFY(igtl["skipped"].toInt() >= 100);
    double span = 0;
    const double rate = stampRate(poses, span);
    const double end = summary["sim_time_s"].toDouble(), last = poses.empty() ? 0 : poses.back().time;
    qInfo("good client: %.1f Hz over %.2f s of time stamps, the last at %.3f s of the run's %.3f s", rate, span, last,
          end);
    // Served to the run's end, at the rate, however late the loaded machine let it connect (once,
    // loaded, it saw only 1.6 s of the ~7 s run and the old "span > 3" failed; whether it connected
    // late or the run ended early was not printed then: the state check above and these say which).
    QVERIFY2(span > 1, std::to_string(span).c_str());
    QVERIFY2(end - last < 0.5, (std::to_string(last) + " of " + std::to_string(end)).c_str());
    QVERIFY2(rate > 24, std::to_string(rate).c_str()); // 30 Hz: the flood costs the good client nothing
}

void TstCliIgtl::benchIgtlMeasuresBothPhases()
{
    const double seconds = 2, rate = 30;
    const auto r = ns::test::runCli({"bench-igtl", "--clients", "3", "--rate", "30", "--seconds", "2", "--json"});
    QCOMPARE(r.exitCode, 0);
    const QJsonObject b = json(r.out);
    QVERIFY2(b["server_cpu_clock"].toString().contains("CLOCK_THREAD_CPUTIME_ID"), r.out.c_str());
    QCOMPARE(b["clients"].toInt(), 3);
    QVERIFY(b["sched_fifo"].isBool());
    for (const char* name : {"without_clients", "with_clients"}) {
        const QJsonObject p = b[name].toObject();
        for (const char* key : {"cycles", "deadline_misses", "skipped_periods", "seconds", "server_cpu_ms",
                                "server_cpu_ms_per_s", "server_ticks", "messages_sent", "messages_dropped"})
            QVERIFY2(p[key].isDouble(), (std::string(name) + "." + key + ": " + r.out).c_str());
        const QJsonObject e = p["period_error_us"].toObject();
        for (const char* key : {"p50", "p99", "p999", "max", "mean"})
            QVERIFY2(e[key].isDouble(), (std::string(name) + ".period_error_us." + key).c_str());
        QVERIFY(e["p50"].toDouble() <= e["p99"].toDouble() && e["p99"].toDouble() <= e["max"].toDouble());
        QVERIFY(p["cycles"].toInt() > 1000); // 1 kHz for 2 s and more
        QVERIFY(p["seconds"].toDouble() >= seconds);
        QVERIFY2(p["server_cpu_ms"].toDouble() > 0, r.out.c_str()); // it polls and ticks in both phases
        QVERIFY(p["server_ticks"].toInt() > 0.8 * rate * seconds);
    }
    const QJsonObject without = b["without_clients"].toObject(), with = b["with_clients"].toObject();
    QCOMPARE(without["messages_sent"].toInt(), 0);
    QVERIFY(without["server_cpu_us_per_message"].isNull());
    QVERIFY(without["clients"].toArray().isEmpty());
    QVERIFY(with["server_cpu_us_per_message"].toDouble() > 0);
    QCOMPARE(with["messages_dropped"].toInt(), 0);
    const QJsonArray clients = with["clients"].toArray();
    QCOMPARE(clients.size(), 3);
    qint64 received = 0;
    for (const auto& v : clients) {
        const QJsonObject c = v.toObject();
        QVERIFY2(c["error"].isNull(), r.out.c_str());
        QCOMPARE(c["unpack_failures"].toInt(), 0);
        // One NeedleTipToRobot per server tick over the client's own connected span (so a slow
        // start under load does not count against it); about rate x seconds, never more.
        const double poses = c["poses"].toDouble(), connected = c["seconds"].toDouble();
        qInfo("client: %.0f poses in %.2f s (%.1f Hz), %d messages", poses, connected, c["pose_rate_hz"].toDouble(),
              c["messages"].toInt());
        QVERIFY2(connected >= seconds, r.out.c_str());
        QVERIFY2(poses > 0.8 * rate * connected && poses < 1.1 * rate * connected + 2, r.out.c_str());
        QVERIFY(c["messages"].toDouble() >= 6 * poses); // each tick: tip, base, plan, rig state, force, depth
        received += c["messages"].toInt();
    }
    // The server's count for the window is within what the clients read in their longer span.
    QVERIFY2(with["messages_sent"].toInt() <= received && with["messages_sent"].toInt() > 0.8 * received,
             r.out.c_str());
    qInfo("server: %.2f ms CPU per s without clients, %.2f with 3 (%.2f us per message); loop p99 %.0f / %.0f us",
          without["server_cpu_ms_per_s"].toDouble(), with["server_cpu_ms_per_s"].toDouble(),
          with["server_cpu_us_per_message"].toDouble(), without["period_error_us"].toObject()["p99"].toDouble(),
          with["period_error_us"].toObject()["p99"].toDouble());

    const auto refused = ns::test::runCli({"bench-igtl", "--clients", "9"});
    QCOMPARE(refused.exitCode, 2);
    QVERIFY2(refused.err.find("--clients") != std::string::npos, refused.err.c_str());
}

QTEST_GUILESS_MAIN(TstCliIgtl)
#include "tst_cli_igtl.moc"
