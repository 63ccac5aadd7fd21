#include "core/session/session_reader.hpp"

#include "core/config/config_secrets.hpp"
#include "core/session/sample_codec.hpp"
#include "core/session/session_schema.hpp"
#include "core/session/sqlite_db.hpp"
#include "core/text/number_text.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <sqlite3.h>

namespace ns {

struct SessionReader::Impl {
    sql::Db db;
    sql::Stmt blockData;
};

namespace {

std::string hex32(std::int64_t v)
{
    char buf[16];
    std::snprintf(buf, sizeof(buf), "0x%08X", static_cast<unsigned>(v & 0xffffffff));
    return buf;
}

std::string lockedMessage()
{
    return "the session file stays locked by its writer (waited " + std::to_string(sql::Db::kBusyTimeoutMs) +
           " ms); try again";
}

/// Block times beyond this (about 116 days) or not finite are damage, not a clock glitch.
constexpr double kMaxSessionTime = 1e7;

bool plausibleTime(double t)
{
    return std::isfinite(t) && std::abs(t) <= kMaxSessionTime;
}

/// Blocks are read by id, one query each: without `id INTEGER PRIMARY KEY` (the rowid) every
/// query scans the table and reading a file is quadratic in its blocks. "" when the key is right.
std::string sampleBlocksKeyProblem(sql::Db& db)
{
    sql::Stmt st;
    if (st.prepare(db, "SELECT name, upper(type), pk FROM pragma_table_info('sample_blocks')") != SQLITE_OK) return {};
    int keys = 0;
    bool idIsRowid = false;
    while (st.step() == SQLITE_ROW) {
        if (st.columnInt(2) > 0) ++keys;
        if (st.columnText(0) == "id" && st.columnText(1) == "INTEGER" && st.columnInt(2) == 1) idIsRowid = true;
    }
    if (keys == 1 && idIsRowid) return {};
    return "sample_blocks has no 'id INTEGER PRIMARY KEY' (reading it would scan the table once per block)";
}

/// The refusals of the checks below while the file is opened: thrown inside this file only, turned
/// into the Error that SessionReader::open returns at its one catch (the checks stay linear).
struct OpenRefusal {
    Error error;
};

[[noreturn]] void refuse(const std::string& path, const std::string& why)
{
    throw OpenRefusal{Error{path, why}};
}

/// The file's schema version, once its header says it is a session file this software reads
/// (and not one still being created).
std::int64_t checkedSchemaVersion(sql::Db& db, const std::string& path)
{
    bool ok = false;
    const std::int64_t appId = db.queryInt("PRAGMA application_id", &ok);
    if (!ok) {
        const int code = db.extendedErrorCode();
        if ((code & 0xff) == SQLITE_NOTADB) refuse(path, "not a NeedleSteer session file (not an SQLite database)");
        if ((code & 0xff) == SQLITE_BUSY || (code & 0xff) == SQLITE_LOCKED) refuse(path, lockedMessage());
        refuse(path, "damaged session file: " + sql::describe(code) + ", " + db.errorMessage());
    }
    const std::int64_t version = db.queryInt("PRAGMA user_version", &ok);
    if (!ok) refuse(path, "damaged session file: cannot read the schema version (" + db.errorMessage() + ")");
    if (version == 0 && (appId == kSessionApplicationId || db.queryInt("SELECT count(*) FROM sqlite_schema") == 0)) {
        // The recorder creates the file, sets its application id, then commits the tables and
        // the version in one transaction: between the two, or on a file of 0 bytes, there is
        // nothing to read yet. That is not damage.
        refuse(path, appId == kSessionApplicationId
                         ? "the session file is being created (its tables are not committed yet); try again in a moment"
                         : "an empty SQLite database: a session file being created, or not a session file");
    }
    if (appId != kSessionApplicationId) {
        refuse(path, "not a NeedleSteer session file (SQLite application id " + hex32(appId) + ", expected " +
                         hex32(kSessionApplicationId) + ")");
    }
    if (version > kSessionSchemaVersion) {
        refuse(path, "written with session schema version " + std::to_string(version) +
                         ", newer than this software reads (version " + std::to_string(kSessionSchemaVersion) +
                         "); open it with a newer NeedleSteer");
    }
    if (version < 1) refuse(path, "damaged session file: schema version " + std::to_string(version) + " is not valid");
    return version;
}

std::map<std::string, std::string> readMetaTable(sql::Db& db, const std::string& path)
{
    sql::Stmt st;
    if (st.prepare(db, "SELECT key, value FROM meta") != SQLITE_OK) {
        refuse(path, "damaged session file: no meta table (" + db.errorMessage() + ")");
    }
    std::map<std::string, std::string> meta;
    int rc = 0;
    while ((rc = st.step()) == SQLITE_ROW)
        meta[st.columnText(0)] = st.columnText(1);
    if (rc != SQLITE_DONE) refuse(path, "damaged session file: meta table unreadable (" + db.errorMessage() + ")");
    return meta;
}

/// The session's description from its meta table (info.meta), which must agree with the header's
/// schema version.
void infoFromMeta(SessionInfo& info, std::int64_t version, const std::string& path)
{
    const auto meta = [&](const char* key) {
        auto it = info.meta.find(key);
        return it == info.meta.end() ? std::string() : it->second;
    };
    if (meta("schema_version") != std::to_string(version)) {
        refuse(path, "damaged session file: header says schema version " + std::to_string(version) +
                         " but the meta table says '" + meta("schema_version") + "'");
    }
    info.schemaVersion = static_cast<int>(version);
    info.softwareVersion = meta("software_version");
    info.rigName = meta("rig_name");
    info.startTimeUtc = meta("start_time_utc");
    info.startTimeUnix = parseMetaNumber(meta("start_time_unix_s")).value_or(0);
    info.operatorNotes = meta("operator_notes");
    info.endState = meta("end_state");
    info.nominalRateHz = parseMetaNumber(meta("nominal_rate_hz")).value_or(0);
    if (auto e = parseMetaVector(meta("plan_entry_m")), t = parseMetaVector(meta("plan_target_m")); e && t) {
        info.plan.valid = true;
        info.plan.entry = *e;
        info.plan.target = *t;
        info.plan.targetRadius = parseMetaNumber(meta("plan_target_radius_m")).value_or(0);
    }
    if (const std::string r = meta("result_target_reached"); r == "true" || r == "false") {
        info.result.valid = true;
        info.result.targetReached = r == "true";
        info.result.tipToTargetDistance = parseMetaNumber(meta("result_tip_to_target_m")).value_or(0);
        info.result.finalDepth = parseMetaNumber(meta("result_final_depth_m")).value_or(0);
    }
}

/// The stored rig configuration's text as the file holds it; nullopt when there is none.
std::optional<std::string> storedConfigText(sql::Db& db, const std::string& path)
{
    sql::Stmt st;
    if (st.prepare(db, "SELECT json FROM config WHERE name='rig'") != SQLITE_OK) {
        refuse(path, "damaged session file: no config table (" + db.errorMessage() + ")");
    }
    const int rc = st.step();
    if (rc == SQLITE_ROW) return st.columnText(0);
    if (rc != SQLITE_DONE) refuse(path, "damaged session file: config table unreadable (" + db.errorMessage() + ")");
    return std::nullopt;
}

/// The sample blocks' index in id order, each with a plausible count and time range.
std::vector<SampleBlockIndex> readBlockIndex(sql::Db& db, const std::string& path)
{
    if (const std::string problem = sampleBlocksKeyProblem(db); !problem.empty())
        refuse(path, "damaged session file: " + problem);
    sql::Stmt st;
    if (st.prepare(db, "SELECT id, t_start, t_end, sample_count FROM sample_blocks ORDER BY id") != SQLITE_OK) {
        refuse(path, "damaged session file: no sample_blocks table (" + db.errorMessage() + ")");
    }
    std::vector<SampleBlockIndex> blocks;
    int rc = 0;
    while ((rc = st.step()) == SQLITE_ROW) {
        SampleBlockIndex b;
        b.id = st.columnInt(0);
        b.tStart = st.columnDouble(1);
        b.tEnd = st.columnDouble(2);
        const std::int64_t n = st.columnInt(3);
        // Time ranges are only used for seeking: a clock glitch in the loop must not make the file unreadable.
        if (n < 1 || n > 65535) {
            refuse(path, "damaged session file: sample block " + std::to_string(b.id) + " claims " + std::to_string(n) +
                             " samples");
        }
        if (!plausibleTime(b.tStart) || !plausibleTime(b.tEnd)) {
            refuse(path, "damaged session file: sample block " + std::to_string(b.id) + " has the time range [" +
                             formatDecimal(b.tStart) + ", " + formatDecimal(b.tEnd) + "] s (not finite, or beyond " +
                             formatDecimal(kMaxSessionTime) + " s)");
        }
        b.count = static_cast<std::uint32_t>(n);
        blocks.push_back(b);
    }
    if (rc != SQLITE_DONE) refuse(path, "damaged session file: sample_blocks unreadable (" + db.errorMessage() + ")");
    return blocks;
}

/// The events in time order (ties in the order they were written).
std::vector<SessionEvent> readEvents(sql::Db& db, const std::string& path)
{
    sql::Stmt st;
    if (st.prepare(db, "SELECT time_s, kind, from_value, to_value, value0, value1, reason FROM events "
                       "ORDER BY time_s, id") != SQLITE_OK) {
        refuse(path, "damaged session file: no events table (" + db.errorMessage() + ")");
    }
    std::vector<SessionEvent> events;
    int rc = 0;
    while ((rc = st.step()) == SQLITE_ROW) {
        SessionEvent e;
        e.time = st.columnDouble(0);
        const std::int64_t kind = st.columnInt(1);
        if (kind < 0 || kind > static_cast<std::int64_t>(SessionEventKind::Note)) {
            refuse(path, "damaged session file: event of unknown kind " + std::to_string(kind));
        }
        e.kind = static_cast<SessionEventKind>(kind);
        e.from = static_cast<std::uint8_t>(st.columnInt(2));
        e.to = static_cast<std::uint8_t>(st.columnInt(3));
        e.value = {st.columnDouble(4), st.columnDouble(5)};
        e.setReason(st.columnText(6).c_str());
        events.push_back(e);
    }
    if (rc != SQLITE_DONE) refuse(path, "damaged session file: events unreadable (" + db.errorMessage() + ")");
    return events;
}

} // namespace

void SessionReader::readStoredConfig(const std::string& text)
{
    // What the file holds may come from an older recorder (secrets included) or be crafted (nested
    // too deep to print): the reader hands on the redacted text or, with the reason, nothing.
    if (Result<std::string> redacted = redactedConfigText(text, path_ + " (stored configuration)"); redacted) {
        configJson_ = std::move(*redacted);
    } else {
        configJson_.clear();
        configProblem_ = redacted.error().message();
    }
}

SessionReader::SessionReader(const std::string& path) : path_(path), impl_(std::make_unique<Impl>()) {}

SessionReader::SessionReader(SessionReader&&) noexcept = default;
SessionReader& SessionReader::operator=(SessionReader&&) noexcept = default;

Result<SessionReader> SessionReader::open(const std::string& path)
{
    namespace fs = std::filesystem;
    std::error_code ec;
    if (!fs::exists(path, ec)) return Error{path, "no such session file"};
    if (!fs::is_regular_file(path, ec)) return Error{path, "not a regular file"};
    SessionReader reader(path);
    try {
        reader.load();
    } catch (const OpenRefusal& r) {
        return r.error;
    }
    return reader;
}

void SessionReader::load()
{
    const std::string& path = path_;
    sql::Db& db = impl_->db;
    if (db.open(path, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX) != SQLITE_OK) {
        refuse(path, "cannot open (" + db.errorMessage() + ")");
    }
    // One read transaction for the reader's life: in WAL mode it is a snapshot of the file as it
    // was at the first read, so the block index and every block read later agree even while the
    // recorder replaces a partial block's row (issue 14.9b). It never blocks the writer; the cost
    // is that the WAL cannot restart while a reader is open (it grows by what is recorded meanwhile).
    if (db.exec("BEGIN") != SQLITE_OK) refuse(path, "cannot start a read transaction (" + db.errorMessage() + ")");
    const std::int64_t version = checkedSchemaVersion(db, path);
    info_.meta = readMetaTable(db, path);
    infoFromMeta(info_, version, path);
    if (const std::optional<std::string> config = storedConfigText(db, path)) readStoredConfig(*config);
    blocks_ = readBlockIndex(db, path);
    for (const SampleBlockIndex& b : blocks_)
        info_.sampleCount += b.count;
    info_.blockCount = blocks_.size();
    if (!blocks_.empty()) {
        info_.firstSampleTime = blocks_.front().tStart;
        info_.lastSampleTime = blocks_.back().tEnd;
    }
    events_ = readEvents(db, path);
    info_.eventCount = events_.size();
    if (impl_->blockData.prepare(db, "SELECT codec, sample_count, data FROM sample_blocks WHERE id=?1") != SQLITE_OK) {
        refuse(path, "damaged session file: " + db.errorMessage());
    }
}

SessionReader::~SessionReader() = default;

Status SessionReader::readBlock(std::size_t i, std::vector<ControlSample>& out) const
{
    if (i >= blocks_.size()) return Error{path_, "sample block index " + std::to_string(i) + " out of range"};
    const std::string block = "damaged session file: sample block " + std::to_string(blocks_[i].id);
    sql::Stmt& st = impl_->blockData;
    st.reset();
    st.bind(1, blocks_[i].id);
    const int rc = st.step();
    if (rc != SQLITE_ROW) return Error{path_, block + " unreadable (" + impl_->db.errorMessage() + ")"};
    const std::size_t before = out.size();
    std::string error;
    if (st.columnInt(0) != kSampleCodecVersion || !decodeSampleBlock(st.columnBlob(2), out, error)) {
        if (error.empty()) error = "codec " + std::to_string(st.columnInt(0)) + " is not supported";
        st.reset();
        out.resize(before);
        return Error{path_, block + ": " + error};
    }
    st.reset();
    if (out.size() - before != blocks_[i].count) {
        out.resize(before);
        return Error{path_, block + " holds a different number of samples than its row says"};
    }
    return {};
}

std::size_t SessionReader::blockAt(double t) const
{
    auto it = std::upper_bound(blocks_.begin(), blocks_.end(), t,
                               [](double v, const SampleBlockIndex& b) { return v < b.tStart; });
    return it == blocks_.begin() ? 0 : static_cast<std::size_t>(it - blocks_.begin()) - 1;
}

Result<std::vector<ControlSample>> SessionReader::samples(double t0, double t1) const
{
    std::vector<ControlSample> out;
    if (blocks_.empty() || t1 < t0) return out;
    std::vector<ControlSample> block;
    for (std::size_t i = blockAt(t0); i < blocks_.size() && blocks_[i].tStart <= t1; ++i) {
        if (blocks_[i].tEnd < t0) continue;
        block.clear();
        if (Status read = readBlock(i, block); !read) return read.error();
        for (const ControlSample& s : block)
            if (s.time >= t0 && s.time <= t1) out.push_back(s);
    }
    return out;
}

Status SessionReader::forEachBlock(const std::function<void(std::span<const ControlSample>)>& fn) const
{
    std::vector<ControlSample> block;
    for (std::size_t i = 0; i < blocks_.size(); ++i) {
        block.clear();
        if (Status read = readBlock(i, block); !read) return read;
        fn(block);
    }
    return {};
}

std::string SessionReader::verify() const
{
    std::string problems;
    sql::Stmt st;
    if (st.prepare(impl_->db, "PRAGMA quick_check") != SQLITE_OK)
        return "quick_check failed: " + impl_->db.errorMessage();
    int rc = 0;
    while ((rc = st.step()) == SQLITE_ROW) {
        const std::string line = st.columnText(0);
        if (line != "ok") problems += line + "\n";
    }
    if (rc != SQLITE_DONE) problems += "quick_check: " + impl_->db.errorMessage() + "\n";
    std::vector<ControlSample> block;
    for (std::size_t i = 0; i < blocks_.size(); ++i) {
        block.clear();
        if (Status read = readBlock(i, block); !read) problems += read.error().message() + "\n";
    }
    return problems;
}

} // namespace ns
