#include "core/session/recorder.hpp"

#include "core/config/config_secrets.hpp"
#include "core/session/sample_codec.hpp"
#include "core/session/session_schema.hpp"
#include "core/session/sqlite_db.hpp"
#include "core/text/number_text.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <sqlite3.h>

namespace ns {

const char* toString(RecorderState s)
{
    switch (s) {
    case RecorderState::Idle: return "idle";
    case RecorderState::Recording: return "recording";
    case RecorderState::Stopped: return "stopped";
    case RecorderState::Fault: return "fault";
    }
    return "unknown";
}

namespace {

double threadCpuSeconds()
{
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::string fixed3(double v)
{
    return formatFixed(v, 3);
}

/// What one pass of the recorder thread did.
struct PassTally {
    bool any = false;        // the sources gave something
    bool mustCommit = false; // something was written in the open transaction
    std::uint64_t newEvents = 0;
    std::uint64_t completedBlocks = 0;
};

/// The refusals while the file is created: thrown inside this file only, turned into the Error
/// that Recorder::start returns at its one catch (the creation steps stay linear).
struct CreateRefusal {
    Error error;
};

/// What the reader cannot read is not written: text metadata must be UTF-8 (the reader's JSON
/// output refuses anything else).
void refuseInvalidUtf8(const RecorderOptions& o)
{
    for (const auto& [what, text] : {std::pair<const char*, const std::string&>{"operator notes", o.operatorNotes},
                                     {"rig name", o.rigName},
                                     {"software version", o.softwareVersion}}) {
        if (const std::size_t at = invalidUtf8At(text); at != std::string::npos)
            throw CreateRefusal{{o.path, std::string("not valid UTF-8 in the ") + what + " (byte " +
                                             std::to_string(at) + ": " + quoteToken(text.substr(at, 1)) +
                                             "); nothing was written"}};
    }
}

/// An existing file of that name (and its WAL) removed, when overwriting is allowed.
void removeExisting(const std::string& path, bool overwrite)
{
    namespace fs = std::filesystem;
    std::error_code ec;
    if (!fs::exists(path, ec)) return;
    if (!overwrite) throw CreateRefusal{{path, "a file of that name exists (refusing to overwrite)"}};
    fs::remove(path, ec);
    fs::remove(path + "-wal", ec);
    fs::remove(path + "-shm", ec);
}

} // namespace

struct Recorder::Impl {
    sql::Db db;
    sql::Stmt insertBlock, updateBlock, insertEvent, upsertMeta;
    std::vector<ControlSample> block;   // the block being filled (already partly in the file if blockRow)
    std::int64_t blockRow = 0;          // rowid of the current block's row, 0 = not written yet
    std::size_t blockCommitted = 0;     // samples of `block` already committed
    std::uint64_t committedSamples = 0; // in completed blocks
    std::chrono::steady_clock::time_point oldestPending{};
    bool hasPending = false;
    double lastWrittenTime = 0;    // newest sample written in the open transaction
    std::uint64_t uncommitted = 0; // samples popped and not yet committed
    bool inTransaction = false;
    std::vector<std::uint8_t> blob;
    std::vector<ControlSample> popBuffer;
    std::vector<SessionEvent> eventBuffer;
    std::vector<SessionEvent> localEvents;
    std::vector<std::pair<std::string, std::string>> localMeta;
    int failedCode = SQLITE_OK;
    std::string failedWhat;
    bool faulted = false; // a write failed: the thread only drains the sources from then on

    bool check(int rc, const char* what, int expect = SQLITE_OK)
    {
        if (rc == expect || (expect == SQLITE_DONE && rc == SQLITE_OK)) return true;
        failedCode = rc;
        failedWhat = what;
        return false;
    }

    bool begin()
    {
        if (inTransaction) return true;
        if (!check(db.exec("BEGIN"), "starting a transaction")) return false;
        inTransaction = true;
        return true;
    }

    bool commit()
    {
        if (!inTransaction) return true;
        const int rc = db.exec("COMMIT");
        if (rc != SQLITE_OK) {
            db.exec("ROLLBACK");
            inTransaction = false;
            return check(rc, "committing");
        }
        inTransaction = false;
        return true;
    }

    bool putMeta(const std::string& key, const std::string& value)
    {
        upsertMeta.reset();
        upsertMeta.bind(1, key);
        upsertMeta.bind(2, value);
        return check(upsertMeta.step(), "writing session metadata", SQLITE_DONE);
    }

