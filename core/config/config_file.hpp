#pragma once
// Writing the rig configuration back: edits applied to the file's own JSON (key order kept),
// the file replaced atomically (temporary file + rename, the previous content kept as
// FILE.bak), and the audit log of configuration changes next to it (FILE.audit.jsonl, one JSON
// object a line: who, when (UTC ISO 8601), field, old, new; a secret's values never). Edge code; failures come
// back as ns::Result / ns::Status, an Error naming the file (what) and the reason (why).
#include "core/config/json_reader.hpp"
#include "core/text/result.hpp"

#include <chrono>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace ns {

/// A configuration file larger than this is refused (the shipped ones are ~6 KB).
inline constexpr std::size_t kMaxConfigBytes = 4u << 20;

/// The whole file; Error{path, reason} when it cannot be read, is not a regular file
/// (a directory, a FIFO: refused without blocking) or is larger than kMaxConfigBytes.
Result<std::string> readConfigText(const std::string& path);

/// "master.chains[2].encoder_offset_deg" -> "/master/chains/2/encoder_offset_deg".
std::string jsonPointerOf(const std::string& fieldPath);

/// One change: the field (loader-style path, as an Error's `what` names it) and its new value.
struct ConfigChange {
    std::string field;
    Json oldValue;
    Json newValue;
};

/// The configuration text with the changes applied; the keys keep the order they had in
/// `text` (new keys go last), indented by 2. Error{field, "no such field in SOURCE"} for a path
/// that is not there (a new key in an existing object is allowed); the parser's Error for text
/// that does not parse.
Result<std::string> applyChangesToText(const std::string& text, const std::vector<ConfigChange>& changes,
                                       const std::string& sourceName);

/// Replaces the file `path` names by `text`, atomically: `text` goes to a new temporary file
/// beside it (created with O_EXCL under a random name: an existing file or a symlink there is
/// never written through), with the permissions the file had (0600 stays 0600), flushed to
/// disk; the current content is prepared as path.bak the same way; then `beforeReplace` runs (the
/// audit); only when it returns success are path.bak and then the new text put in force (renames),
/// so a refused change (its Error is returned) leaves path.bak as it was. A symlink at
/// `path` is kept: its target is replaced. Anything but a regular file is refused. An Error
/// naming the file; on any failure the file is unchanged. When the rename itself
/// fails after `beforeReplace` has run, `replaceFailed` is called with the reason before the
/// error is returned (the audit then records that the change it announced was not made).
Status writeFileAtomically(const std::string& path, const std::string& text,
                           const std::function<Status()>& beforeReplace = {},
                           const std::function<void(const std::string& why)>& replaceFailed = {});

/// writeFileAtomically with the audit lines appended to auditLogPathFor(path) first: a change
/// that cannot be audited is not made; a change audited but then not put in force (the rename
/// failed) is followed in the audit log by auditNotAppliedLine.
Status saveConfigWithAudit(const std::string& path, const std::string& text,
                           const std::vector<std::string>& auditLines);

/// {"config": PATH, "not_applied": N, "reason": WHY}: the N lines above it were audited, but the
/// file was not replaced (reason: the rename's error).
std::string auditNotAppliedLine(const std::string& configPath, std::size_t auditedLines, const std::string& why);

std::string auditLogPathFor(const std::string& configPath); ///< configPath + ".audit.jsonl"
/// UTC, ISO 8601 with seconds: 2026-12-13T00:41:07Z.
std::string isoUtc(std::chrono::system_clock::time_point t);

/// The audit lines of one save: {"who","when","config","field","old","new"} per change; for a
/// field of a secret section (isSecretField: the engineer PIN's hash and salt) no value, only
/// {"secret": true, "changed_keys": [...]}.
std::vector<std::string> auditLines(const std::string& who, const std::string& when, const std::string& configPath,
                                    const std::vector<ConfigChange>& changes);
/// Appends the lines (each followed by '\n') and flushes them to disk. A new log is created with
/// `mode` (saveConfigWithAudit passes the configuration's own); an existing one that grants more
/// is narrowed to it. An Error naming the log and the reason when it cannot be written.
Status appendAuditLines(const std::string& auditPath, const std::vector<std::string>& lines, unsigned mode = 0644);

} // namespace ns
