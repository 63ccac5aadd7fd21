// Session files under hostile input (issues 14 and 16): numbers in a decimal-comma locale, no
// engineer secrets in a record, crafted files (deep configuration, infinite block times, a
// sample_blocks table without its integer key), text that the reader could not read back, a
// block whose inflate error had no reason, and a reader opening the file while it is created.
#include "core/config/config_secrets.hpp"
#include "core/session/recorder.hpp"
#include "core/session/sample_codec.hpp"
#include "core/session/session_reader.hpp"
#include "core/session/sqlite_db.hpp"
#include "core/session/synthetic_session.hpp"
#include "core/text/number_text.hpp"
#include "support/verify_ok.hpp"

#include <QElapsedTimer>
#include <QTemporaryDir>
#include <QtTest>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <clocale>
#include <filesystem>
#include <fstream>
#include <sqlite3.h>
#include <sstream>
#include <thread>

using namespace ns;

namespace {

std::string slurp(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

/// A JSON object with `depth` nested levels under the key "x".
std::string deepJson(int depth)
{
    std::string s = "{\"rig_name\": \"deep\", \"x\": ";
    s.append(static_cast<std::size_t>(depth), '[');
    s.append(static_cast<std::size_t>(depth), ']');
    return s + "}";
}

constexpr const char* kPinHash = "e4335b91d76b98424e77b377e26dd4f05bbc9f7c525ff07c0dbe5f7bed0ceaf3";
constexpr const char* kSalt = "3a9f1c7e52b04d86a1e2c3f4b5968778";

std::string configWithSecrets()
{
    return std::string(R"({"rig_name": "test rig", "engineer": {"pin_pbkdf2_sha256": ")") + kPinHash +
           R"(", "salt_hex": ")" + kSalt + R"(", "iterations": 50000}, "slave": {"tilt_limit_deg": 25}})";
}

/// Sets LC_NUMERIC for the test's scope (what Qt does in the console from the environment).
class NumericLocale {
public:
    explicit NumericLocale(const char* name) : old_(std::setlocale(LC_NUMERIC, nullptr))
    {
        ok_ = std::setlocale(LC_NUMERIC, name) != nullptr;
    }
    ~NumericLocale() { std::setlocale(LC_NUMERIC, old_.c_str()); }
    bool ok() const { return ok_; }

private:
    std::string old_;
    bool ok_ = false;
};

/// Hands on the procedure's samples at the loop's pace in wall-clock time (rateHz), so the
/// recorder writes partial blocks and replaces their rows as a live recording does.
class PacedSource : public SampleSource {
public:
    PacedSource(SyntheticSource& inner, double rateHz) : inner_(inner), rateHz_(rateHz) {}
    std::size_t pop(std::span<ControlSample> out) override
    {
        const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
        const auto due = static_cast<std::uint64_t>(elapsed * rateHz_);
        const std::size_t n = due > handed_ ? std::min<std::size_t>(out.size(), due - handed_) : 0;
        const std::size_t got = n > 0 ? inner_.pop(out.first(n)) : 0;
        handed_ += got;
        return got;
    }

private:
    SyntheticSource& inner_;
    double rateHz_;
    std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
    std::uint64_t handed_ = 0;
};

} // namespace

class TestSessionHostile : public QObject {
    Q_OBJECT
private:
    QTemporaryDir dir_;
    std::string file(const char* name) const { return dir_.filePath(name).toStdString(); }

