// `needlesteer session from-trace` on hostile traces (issues 14.4, 14.6, 16): --out naming an
// input, an empty trace, a FIFO, a 12-digit timestamp, time stamps out of order, a CAN FD frame
// on a classic bus and SYNC at twice the configured rate. Each is refused or reported by name,
// and nothing is destroyed or left behind.
#include "support/test_support.hpp"

#include <QElapsedTimer>
#include <QTemporaryDir>
#include <QtTest>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

using namespace ns;
using Json = nlohmann::json;

namespace {

bool contains(const std::string& s, const std::string& part)
{
    return s.find(part) != std::string::npos;
}

bool exists(const std::string& p)
{
    return ::access(p.c_str(), F_OK) == 0;
}

std::vector<std::string> linesOf(const std::string& text)
{
    std::vector<std::string> out;
    std::istringstream is(text);
    std::string l;
    while (std::getline(is, l))
        out.push_back(l);
    return out;
}

void writeLines(const std::string& path, const std::vector<std::string>& lines)
{
    std::ofstream o(path);
    for (const auto& l : lines)
        o << l << "\n";
}

/// "(1700000000.123456) rest" -> microseconds and rest.
std::pair<long long, std::string> splitTime(const std::string& line)
{
    const auto close = line.find(')');
    const std::string stamp = line.substr(1, close - 1);
    const auto dot = stamp.find('.');
    return {std::stoll(stamp.substr(0, dot)) * 1000000 + std::stoll(stamp.substr(dot + 1)), line.substr(close + 1)};
}

std::string joinTime(long long us, const std::string& rest)
{
    char buf[32];
    std::snprintf(buf, sizeof buf, "(%lld.%06lld)", us / 1000000, us % 1000000);
    return buf + rest;
}

} // namespace

class TestCliTraceHostile : public QObject {
    Q_OBJECT
    QTemporaryDir dir_;
    std::string trace_, slave_, config_;

    std::string path(const char* name) const { return dir_.filePath(name).toStdString(); }
    test::ProcessResult fromTrace(const std::vector<std::string>& traces, const std::string& out,
                                  const std::vector<std::string>& extra = {})
    {
        std::vector<std::string> args{"session", "from-trace"};
        args.insert(args.end(), traces.begin(), traces.end());
        args.insert(args.end(), {"--config", config_, "--out", out});
        args.insert(args.end(), extra.begin(), extra.end());
        return test::runCli(args, {}, 120000);
    }

private slots:
    void initTestCase()
    {
        trace_ = path("T.log");
        slave_ = path("T.slave.log");
        config_ = path("rig.json");
        std::ofstream(config_) << test::readFile(test::resourcePath("config/classic-can-rig.json"));
        const auto r = test::runCli({"scenario", "insertion", "--trace", trace_, "--config", config_, "--json"});
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        QVERIFY(exists(slave_));
        const auto ok = fromTrace({trace_, slave_}, path("ok.db"));
        QVERIFY2(ok.exitCode == 0, ok.err.c_str());
        QVERIFY2(!contains(ok.err, "warning"), ok.err.c_str()); // a sound trace draws no warning
    }

    void outNamingAnInputIsRefused()
    {
        const std::string before = test::readFile(trace_);
        auto r = fromTrace({trace_, slave_}, trace_, {"--overwrite"});
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(contains(r.err, "--out names the trace"), r.err.c_str());
        QCOMPARE(test::readFile(trace_), before);
        const std::string config = test::readFile(config_);
        r = fromTrace({trace_, slave_}, config_, {"--overwrite"});
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(contains(r.err, "--out names the input"), r.err.c_str());
        QCOMPARE(test::readFile(config_), config);
    }

    void emptyTraceSaysSoAndLeavesNothing()
    {
        const std::string empty = path("empty.log"), out = path("empty.db");
        std::ofstream(empty).close();
        const auto r = fromTrace({empty}, out);
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(contains(r.err, "no session written") && contains(r.err, "no frames"), r.err.c_str());
        QVERIFY(!exists(out));
    }

