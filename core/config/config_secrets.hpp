#pragma once
// Secrets never leave the configuration file. The engineer PIN's PBKDF2 hash and salt (the
// "engineer" section) would let anyone holding a session file, a CSV export or a PDF report
// search the 4..12-digit PIN offline in seconds; every copy of the configuration that goes into
// a record (the session's stored configuration, and through it the export and the report) is
// the redacted one made here.
#include "core/config/json_reader.hpp"

#include <string>

namespace ns {

/// The configuration sections that are secrets (removed from every record): "engineer".
inline constexpr const char* kSecretConfigSections[] = {"engineer"};
/// Deepest nesting a configuration text may have to be stored or shown (the real one has 4).
inline constexpr int kMaxStoredConfigDepth = 64;

/// True for a field path (loader style: "engineer", "engineer.salt_hex") inside a secret section:
/// its values are never recorded, not even in the audit log.
bool isSecretField(const std::string& fieldPath);
/// `config` without the secret sections.
Json withoutSecrets(Json config);
/// The configuration text as it may be recorded: parsed, the secret sections removed, printed
/// with 2-space indentation. An Error naming `sourceName` for text that is not a JSON object
/// or nests deeper than kMaxStoredConfigDepth (printing it would recurse that deep).
Result<std::string> redactedConfigText(const std::string& text, const std::string& sourceName);
/// Nesting depth of a JSON value (0 for a scalar), without recursion.
int jsonDepth(const Json& value);

} // namespace ns