    static RecorderStatus record(const std::string& path, double seconds, const std::string& config,
                                 const std::string& notes = "notes")
    {
        SyntheticProcedure proc(SyntheticOptions{seconds, 1000, 7});
        SyntheticSource source(proc, 250);
        RecorderOptions o;
        o.path = path;
        o.rigName = "test rig";
        o.configJson = config;
        o.operatorNotes = notes;
        o.nominalRateHz = 1000;
        o.plan = proc.plan();
        Recorder rec(o, source, &source);
        test::require(rec.start());
        while (rec.samplesWritten() < proc.totalSamples() && rec.state() == RecorderState::Recording)
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
        rec.setResult(proc.result());
        rec.stop();
        return rec.status();
    }
    static void sqlExec(const std::string& path, const std::string& sql)
    {
        sql::Db db;
        QCOMPARE(db.open(path, SQLITE_OPEN_READWRITE), SQLITE_OK);
        QVERIFY2(db.exec(sql) == SQLITE_OK, db.errorMessage().c_str());
    }

private slots:
    void planAndResultSurviveADecimalCommaLocale()
    {
        // Issue 14.10: a file written in the C locale, read by the console under de_DE (Qt sets
        // LC_NUMERIC from the environment): strtod stopped at the '.', the plan and result vanished.
        const std::string path = file("locale.nss");
        QCOMPARE(record(path, 2, "{}").state, RecorderState::Stopped);
        const SessionInfo c = test::valueOf(SessionReader::open(path)).info();
        QVERIFY(c.plan.valid && c.result.valid);
        {
            NumericLocale de("de_DE.UTF-8");
            QVERIFY2(de.ok(), "de_DE.UTF-8 is not installed (scripts/install-deps.sh --test generates it)");
            char probe[16];
            std::snprintf(probe, sizeof probe, "%.1f", 0.5);
            QCOMPARE(std::string(probe), std::string("0,5")); // the locale is really in force
            const SessionInfo d = test::valueOf(SessionReader::open(path)).info();
            QVERIFY(d.plan.valid);
            QVERIFY(d.result.valid);
            QCOMPARE(d.plan.target, c.plan.target);
            QCOMPARE(d.plan.targetRadius, c.plan.targetRadius);
            QCOMPARE(d.result.tipToTargetDistance, c.result.tipToTargetDistance);
            QCOMPARE(d.nominalRateHz, 1000.0);
            // ...and a file written under de_DE reads back in the C locale.
            QCOMPARE(record(file("locale-de.nss"), 1, "{}").state, RecorderState::Stopped);
        }
        const SessionInfo back = test::valueOf(SessionReader::open(file("locale-de.nss"))).info();
        QVERIFY(back.plan.valid && back.result.valid);
        QVERIFY(back.plan.targetRadius > 0);
        QCOMPARE(parseDecimal("2,5", -10, 10).has_value(), false);
        QCOMPARE(formatDecimal(0.001), std::string("0.001"));
    }

    void engineerSecretsStayOutOfTheRecord()
    {
        // Issue 14.11: the PIN's PBKDF2 hash and salt were stored with the configuration (and
        // from there went into the export and the PDF).
        const std::string path = file("secrets.nss");
        QCOMPARE(record(path, 1, configWithSecrets()).state, RecorderState::Stopped);
        const std::string bytes = slurp(path) + slurp(path + "-wal");
        QVERIFY(bytes.find(kPinHash) == std::string::npos);
        QVERIFY(bytes.find(kSalt) == std::string::npos);
        SessionReader r = test::valueOf(SessionReader::open(path));
        QVERIFY(r.configJson().find("tilt_limit_deg") != std::string::npos); // the rest is kept
        QVERIFY(r.configJson().find("engineer") == std::string::npos);
        // A file of an older recorder that stored them: the reader does not hand them on.
        sqlExec(path, "UPDATE config SET json='" + configWithSecrets() + "' WHERE name='rig'");
        SessionReader old = test::valueOf(SessionReader::open(path));
        QVERIFY(old.configJson().find(kPinHash) == std::string::npos);
        QVERIFY(old.configJson().find(kSalt) == std::string::npos);
        QVERIFY(old.configJson().find("tilt_limit_deg") != std::string::npos);
    }

    void deeplyNestedConfigurationFailsCleanly()
    {
        // Issue 16: a stored configuration nested 100,000 deep overflowed the stack in `report`
        // (printing it recursed once per level).
        const std::string deep = deepJson(100000);
        RecorderOptions o;
        o.path = file("deep-rec.nss");
        o.configJson = deep;
        SyntheticProcedure proc;
        SyntheticSource source(proc);
        Recorder rec(o, source, &source);
        const std::string msg = test::errorText(rec.start());
        // (The words may come from the JSON reader's own depth limit, issue 14.1: "deep" either way.)
        QVERIFY2(msg.find("deep") != std::string::npos && msg.find("cannot create") != std::string::npos, msg.c_str());

        const std::string path = file("deep.nss");
        QCOMPARE(record(path, 1, "{}").state, RecorderState::Stopped);
        sqlExec(path, "UPDATE config SET json='" + deep + "' WHERE name='rig'");
        SessionReader r = test::valueOf(SessionReader::open(path));
        QVERIFY(r.configJson().empty());
        QVERIFY2(r.configProblem().find("deep") != std::string::npos, r.configProblem().c_str());
        QCOMPARE(r.info().sampleCount, std::uint64_t(1000)); // the recording itself stays readable
    }

