#include "core/session/sqlite_db.hpp"

#include <sqlite3.h>

namespace ns::sql {

Db::~Db()
{
    close();
}

int Db::open(const std::string& path, int flags)
{
    close();
    const int rc = sqlite3_open_v2(path.c_str(), &db_, flags, nullptr);
    if (rc != SQLITE_OK && db_ == nullptr) return rc;
    if (db_ != nullptr) {
        sqlite3_extended_result_codes(db_, 1);
        // Another connection (a reader opening the file while the recorder creates it, the
        // recorder committing while a reader starts) holds a lock for milliseconds: wait and
        // retry instead of failing with "database is locked".
        sqlite3_busy_timeout(db_, kBusyTimeoutMs);
    }
    return rc;
}

void Db::close()
{
    if (db_ != nullptr) {
        sqlite3_close_v2(db_);
        db_ = nullptr;
    }
}

int Db::exec(const std::string& sql)
{
    return sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, nullptr);
}

std::int64_t Db::queryInt(const std::string& sql, bool* ok)
{
    Stmt st;
    std::int64_t v = 0;
    bool good = st.prepare(*this, sql) == SQLITE_OK && st.step() == SQLITE_ROW;
    if (good) v = st.columnInt(0);
    if (ok != nullptr) *ok = good;
    return v;
}

std::string Db::errorMessage() const
{
    return db_ != nullptr ? sqlite3_errmsg(db_) : "no database connection";
}

int Db::extendedErrorCode() const
{
    return db_ != nullptr ? sqlite3_extended_errcode(db_) : SQLITE_MISUSE;
}

Stmt::~Stmt()
{
    if (st_ != nullptr) sqlite3_finalize(st_);
}

Stmt& Stmt::operator=(Stmt&& o) noexcept
{
    if (this != &o) {
        if (st_ != nullptr) sqlite3_finalize(st_);
        st_ = o.st_;
        o.st_ = nullptr;
    }
    return *this;
}

int Stmt::prepare(Db& db, std::string_view sql)
{
    if (st_ != nullptr) {
        sqlite3_finalize(st_);
        st_ = nullptr;
    }
    return sqlite3_prepare_v2(db.handle(), sql.data(), static_cast<int>(sql.size()), &st_, nullptr);
}

int Stmt::reset()
{
    sqlite3_clear_bindings(st_);
    return sqlite3_reset(st_);
}

int Stmt::bind(int index, std::int64_t v)
{
    return sqlite3_bind_int64(st_, index, v);
}
int Stmt::bind(int index, double v)
{
    return sqlite3_bind_double(st_, index, v);
}
int Stmt::bind(int index, std::string_view text)
{
    return sqlite3_bind_text(st_, index, text.data(), static_cast<int>(text.size()), SQLITE_TRANSIENT);
}
int Stmt::bindBlob(int index, std::span<const std::uint8_t> data)
{
    return sqlite3_bind_blob(st_, index, data.data(), static_cast<int>(data.size()), SQLITE_TRANSIENT);
}
int Stmt::bindNull(int index)
{
    return sqlite3_bind_null(st_, index);
}
int Stmt::step()
{
    return sqlite3_step(st_);
}

std::int64_t Stmt::columnInt(int i) const
{
    return sqlite3_column_int64(st_, i);
}
double Stmt::columnDouble(int i) const
{
    return sqlite3_column_double(st_, i);
}
std::string Stmt::columnText(int i) const
{
    const auto* p = sqlite3_column_text(st_, i);
    return p != nullptr
               ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(st_, i)))
               : std::string();
}
std::span<const std::uint8_t> Stmt::columnBlob(int i) const
{
    const void* p = sqlite3_column_blob(st_, i);
    const int n = sqlite3_column_bytes(st_, i);
    return p != nullptr
               ? std::span<const std::uint8_t>(static_cast<const std::uint8_t*>(p), static_cast<std::size_t>(n))
               : std::span<const std::uint8_t>();
}
bool Stmt::columnIsNull(int i) const
{
    return sqlite3_column_type(st_, i) == SQLITE_NULL;
}

std::string describe(int code)
{
    const int primary = code & 0xff;
    const char* name = "SQLITE_ERROR";
    switch (primary) {
    case SQLITE_FULL: name = "SQLITE_FULL"; break;
    case SQLITE_IOERR: name = "SQLITE_IOERR"; break;
    case SQLITE_CORRUPT: name = "SQLITE_CORRUPT"; break;
    case SQLITE_NOTADB: name = "SQLITE_NOTADB"; break;
    case SQLITE_CANTOPEN: name = "SQLITE_CANTOPEN"; break;
    case SQLITE_READONLY: name = "SQLITE_READONLY"; break;
    case SQLITE_BUSY: name = "SQLITE_BUSY"; break;
    case SQLITE_LOCKED: name = "SQLITE_LOCKED"; break;
    case SQLITE_PERM: name = "SQLITE_PERM"; break;
    case SQLITE_NOMEM: name = "SQLITE_NOMEM"; break;
    default: break;
    }
    return std::string(name) + " (" + sqlite3_errstr(code) + ")";
}

} // namespace ns::sql