    // Writes the current block (complete or partial) as its row: inserted the first time, replaced after.
    bool writeBlock(int zlibLevel)
    {
        if (block.empty()) return true;
        encodeSampleBlock(block, blob, zlibLevel);
        sql::Stmt& st = blockRow == 0 ? insertBlock : updateBlock;
        st.reset();
        st.bind(1, storedTime(block.front().time));
        st.bind(2, storedTime(block.back().time));
        st.bind(3, static_cast<std::int64_t>(block.size()));
        st.bind(4, static_cast<std::int64_t>(kSampleCodecVersion));
        st.bindBlob(5, blob);
        if (blockRow != 0) st.bind(6, blockRow);
        if (!check(st.step(), "writing a sample block", SQLITE_DONE)) return false;
        if (blockRow == 0) blockRow = sqlite3_last_insert_rowid(db.handle());
        lastWrittenTime = storedTime(block.back().time);
        return true;
    }

    bool writeEvent(const SessionEvent& e)
    {
        insertEvent.reset();
        insertEvent.bind(1, e.time);
        insertEvent.bind(2, static_cast<std::int64_t>(e.kind));
        insertEvent.bind(3, std::string_view(toString(e.kind)));
        insertEvent.bind(4, static_cast<std::int64_t>(e.from));
        insertEvent.bind(5, static_cast<std::int64_t>(e.to));
        insertEvent.bind(6, e.value[0]);
        insertEvent.bind(7, e.value[1]);
        const std::size_t len = strnlen(e.reason, sizeof(e.reason));
        insertEvent.bind(8, std::string_view(e.reason, len));
        return check(insertEvent.step(), "writing an event", SQLITE_DONE);
    }

    [[noreturn]] void failCreate(const std::string& path, const std::string& what)
    {
        Error error{path, "cannot create the session file (" + what + ": " + db.errorMessage() + ")"};
        db.close();
        throw CreateRefusal{std::move(error)};
    }

    // Opens a new file in WAL mode and, in the transaction it leaves open, creates the schema and
    // prepares the statements.
    void create(const std::string& path, std::int64_t maxPageCount)
    {
        if (db.open(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX) != SQLITE_OK)
            failCreate(path, "open");
        {
            sql::Stmt st;
            if (st.prepare(db, "PRAGMA journal_mode=WAL") != SQLITE_OK || st.step() != SQLITE_ROW ||
                st.columnText(0) != "wal") {
                failCreate(path, "WAL journal mode");
            }
        }
        // NORMAL in WAL mode: a commit is durable against a killed process (not against power loss)
        // without an fsync per commit.
        if (db.exec("PRAGMA synchronous=NORMAL") != SQLITE_OK) failCreate(path, "synchronous");
        if (db.exec("PRAGMA application_id=" + std::to_string(kSessionApplicationId)) != SQLITE_OK)
            failCreate(path, "header");
        if (maxPageCount > 0 && db.exec("PRAGMA max_page_count=" + std::to_string(maxPageCount)) != SQLITE_OK) {
            failCreate(path, "max_page_count");
        }
        if (db.exec("BEGIN") != SQLITE_OK) failCreate(path, "transaction");
        if (db.exec(sessionSchemaSql()) != SQLITE_OK) failCreate(path, "schema");
        if (db.exec("PRAGMA user_version=" + std::to_string(kSessionSchemaVersion)) != SQLITE_OK)
            failCreate(path, "header");
        if (upsertMeta.prepare(db, "INSERT INTO meta(key, value) VALUES(?1, ?2) ON CONFLICT(key) DO UPDATE SET "
                                   "value=excluded.value") != SQLITE_OK ||
            insertBlock.prepare(db, "INSERT INTO sample_blocks(t_start, t_end, sample_count, codec, data) "
                                    "VALUES(?1, ?2, ?3, ?4, ?5)") != SQLITE_OK ||
            updateBlock.prepare(db, "UPDATE sample_blocks SET t_start=?1, t_end=?2, sample_count=?3, codec=?4, "
                                    "data=?5 WHERE id=?6") != SQLITE_OK ||
            insertEvent.prepare(db, "INSERT INTO events(time_s, kind, kind_name, from_value, to_value, value0, "
                                    "value1, reason) VALUES(?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)") != SQLITE_OK) {
            failCreate(path, "statements");
        }
    }