    void blockTimesThatAreNotFiniteAreDamage()
    {
        // Issue 14.4: a first block starting at -inf overflowed duration() (and the report's
        // minutes) downstream.
        for (const char* value : {"-9e999", "9e999", "1e300"}) {
            const std::string path = file("inf.nss");
            std::filesystem::remove(path);
            QCOMPARE(record(path, 1, "{}").state, RecorderState::Stopped);
            sqlExec(path, std::string("UPDATE sample_blocks SET t_start=") + value +
                              " WHERE id=(SELECT min(id) FROM sample_blocks)");
            const std::string msg = test::errorText(SessionReader::open(path));
            QVERIFY2(msg.find("has the time range") != std::string::npos, msg.c_str());
            QVERIFY2(msg.find("not finite, or beyond 1e+07 s") != std::string::npos, msg.c_str());
        }
    }

    void sampleBlocksWithoutIntegerKeyAreRefusedQuickly()
    {
        // Issue 16: 100k blocks in a table whose id is not the rowid: `session info` read each
        // block with a full scan (over 60 s).
        const std::string path = file("nokey.nss");
        QCOMPARE(record(path, 1, "{}").state, RecorderState::Stopped);
        sqlExec(path, "CREATE TABLE b2(id INTEGER, t_start REAL NOT NULL, t_end REAL NOT NULL, sample_count INTEGER "
                      "NOT NULL, codec INTEGER NOT NULL, data BLOB NOT NULL);"
                      "WITH RECURSIVE n(i) AS (SELECT 1 UNION ALL SELECT i + 1 FROM n WHERE i < 100000) "
                      "INSERT INTO b2 SELECT i, 0, 0.1, 100, 1, x'00' FROM n;"
                      "DROP TABLE sample_blocks; ALTER TABLE b2 RENAME TO sample_blocks");
        QElapsedTimer t;
        t.start();
        const std::string msg = test::errorText(SessionReader::open(path));
        QVERIFY2(msg.find("sample_blocks has no 'id INTEGER PRIMARY KEY'") != std::string::npos, msg.c_str());
        QVERIFY2(t.elapsed() < 5000, std::to_string(t.elapsed()).c_str());
    }

    void textTheReaderCannotReadIsNotWritten()
    {
        // Issue 16: `session synth --notes` with a non-UTF-8 byte wrote a file `session info`
        // then refused.
        RecorderOptions o;
        o.path = file("latin1.nss");
        o.operatorNotes = "Patientin M\xfcller";
        SyntheticProcedure proc;
        SyntheticSource source(proc);
        Recorder rec(o, source, &source);
        const std::string msg = test::errorText(rec.start());
        QVERIFY2(msg.find("not valid UTF-8 in the operator notes (byte 11: '\\xfc')") != std::string::npos,
                 msg.c_str());
        QVERIFY(!std::filesystem::exists(o.path));
        QCOMPARE(invalidUtf8At("M\xc3\xbcller"), std::string_view::npos);
        QCOMPARE(invalidUtf8At("\xed\xa0\x80"), std::size_t(0)); // a surrogate
        QCOMPARE(invalidUtf8At("ab\xc0\xaf"), std::size_t(2));   // overlong
    }

    void everyInflateFailureHasAReason()
    {
        // Issue 16: "does not inflate ()" when the stream ended before the announced size.
        SyntheticProcedure proc;
        std::vector<ControlSample> in;
        for (int i = 0; i < 100; ++i)
            in.push_back(proc.next());
        std::vector<std::uint8_t> blob;
        encodeSampleBlock(in, blob);
        auto longer = blob;
        const std::uint32_t size = longer[4] | (longer[5] << 8) | (longer[6] << 16) | (std::uint32_t(longer[7]) << 24);
        const std::uint32_t claimed = size + 10;
        for (int i = 0; i < 4; ++i)
            longer[4 + i] = static_cast<std::uint8_t>(claimed >> (8 * i));
        std::vector<ControlSample> out;
        std::string error;
        QVERIFY(!decodeSampleBlock(longer, out, error));
        QVERIFY2(error.find("()") == std::string::npos, error.c_str());
        QVERIFY2(error.find("inflates to " + std::to_string(size) + " bytes, the header says " +
                            std::to_string(claimed)) != std::string::npos,
                 error.c_str());
        auto cut = blob;
        cut.resize(blob.size() - 8);
        QVERIFY(!decodeSampleBlock(cut, out, error));
        QVERIFY2(error.find("()") == std::string::npos && error.find("truncated") != std::string::npos, error.c_str());
        auto shorter = blob; // the header announces less than the stream holds
        for (int i = 0; i < 4; ++i)
            shorter[4 + i] = static_cast<std::uint8_t>((size - 10) >> (8 * i));
        QVERIFY(!decodeSampleBlock(shorter, out, error));
        QVERIFY2(error.find("inflates to more than") != std::string::npos, error.c_str());
    }

