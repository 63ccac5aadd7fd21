// Crash safety: a child records synthetic samples at 1 kHz real time, is killed with SIGKILL
// mid-run (16 times, at spread moments; the loss figures are printed at the end), and the file
// must open with its samples continuous, at most the last 100 ms missing, and every event up to
// the last stored sample present.
#include "core/session/recorder.hpp"
#include "core/session/ring_source.hpp"
#include "core/session/session_reader.hpp"
#include "core/session/synthetic_session.hpp"
#include "support/test_rings.hpp"
#include "support/verify_ok.hpp"

#include <QTemporaryDir>
#include <QtTest>
#include <atomic>
#include <csignal>
#include <ctime>
#include <fcntl.h>
#include <spawn.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

extern char** environ;

using namespace ns;

namespace {

// Progress of the child, in a small file both processes map (the child is a fresh exec of this
// program: forking a multi-threaded test process and starting threads in the child is unsafe).
struct Shared {
    std::atomic<std::uint64_t> produced{0}; // samples pushed by the child's producer
    std::atomic<std::int64_t> startNs{0};   // CLOCK_MONOTONIC of sample 0
    std::atomic<int> recording{0};
};

std::int64_t monoNs()
{
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

constexpr double kPeriod = 1e-3;
constexpr int kEventEvery = 50; // samples

Shared* mapShared(const std::string& file, bool create)
{
    const int fd = open(file.c_str(), create ? O_RDWR | O_CREAT | O_TRUNC : O_RDWR, 0600);
    if (fd < 0) return nullptr;
    if (create && ftruncate(fd, sizeof(Shared)) != 0) {
        close(fd);
        return nullptr;
    }
    void* mem = mmap(nullptr, sizeof(Shared), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    close(fd);
    if (mem == MAP_FAILED) return nullptr;
    return create ? new (mem) Shared : static_cast<Shared*>(mem);
}

constexpr const char* kChildEnv = "NS_SESSION_CRASH_CHILD";   // the session file to record
constexpr const char* kSharedEnv = "NS_SESSION_CRASH_SHARED"; // the progress file

[[noreturn]] void childRecords(const std::string& path, Shared* shared)
{
    // Rings with the control loop's ring interface, seen by the recorder through the adapters.
    using SampleRing = SpscRing<ControlSample, 4096>;
    using EventRing = SpscRing<SessionEvent, 256>;
    auto samples = std::make_unique<SampleRing>();
    auto events = std::make_unique<EventRing>();
    RingSampleSource<SampleRing> sampleSource(*samples);
    RingEventSource<EventRing> eventSource(*events);
    RecorderOptions o;
    o.path = path;
    o.configJson = "{}";
    Recorder rec(o, sampleSource, &eventSource);
    test::require(rec.start());
    shared->recording.store(1);
    SyntheticProcedure proc(SyntheticOptions{30, 1000, 9});
    const std::int64_t start = monoNs();
    shared->startNs.store(start);
    for (std::uint64_t i = 0; i < 30000; ++i) {
        const std::int64_t due = start + static_cast<std::int64_t>(i) * 1000000;
        timespec ts{static_cast<time_t>(due / 1000000000), static_cast<long>(due % 1000000000)};
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
        ControlSample s = proc.next();
        s.time = static_cast<double>(i) * kPeriod;
        samples->push(s);
        if (i % kEventEvery == 0) {
            SessionEvent e;
            e.time = s.time;
            e.kind = SessionEventKind::OperatorAction;
            e.to = static_cast<std::uint8_t>((i / kEventEvery) % 256);
            e.value = {static_cast<double>(i / kEventEvery), 0};
            e.setReason("periodic marker");
            events->push(e);
        }
        shared->produced.store(i + 1, std::memory_order_release);
    }
    _exit(3); // not reached in the test: the parent kills us first
}

} // namespace

class TestSessionCrash : public QObject {
    Q_OBJECT
    std::vector<double> losses_; // s lost per kill (what the producer had made, not in the file)
private slots:
    void sigkillLosesAtMostTheLast100ms_data()
    {
        // 16 kills at spread moments (1.1 s + 0..450 ms of recording: every phase of the
        // recorder's poll / commit cycle), for the bound in core/session/README.md.
        QTest::addColumn<int>("extraSamples");
        for (int k = 0; k < 16; ++k)
            QTest::addRow("kill %d", k + 1) << (k * 31) % 457;
    }
    void sigkillLosesAtMostTheLast100ms()
    {
        QFETCH(int, extraSamples);
        QTemporaryDir dir;
        const std::string path = dir.filePath("killed.nss").toStdString();
        const std::string sharedFile = dir.filePath("progress.bin").toStdString();
        Shared* shared = mapShared(sharedFile, true);
        QVERIFY(shared != nullptr);
        std::vector<std::string> env;
        for (char** e = environ; *e != nullptr; ++e)
            env.emplace_back(*e);
        env.push_back(std::string(kChildEnv) + "=" + path);
        env.push_back(std::string(kSharedEnv) + "=" + sharedFile);
        std::vector<char*> envp;
        for (auto& e : env)
            envp.push_back(e.data());
        envp.push_back(nullptr);
        std::string self = QCoreApplication::applicationFilePath().toStdString();
        char* argv[] = {self.data(), nullptr};
        pid_t pid = -1;
        QCOMPARE(posix_spawn(&pid, self.c_str(), nullptr, nullptr, argv, envp.data()), 0);

        // Let it run about a second of real time, then kill it without warning.
        const std::int64_t deadline = monoNs() + 20'000'000'000;
        const std::uint64_t killAt = 1100 + static_cast<std::uint64_t>(extraSamples);
        while (shared->produced.load(std::memory_order_acquire) < killAt && monoNs() < deadline)
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
        const std::uint64_t produced = shared->produced.load(std::memory_order_acquire);
        const std::int64_t killNs = monoNs();
        QCOMPARE(kill(pid, SIGKILL), 0);
        int status = 0;
        QCOMPARE(waitpid(pid, &status, 0), pid);
        QVERIFY(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
        QVERIFY2(produced >= killAt, "child did not produce samples in time");
        const double killTime = 1e-9 * static_cast<double>(killNs - shared->startNs.load());
        munmap(shared, sizeof(Shared));

        SessionReader r = test::valueOf(SessionReader::open(path));
        QCOMPARE(r.info().endState, std::string("recording")); // the writer never closed it
        const auto samples = test::valueOf(r.samples(-1, 1e9));
        QVERIFY(!samples.empty());
        QCOMPARE(samples.front().time, 0.0);
        for (std::size_t i = 1; i < samples.size(); ++i) {
            if (std::fabs(samples[i].time - samples[i - 1].time - kPeriod) > 1e-8) {
                QFAIL(qPrintable(QString("gap after sample %1 (t=%2 s)").arg(i - 1).arg(samples[i - 1].time)));
            }
        }
        const double last = samples.back().time;
        const double lastProduced = static_cast<double>(produced - 1) * kPeriod;
        qInfo("produced %llu samples (last t=%.3f s), stored %zu (last t=%.3f s), kill at t=%.3f s",
              static_cast<unsigned long long>(produced), lastProduced, samples.size(), last, killTime);
        QVERIFY(last <= lastProduced + 0.01);
        losses_.push_back(lastProduced - last);
        // At most the last 100 ms of what the loop had produced are missing (commitInterval 50 ms +
        // pollInterval + one commit, core/session/README.md). Under ThreadSanitizer one SQLite commit
        // takes several times longer (0.113 s was lost once in 16 kills, at load 4): the bound is
        // then 150 ms; this build is here for its race reports.
#if defined(__SANITIZE_THREAD__)
        constexpr double kLossBound = 0.150;
#else
        constexpr double kLossBound = 0.100;
#endif
        QVERIFY2(lastProduced - last <= kLossBound, qPrintable(QString("%1 s missing").arg(lastProduced - last)));
        // And against the wall clock at the kill (the producer may itself lag on a loaded machine;
        // sanitizer builds get extra room for it).
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
        constexpr double kWallSlack = 0.4;
#else
        constexpr double kWallSlack = 0.1;
#endif
        QVERIFY2(killTime - last <= kWallSlack, qPrintable(QString("%1 s before the kill").arg(killTime - last)));

        // Every event of the cycles before the last stored sample's is there, in order, none twice
        // (the producer, like the loop, pushes a cycle's events after its sample: the last cycle's
        // may come with the next pass). The recorder popped events before samples once and lost one
        // from an earlier cycle (CI, ThreadSanitizer: stored to 1.501 s, the event at 1.500 s gone).
        const double eventPeriod = kEventEvery * kPeriod;
        const std::size_t expected = static_cast<std::size_t>(std::ceil(last / eventPeriod - 1e-9));
        QVERIFY2(
            r.events().size() >= expected,
            qPrintable(QString("%1 events stored, %2 before t = %3 s").arg(r.events().size()).arg(expected).arg(last)));
        for (std::size_t k = 0; k < r.events().size(); ++k) {
            QCOMPARE(r.events()[k].value[0], static_cast<double>(k));
            QCOMPARE(r.events()[k].time, static_cast<double>(k * kEventEvery) * kPeriod);
        }
        QVERIFY(r.verify().empty());
    }
    void cleanupTestCase()
    {
        if (losses_.empty()) return;
        double sum = 0, lo = 1e9, hi = 0;
        for (double l : losses_) {
            sum += l;
            lo = std::min(lo, l);
            hi = std::max(hi, l);
        }
        qInfo("SIGKILL loss over %zu kills: min %.0f ms, mean %.0f ms, max %.0f ms", losses_.size(), lo * 1e3,
              sum / static_cast<double>(losses_.size()) * 1e3, hi * 1e3);
    }
};

// QTEST_GUILESS_MAIN, plus the child's entry when this program is re-run as the recording child.
int main(int argc, char** argv)
{
    if (const char* session = std::getenv(kChildEnv)) {
        const char* progress = std::getenv(kSharedEnv);
        Shared* shared = progress != nullptr ? mapShared(progress, false) : nullptr;
        if (shared == nullptr) return 4;
        childRecords(session, shared);
    }
    QCoreApplication app(argc, argv);
    TestSessionCrash test;
    QTEST_SET_MAIN_SOURCE_PATH
    return QTest::qExec(&test, argc, argv);
}
#include "tst_session_crash.moc"