    // The metadata known at the start (the plan too, when there is one).
    void writeStartMeta(const RecorderOptions& o)
    {
        const std::vector<std::pair<std::string, std::string>> meta = {
            {"schema_version", std::to_string(kSessionSchemaVersion)},
            {"application", "NeedleSteer session"},
            {"software_version", o.softwareVersion},
            {"rig_name", o.rigName},
            {"start_time_utc", utcNowIso()},
            {"start_time_unix_s", metaNumber(unixNow())},
            {"operator_notes", o.operatorNotes},
            {"nominal_rate_hz", metaNumber(o.nominalRateHz)},
            {"block_samples", std::to_string(o.blockSamples)},
            {"sample_codec", std::to_string(kSampleCodecVersion)},
            {"end_state", "recording"},
        };
        for (const auto& [k, v] : meta)
            if (!putMeta(k, v)) failCreate(o.path, "metadata");
        if (o.plan.valid) {
            if (!putMeta("plan_entry_m", metaVector(o.plan.entry)) ||
                !putMeta("plan_target_m", metaVector(o.plan.target)) ||
                !putMeta("plan_target_radius_m", metaNumber(o.plan.targetRadius))) {
                failCreate(o.path, "metadata");
            }
        }
    }

    // The configuration as it may be recorded: without the engineer PIN's hash and salt.
    void writeConfig(const std::string& path, const std::string& configJson)
    {
        std::string config;
        if (!configJson.empty()) {
            Result<std::string> redacted = redactedConfigText(configJson, "configuration");
            if (!redacted) {
                db.close();
                throw CreateRefusal{{path, "cannot create the session file (" + redacted.error().message() + ")"}};
            }
            config = std::move(*redacted);
        }
        sql::Stmt st;
        if (st.prepare(db, "INSERT INTO config(name, json) VALUES('rig', ?1)") != SQLITE_OK ||
            st.bind(1, std::string_view(config)) != SQLITE_OK || st.step() != SQLITE_DONE) {
            failCreate(path, "configuration");
        }
    }

    // The events and metadata queued by addEvent()/set*() (swapped into localEvents, localMeta).
    bool writeQueued(PassTally& t)
    {
        bool ok = true;
        if (t.mustCommit) ok = begin();
        for (const auto& e : localEvents)
            ok = ok && writeEvent(e);
        for (const auto& [k, v] : localMeta)
            ok = ok && putMeta(k, v);
        t.newEvents = localEvents.size();
        localEvents.clear();
        localMeta.clear();
        return ok;
    }

    bool writeSourceEvents(EventSource& events, PassTally& t)
    {
        bool ok = true;
        std::size_t n = 0;
        while (ok && (n = events.pop(eventBuffer)) > 0) {
            t.any = true;
            ok = begin();
            for (std::size_t i = 0; ok && i < n; ++i)
                ok = writeEvent(eventBuffer[i]);
            t.newEvents += n;
            t.mustCommit = true;
        }
        return ok;
    }

    // Samples into the block; each block that fills is written as its row. Bounded per pass so
    // that events and commits keep their pace while catching up.
    bool appendSamples(SampleSource& samples, std::size_t blockSamples, int zlibLevel, PassTally& t)
    {
        bool ok = true;
        for (int round = 0; ok && round < 8; ++round) {
            const std::size_t n = samples.pop(popBuffer);
            if (n == 0) break;
            t.any = true;
            uncommitted += n;
            if (!hasPending) {
                hasPending = true;
                oldestPending = std::chrono::steady_clock::now();
            }
            for (std::size_t i = 0; ok && i < n; ++i) {
                block.push_back(popBuffer[i]);
                if (block.size() == blockSamples) {
                    ok = begin() && writeBlock(zlibLevel);
                    ++t.completedBlocks;
                    dropBlock();
                    t.mustCommit = true;
                }
            }
        }
        return ok;
    }

    // The partly filled block when it is due (or goes with a commit anyway), then the commit.
    bool commitPass(bool final, std::chrono::milliseconds commitInterval, int zlibLevel, PassTally& t)
    {
        bool ok = true;
        const bool partialDue =
            block.size() > blockCommitted &&
            (final || (hasPending && std::chrono::steady_clock::now() - oldestPending >= commitInterval));
        if (partialDue || (t.mustCommit && block.size() > blockCommitted)) {
            // A partial row is rewritten when the block fills: compress it quickly.
            ok = begin() && writeBlock(std::min(zlibLevel, 1));
            t.mustCommit = true;
        }
        if (ok && t.mustCommit) ok = commit();
        return ok;
    }