    void readerWhileTheRecorderCreatesTheFile()
    {
        // Issues 14.9 and 16: a reader opening the file while the recorder created it made the
        // recording fail ("database is locked", no busy timeout), and the reader said "damaged".
        int readerRefusals = 0;
        for (int run = 0; run < 50; ++run) {
            const std::string path = file(("race-" + std::to_string(run) + ".nss").c_str());
            std::atomic<bool> stop{false};
            std::string readerProblem;
            std::thread reader([&] {
                while (!stop.load()) {
                    if (!std::filesystem::exists(path)) continue;
                    if (const std::string m = test::errorText(SessionReader::open(path)); !m.empty()) {
                        ++readerRefusals;
                        if (m.find("damaged") != std::string::npos) readerProblem = m;
                    }
                }
            });
            SyntheticProcedure proc(SyntheticOptions{0.2, 1000, 7});
            SyntheticSource source(proc, 250);
            RecorderOptions o;
            o.path = path;
            o.configJson = configWithSecrets();
            Recorder rec(o, source, &source);
            const std::string msg = test::errorText(rec.start());
            while (msg.empty() && rec.samplesWritten() < proc.totalSamples() && rec.state() == RecorderState::Recording)
                std::this_thread::sleep_for(std::chrono::milliseconds(1));
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
            stop = true;
            reader.join();
            rec.stop();
            QVERIFY2(msg.empty(), (std::to_string(run) + ": " + msg).c_str());
            QVERIFY2(rec.state() == RecorderState::Stopped, rec.status().message.c_str());
            QVERIFY2(readerProblem.empty(), readerProblem.c_str());
        }
        qInfo("reader refused %d times (file being created), never as damaged", readerRefusals);
    }

    void readerReadsEveryBlockWhileTheRecorderWrites()
    {
        // Issue 14.9b: the reader read the block index and later each block; in between the
        // recorder replaced a partial block's row with the full block, and `session info` said
        // "damaged: sample block N holds a different number of samples than its row says". The
        // reader waits longer than the commit interval between the two, so a partial row it
        // indexed has been replaced when it reads the block.
        const std::string path = file("live.nss");
        SyntheticProcedure proc(SyntheticOptions{1.2, 1000, 11});
        SyntheticSource source(proc);
        PacedSource paced(source, 1000);
        RecorderOptions o;
        o.path = path;
        o.configJson = configWithSecrets();
        Recorder rec(o, paced, &source);
        QCOMPARE(test::errorText(rec.start()), std::string());
        int reads = 0;
        int partialBlocksRead = 0;
        std::string problem;
        while (rec.samplesWritten() < proc.totalSamples() && rec.state() == RecorderState::Recording) {
            Result<SessionReader> r = SessionReader::open(path);
            if (!r) {
                const std::string m = r.error().message();
                if (m.find("being created") == std::string::npos) problem = m;
            } else {
                std::this_thread::sleep_for(std::chrono::milliseconds(70));
                std::uint64_t samples = 0;
                const Status read = r->forEachBlock([&](std::span<const ControlSample> b) {
                    samples += b.size();
                    if (b.size() < o.blockSamples) ++partialBlocksRead;
                });
                if (!read) {
                    problem = read.error().message();
                } else {
                    QCOMPARE(samples, r->info().sampleCount);
                    ++reads;
                }
            }
            if (!problem.empty()) break;
        }
        rec.stop();
        QVERIFY2(problem.empty(), problem.c_str());
        QVERIFY2(rec.state() == RecorderState::Stopped, rec.status().message.c_str());
        QVERIFY2(reads >= 5, std::to_string(reads).c_str());
        QVERIFY2(partialBlocksRead >= 1, "no partial block was read: the race was not exercised");
        qInfo("%d reads of the live file, %d partial blocks read, none damaged", reads, partialBlocksRead);
    }
};

QTEST_GUILESS_MAIN(TestSessionHostile)
#include "tst_session_hostile.moc"
