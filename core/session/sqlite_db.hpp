#pragma once
// Thin RAII over the SQLite3 C API for the session files: a connection and prepared
// statements whose failures carry SQLite's result code and message (no exceptions inside
// the Stmt step/bind calls, so the recorder can turn a full disk into a status).
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

struct sqlite3;
struct sqlite3_stmt;

namespace ns::sql {

class Db {
public:
    Db() = default;
    ~Db();
    Db(const Db&) = delete;
    Db& operator=(const Db&) = delete;
    Db(Db&& o) noexcept : db_(o.db_) { o.db_ = nullptr; }

    /// Opens with sqlite3_open_v2 flags; returns the SQLite result code (errorMessage() on failure).
    /// Every connection waits up to kBusyTimeoutMs for another's lock (sqlite3_busy_timeout).
    int open(const std::string& path, int flags);
    static constexpr int kBusyTimeoutMs = 5000;
    void close();
    bool isOpen() const { return db_ != nullptr; }
    sqlite3* handle() const { return db_; }

    /// Runs one or more statements without results; returns the result code.
    int exec(const std::string& sql);
    /// Runs a statement returning one integer (e.g. a PRAGMA); `ok` false on error.
    std::int64_t queryInt(const std::string& sql, bool* ok = nullptr);
    std::string errorMessage() const;
    int extendedErrorCode() const;

private:
    sqlite3* db_ = nullptr;
};

class Stmt {
public:
    Stmt() = default;
    ~Stmt();
    Stmt(const Stmt&) = delete;
    Stmt& operator=(const Stmt&) = delete;
    Stmt(Stmt&& o) noexcept : st_(o.st_) { o.st_ = nullptr; }
    Stmt& operator=(Stmt&& o) noexcept;

    int prepare(Db& db, std::string_view sql);
    bool isPrepared() const { return st_ != nullptr; }
    int reset();
    int bind(int index, std::int64_t v);
    int bind(int index, double v);
    int bind(int index, std::string_view text);
    int bindBlob(int index, std::span<const std::uint8_t> data);
    int bindNull(int index);
    /// SQLITE_ROW, SQLITE_DONE or an error code.
    int step();

    std::int64_t columnInt(int i) const;
    double columnDouble(int i) const;
    std::string columnText(int i) const;
    std::span<const std::uint8_t> columnBlob(int i) const;
    bool columnIsNull(int i) const;

private:
    sqlite3_stmt* st_ = nullptr;
};

/// "SQLITE_FULL (database or disk is full)" style name + text of a result code.
std::string describe(int code);

} // namespace ns::sql
