#pragma once
// Writing the rig configuration back: edits applied to the file's own JSON (key order kept),
// the file replaced atomically (temporary file + rename, the previous content kept as
// FILE.bak), and the audit log of configuration changes next to it (FILE.audit.jsonl, one JSON
// object a line: who, when (UTC ISO 8601), field, old, new). Edge code; failures throw
// ConfigError naming the file and the reason.
#include "core/config/json_reader.hpp"

#include <chrono>
#include <string>
#include <utility>
#include <vector>

namespace ns {

/// The whole file; ConfigError(path, reason) when it cannot be read.
std::string readConfigText(const std::string& path);

/// "master.chains[2].encoder_offset_deg" -> "/master/chains/2/encoder_offset_deg".
std::string jsonPointerOf(const std::string& fieldPath);

/// One change: the field (loader-style path, as ConfigError names it) and its new value.
struct ConfigChange {
    std::string field;
    Json oldValue;
    Json newValue;
};

/// The configuration text with the changes applied; the keys keep the order they had in
/// `text` (new keys go last), indented by 2. Throws ConfigError for a path that is not there
/// (a new key in an existing object is allowed) or text that does not parse.
std::string applyChangesToText(const std::string& text, const std::vector<ConfigChange>& changes,
                               const std::string& sourceName);

/// Writes `text` to path.tmp, flushes it to disk, copies the current file (if any) to
/// path.bak, then renames path.tmp over path.
void writeFileAtomically(const std::string& path, const std::string& text);

std::string auditLogPathFor(const std::string& configPath); ///< configPath + ".audit.jsonl"
/// UTC, ISO 8601 with seconds: 2026-12-13T00:41:07Z.
std::string isoUtc(std::chrono::system_clock::time_point t);

/// The audit lines of one save: {"who","when","config","field","old","new"} per change.
std::vector<std::string> auditLines(const std::string& who, const std::string& when, const std::string& configPath,
                                    const std::vector<ConfigChange>& changes);
/// Appends the lines (each followed by '\n') and flushes them to disk.
void appendAuditLines(const std::string& auditPath, const std::vector<std::string>& lines);

} // namespace ns