    // Forgets the block being filled (written, or lost with a failed transaction).
    void dropBlock()
    {
        block.clear();
        blockRow = 0;
        blockCommitted = 0;
    }

    void close()
    {
        insertBlock = sql::Stmt();
        updateBlock = sql::Stmt();
        insertEvent = sql::Stmt();
        upsertMeta = sql::Stmt();
        db.close();
    }
};

Recorder::Recorder(RecorderOptions options, SampleSource& samples, EventSource* events)
    : options_(std::move(options)), samples_(samples), events_(events), impl_(std::make_unique<Impl>())
{
    options_.blockSamples = std::clamp<std::size_t>(options_.blockSamples, 1, 65535);
}

Recorder::~Recorder()
{
    stop();
}

Status Recorder::start()
{
    if (thread_.joinable() || state() != RecorderState::Idle) return Error{"", "recorder already started"};
    const std::string& path = options_.path;
    Impl& m = *impl_;
    try {
        refuseInvalidUtf8(options_);
        removeExisting(path, options_.overwrite);
        m.create(path, options_.maxPageCount);
        m.writeStartMeta(options_);
        m.writeConfig(path, options_.configJson);
        if (m.db.exec("COMMIT") != SQLITE_OK) m.failCreate(path, "commit");
    } catch (const CreateRefusal& r) {
        return r.error;
    }
    m.block.reserve(options_.blockSamples);
    m.popBuffer.resize(std::max<std::size_t>(512, options_.blockSamples));
    m.eventBuffer.resize(64);
    {
        std::lock_guard lock(mutex_);
        message_ = "recording to " + path;
    }
    state_.store(RecorderState::Recording, std::memory_order_release);
    stopRequested_.store(false);
    thread_ = std::thread([this] { run(); });
    return {};
}

void Recorder::stop()
{
    if (!thread_.joinable()) return;
    {
        std::lock_guard lock(mutex_);
        stopRequested_.store(true, std::memory_order_release);
    }
    wake_.notify_all();
    thread_.join();
}

RecorderStatus Recorder::status() const
{
    RecorderStatus s;
    s.state = state();
    {
        std::lock_guard lock(mutex_);
        s.message = message_;
    }
    s.samplesWritten = samplesWritten_.load();
    s.samplesDiscarded = samplesDiscarded_.load();
    s.eventsWritten = eventsWritten_.load();
    s.blocksWritten = blocksWritten_.load();
    s.commits = commits_.load();
    s.sourceOverflows = samples_.overflowCount() + (events_ != nullptr ? events_->overflowCount() : 0);
    s.lastSampleTime = lastSampleTime_.load();
    s.cpuTime = cpuTime_.load();
    return s;
}

void Recorder::addEvent(const SessionEvent& event)
{
    {
        std::lock_guard lock(mutex_);
        queuedEvents_.push_back(event);
    }
    wake_.notify_all();
}

void Recorder::setOperatorNotes(std::string notes)
{
    std::lock_guard lock(mutex_);
    queuedMeta_.emplace_back("operator_notes", std::move(notes));
}

void Recorder::setPlan(const SessionPlan& plan)
{
    if (!plan.valid) return;
    std::lock_guard lock(mutex_);
    queuedMeta_.emplace_back("plan_entry_m", metaVector(plan.entry));
    queuedMeta_.emplace_back("plan_target_m", metaVector(plan.target));
    queuedMeta_.emplace_back("plan_target_radius_m", metaNumber(plan.targetRadius));
}

void Recorder::setResult(const SessionResult& result)
{
    if (!result.valid) return;
    std::lock_guard lock(mutex_);
    queuedMeta_.emplace_back("result_target_reached", result.targetReached ? "true" : "false");
    queuedMeta_.emplace_back("result_tip_to_target_m", metaNumber(result.tipToTargetDistance));
    queuedMeta_.emplace_back("result_final_depth_m", metaNumber(result.finalDepth));
}

void Recorder::enterFault()
{
    Impl& m = *impl_;
    m.faulted = true;
    if (m.inTransaction) {
        m.db.exec("ROLLBACK");
        m.inTransaction = false;
    }
    const std::string msg = "recording stopped at t=" + fixed3(lastSampleTime_.load()) +
                            " s: " + sql::describe(m.failedCode) + " while " + m.failedWhat + " (" + options_.path +
                            "); " + std::to_string(samplesWritten_.load()) +
                            " samples are in the file, newer ones are discarded; control is not affected";
    {
        std::lock_guard lock(mutex_);
        message_ = msg;
    }
    state_.store(RecorderState::Fault, std::memory_order_release);
}

bool Recorder::discardPass()
{
    Impl& m = *impl_;
    bool any = false;
    std::size_t n = 0;
    while ((n = samples_.pop(m.popBuffer)) > 0) {
        samplesDiscarded_.fetch_add(n, std::memory_order_relaxed);
        any = true;
    }
    if (events_ != nullptr)
        while (events_->pop(m.eventBuffer) > 0)
            any = true;
    m.localEvents.clear();
    m.localMeta.clear();
    return any;
}

void Recorder::countCommit(std::uint64_t completedBlocks, std::uint64_t newEvents)
{
    Impl& m = *impl_;
    m.blockCommitted = m.block.size();
    samplesWritten_.fetch_add(m.uncommitted, std::memory_order_release);
    m.uncommitted = 0;
    blocksWritten_.fetch_add(completedBlocks, std::memory_order_relaxed);
    eventsWritten_.fetch_add(newEvents, std::memory_order_relaxed);
    commits_.fetch_add(1, std::memory_order_relaxed);
    m.hasPending = false;
    lastSampleTime_.store(m.lastWrittenTime, std::memory_order_relaxed);
}

bool Recorder::pass(bool final)
{
    Impl& m = *impl_;
    {
        std::lock_guard lock(mutex_);
        m.localEvents.swap(queuedEvents_);
        m.localMeta.swap(queuedMeta_);
    }
    if (m.faulted) return discardPass();
    PassTally t;
    t.mustCommit = !m.localEvents.empty() || !m.localMeta.empty();
    bool ok = m.writeQueued(t);
    // Samples before events: the loop pushes a cycle's events before the next cycle's sample, so
    // every event of the cycles before the last sample popped is in the event ring by now and
    // goes into the same commit (events first, a SIGKILL could leave samples newer than an event
    // still in the ring: seen once in CI's ThreadSanitizer run of session_crash).
    ok = ok && m.appendSamples(samples_, options_.blockSamples, options_.zlibLevel, t);
    if (ok && events_ != nullptr) ok = m.writeSourceEvents(*events_, t);
    ok = ok && m.commitPass(final, options_.commitInterval, options_.zlibLevel, t);
    if (!ok) {
        // What was in the failed transaction is lost: count it with the discarded ones.
        samplesDiscarded_.fetch_add(m.uncommitted, std::memory_order_relaxed);
        m.uncommitted = 0;
        m.dropBlock();
        enterFault();
        return t.any;
    }
    if (t.mustCommit) countCommit(t.completedBlocks, t.newEvents);
    return t.any;
}

void Recorder::closeSession()
{
    Impl& m = *impl_;
    const RecorderStatus s = status();
    const bool ok = m.begin() && m.putMeta("end_state", "closed") && m.putMeta("end_time_utc", utcNowIso()) &&
                    m.putMeta("sample_count", std::to_string(samplesWritten_.load())) &&
                    m.putMeta("event_count", std::to_string(eventsWritten_.load())) &&
                    m.putMeta("source_overflows", std::to_string(s.sourceOverflows)) && m.commit();
    if (!ok) {
        enterFault();
        return;
    }
    {
        std::lock_guard lock(mutex_);
        message_ = "recording closed: " + std::to_string(samplesWritten_.load()) + " samples, " +
                   std::to_string(eventsWritten_.load()) + " events in " + options_.path;
    }
    state_.store(RecorderState::Stopped, std::memory_order_release);
}

void Recorder::run()
{
    while (!stopRequested_.load(std::memory_order_acquire)) {
        const bool any = pass(false);
        cpuTime_.store(threadCpuSeconds(), std::memory_order_relaxed);
        if (!any) {
            std::unique_lock lock(mutex_);
            wake_.wait_for(lock, options_.pollInterval,
                           [this] { return stopRequested_.load(std::memory_order_acquire) || !queuedEvents_.empty(); });
        }
    }
    // Final drain: the producer has stopped; take everything that is left.
    while (pass(true)) {
    }
    pass(true);
    if (!impl_->faulted) closeSession();
    cpuTime_.store(threadCpuSeconds(), std::memory_order_relaxed);
    impl_->close();
}

} // namespace ns
