#pragma once
// Opens a session file read-only, checks that it is a NeedleSteer session of a schema this
// software reads, and gives its metadata, configuration, events and samples (by time range).
// Every refusal is an ns::Error whose message names the file and says what is wrong.
#include "core/session/session_types.hpp"
#include "core/text/result.hpp"

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace ns {

struct SessionInfo {
    int schemaVersion = 0;
    std::string softwareVersion;
    std::string rigName;
    std::string startTimeUtc;
    double startTimeUnix = 0;
    std::string operatorNotes;
    std::string endState; ///< "closed" after a clean stop; "recording" if the writer died
    double nominalRateHz = 0;
    std::uint64_t sampleCount = 0;
    std::uint64_t blockCount = 0;
    std::uint64_t eventCount = 0;
    double firstSampleTime = 0; ///< s
    double lastSampleTime = 0;  ///< s
    SessionPlan plan;
    SessionResult result;
    std::map<std::string, std::string> meta; ///< every key of the meta table

    double duration() const { return sampleCount > 0 ? lastSampleTime - firstSampleTime : 0; }
};

struct SampleBlockIndex {
    std::int64_t id = 0;
    double tStart = 0;
    double tEnd = 0;
    std::uint32_t count = 0;
};

class SessionReader {
public:
    /// The reader of the file, or the refusal (Error::what the path, Error::why the reason: missing
    /// file, not a session, newer schema, damaged header or tables).
    static Result<SessionReader> open(const std::string& path);
    ~SessionReader();
    SessionReader(SessionReader&&) noexcept;
    SessionReader& operator=(SessionReader&&) noexcept;
    SessionReader(const SessionReader&) = delete;
    SessionReader& operator=(const SessionReader&) = delete;

    const std::string& path() const { return path_; }
    const SessionInfo& info() const { return info_; }
    /// The configuration stored at the start ("rig") without its secrets (config_secrets.hpp:
    /// also for files of older recorders that stored them), or empty: none stored, or refused
    /// (configProblem() says why: not JSON, nested too deep).
    const std::string& configJson() const { return configJson_; }
    const std::string& configProblem() const { return configProblem_; }
    /// All events, ordered by time.
    const std::vector<SessionEvent>& events() const { return events_; }
    const std::vector<SampleBlockIndex>& blocks() const { return blocks_; }

    /// Samples with t0 <= time <= t1, in time order, or the first damaged block's error.
    Result<std::vector<ControlSample>> samples(double t0, double t1) const;
    /// Decodes block i (index into blocks()) appended to out, or says why not (out unchanged).
    Status readBlock(std::size_t i, std::vector<ControlSample>& out) const;
    /// Calls fn for every block's samples in order (export, statistics) without holding them all;
    /// stops at the first damaged block and returns its error.
    Status forEachBlock(const std::function<void(std::span<const ControlSample>)>& fn) const;
    /// Index into blocks() of the block holding time t (the last starting at or before t), or 0.
    std::size_t blockAt(double t) const;

    /// SQLite's integrity check plus a decode of every block: empty if sound, else the problems.
    std::string verify() const;

private:
    explicit SessionReader(const std::string& path);
    void load();
    void readStoredConfig(const std::string& text);
    struct Impl;
    std::string path_;
    std::unique_ptr<Impl> impl_;
    SessionInfo info_;
    std::string configJson_;
    std::string configProblem_;
    std::vector<SessionEvent> events_;
    std::vector<SampleBlockIndex> blocks_;
};

} // namespace ns