    void fifoIsRefusedWithoutHanging()
    {
        const std::string fifo = path("fifo.log");
        QCOMPARE(::mkfifo(fifo.c_str(), 0600), 0);
        QElapsedTimer t;
        t.start();
        const auto r = fromTrace({fifo}, path("fifo.db"));
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(contains(r.err, "not a regular file"), r.err.c_str());
        QVERIFY(t.elapsed() < 30000);
    }

    void twelveDigitTimestampIsRefused()
    {
        // 14.4: overflowed int64 nanoseconds and gave a session with a negative duration.
        const std::string bad = path("future.log");
        std::ofstream(bad) << "(123456789012.000000) vcan-master 080#\n";
        const auto r = fromTrace({bad}, path("future.db"));
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(contains(r.err, "beyond") && contains(r.err, "line 1"), r.err.c_str());
        QVERIFY(!exists(path("future.db")));
    }

    void timesOutOfOrderAreReported()
    {
        std::vector<std::string> lines = linesOf(test::readFile(trace_));
        QVERIFY(lines.size() > 1000);
        std::swap(lines[500], lines[700]); // a shuffled stretch
        // Two SYNCs at the same time (a period apart on the bus).
        std::vector<std::size_t> syncs;
        for (std::size_t i = 1000; i < lines.size() && syncs.size() < 2; ++i)
            if (contains(lines[i], " 080#")) syncs.push_back(i);
        QCOMPARE(syncs.size(), std::size_t(2));
        lines[syncs[1]] = joinTime(splitTime(lines[syncs[0]]).first, splitTime(lines[syncs[1]]).second);
        const std::string shuffled = path("shuffled.log");
        writeLines(shuffled, lines);
        const std::string out = path("shuffled.db");
        const auto r = fromTrace({shuffled, slave_}, out);
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        QVERIFY2(contains(r.err, "go back in time") && contains(r.err, "exactly the time of the SYNC"), r.err.c_str());
        const Json j = Json::parse(r.out);
        QVERIFY(j["non_monotonic_times"].get<int>() >= 1);
        QVERIFY(j["equal_times"].get<int>() >= 1);
        // In the session too: the summary note.
        const auto ex = test::runCli({"session", "export", out, "--csv", path("shuffled-export")});
        QVERIFY2(ex.exitCode == 0, ex.err.c_str());
        QVERIFY(contains(test::readFile(path("shuffled-export") + "/events.csv"), "same time as the SYNC before"));
    }

    void fdFrameOnAClassicBusIsRefused()
    {
        std::vector<std::string> lines = linesOf(test::readFile(trace_));
        const auto [us, rest] = splitTime(lines[300]);
        lines.insert(lines.begin() + 301, joinTime(us, " vcan-master 215##100112233445566778899AABB R"));
        const std::string fd = path("fd.log"), out = path("fd.db");
        writeLines(fd, lines);
        const auto r = fromTrace({fd, slave_}, out);
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(contains(r.err, "CAN FD frame on bus 'master'") && contains(r.err, "classic"), r.err.c_str());
        QVERIFY(!exists(out));
    }

    void syncAtTwiceTheRateIsRefused()
    {
        // Every time halved relative to the first record: a 1 ms SYNC against the classic 2 ms profile.
        const auto halve = [](const std::string& in, const std::string& outPath, long long origin) {
            std::vector<std::string> lines = linesOf(test::readFile(in));
            for (auto& l : lines) {
                const auto [us, rest] = splitTime(l);
                l = joinTime(origin + (us - origin) / 2, rest);
            }
            writeLines(outPath, lines);
        };
        const long long origin = splitTime(linesOf(test::readFile(trace_)).front()).first;
        halve(trace_, path("fast.log"), origin);
        halve(slave_, path("fast.slave.log"), origin);
        const std::string out = path("fast.db");
        const auto r = fromTrace({path("fast.log"), path("fast.slave.log")}, out);
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(contains(r.err, "another profile") && contains(r.err, "can.period_us"), r.err.c_str());
        QVERIFY(!exists(out));
    }
};

QTEST_GUILESS_MAIN(TestCliTraceHostile)
#include "tst_cli_trace_hostile.moc"
