#include "core/config/config_file.hpp"

#include "core/config/config_secrets.hpp"
#include "core/config/json_checks.hpp"
#include "core/text/output_path.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <utility>

namespace ns {
namespace {

using OrderedJson = nlohmann::ordered_json;

[[noreturn]] void fileError(const std::string& path, const std::string& what)
{
    throw ConfigError(path, what + ": " + std::strerror(errno));
}

void writeAll(const std::string& path, int fd, const std::string& text)
{
    std::size_t done = 0;
    while (done < text.size()) {
        const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
        if (n < 0) {
            if (errno == EINTR) continue;
            fileError(path, "cannot write");
        }
        done += static_cast<std::size_t>(n);
    }
}

/// Writes `text` to `path` (created with `mode`) and flushes it. An existing file whose
/// permissions grant more than `mode` is narrowed to it (an audit log made 0644 by an older
/// version beside a 0600 configuration).
void writeAndSync(const std::string& path, const std::string& text, int flags, mode_t mode)
{
    const int fd = ::open(path.c_str(), flags, mode);
    if (fd < 0) fileError(path, "cannot open for writing");
    try {
        struct stat st {};
        if (::fstat(fd, &st) != 0) fileError(path, "cannot examine");
        if ((st.st_mode & 07777 & ~mode) != 0 && ::fchmod(fd, st.st_mode & mode & 07777) != 0)
            fileError(path, "cannot narrow the permissions to those of the configuration");
        writeAll(path, fd, text);
        if (::fsync(fd) != 0) fileError(path, "cannot flush to disk");
    } catch (...) {
        ::close(fd);
        throw;
    }
    if (::close(fd) != 0) fileError(path, "cannot close");
}

} // namespace

namespace {

std::string readTextOrThrow(const std::string& path)
{
    // O_NONBLOCK: opening a FIFO must not wait for a writer; it is refused below.
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
    if (fd < 0) fileError(path, "cannot open the configuration file");
    struct stat st {};
    if (::fstat(fd, &st) != 0) {
        ::close(fd);
        fileError(path, "cannot examine the configuration file");
    }
    if (!S_ISREG(st.st_mode)) {
        ::close(fd);
        throw ConfigError(path, std::string("is not a regular file but ") + fileKindOf(st.st_mode) +
                                    " (a configuration is a JSON file)");
    }
    if (st.st_size > static_cast<off_t>(kMaxConfigBytes)) {
        ::close(fd);
        throw ConfigError(path, "is " + std::to_string(st.st_size) + " bytes, larger than the " +
                                    std::to_string(kMaxConfigBytes) + " a configuration may have");
    }
    std::string text;
    char buf[65536];
    for (;;) {
        const ssize_t n = ::read(fd, buf, sizeof buf);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) {
            const int saved = errno;
            ::close(fd);
            errno = saved;
            fileError(path, "cannot read the configuration file");
        }
        if (n == 0) break;
        text.append(buf, static_cast<std::size_t>(n));
        if (text.size() > kMaxConfigBytes) {
            ::close(fd);
            throw ConfigError(path, "grew beyond " + std::to_string(kMaxConfigBytes) + " bytes while being read");
        }
    }
    ::close(fd);
    return text;
}

} // namespace

Result<std::string> readConfigText(const std::string& path)
{
    return configResult([&] { return readTextOrThrow(path); });
}

std::string jsonPointerOf(const std::string& fieldPath)
{
    std::string out;
    std::string token;
    const auto flush = [&] {
        if (token.empty()) return;
        out += '/';
        for (char c : token) {
            if (c == '~')
                out += "~0";
            else if (c == '/')
                out += "~1";
            else
                out += c;
        }
        token.clear();
    };
    for (char c : fieldPath) {
        if (c == '.' || c == '[' || c == ']')
            flush();
        else
            token += c;
    }
    flush();
    return out;
}

Result<std::string> applyChangesToText(const std::string& text, const std::vector<ConfigChange>& changes,
                                       const std::string& sourceName)
{
    return configResult([&] {
        OrderedJson doc = parseOrderedJsonText(text, sourceName); // depth-limited: dump(2) below recurses
        for (const ConfigChange& c : changes) {
            const OrderedJson::json_pointer ptr(jsonPointerOf(c.field));
            if (!doc.contains(ptr) && !doc.contains(ptr.parent_pointer()))
                throw ConfigError(c.field, "no such field in " + sourceName);
            doc[ptr] = OrderedJson::parse(c.newValue.dump());
        }
        return doc.dump(2) + "\n";
    });
}

namespace {

/// The file a path names: a symlink's target (so the link survives the save), else the path.
std::string resolveTarget(const std::string& path)
{
    char* real = ::realpath(path.c_str(), nullptr);
    if (!real) return path;
    std::string r(real);
    std::free(real);
    return r;
}

std::string directoryOf(const std::string& path)
{
    const auto slash = path.find_last_of('/');
    if (slash == std::string::npos) return ".";
    return slash == 0 ? "/" : path.substr(0, slash);
}

/// A new file in `dir` created with O_EXCL (mkstemp: never an existing file, never through a
/// symlink), holding `text`, flushed, with `mode`; returns its path.
std::string writeTemporary(const std::string& target, const std::string& text, mode_t mode)
{
    const auto slash = target.find_last_of('/');
    const std::string base = slash == std::string::npos ? target : target.substr(slash + 1);
    std::string tmpl = directoryOf(target) + "/." + base + ".tmp.XXXXXX";
    const int fd = ::mkostemp(tmpl.data(), O_CLOEXEC);
    if (fd < 0) fileError(target, "cannot create a temporary file beside it");
    try {
        if (::fchmod(fd, mode) != 0) fileError(tmpl, "cannot set the permissions of the temporary file");
        writeAll(tmpl, fd, text);
        if (::fsync(fd) != 0) fileError(tmpl, "cannot flush the temporary file to disk");
    } catch (...) {
        ::close(fd);
        ::unlink(tmpl.c_str());
        throw;
    }
    if (::close(fd) != 0) {
        ::unlink(tmpl.c_str());
        fileError(target, "cannot close the temporary file");
    }
    return tmpl;
}

void replaceWith(const std::string& tmp, const std::string& target)
{
    if (::rename(tmp.c_str(), target.c_str()) != 0) {
        const int saved = errno;
        ::unlink(tmp.c_str());
        errno = saved;
        fileError(target, "cannot replace");
    }
}

void syncDirectory(const std::string& dir)
{
    const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) return; // the data is on disk; only the rename's durability is at stake
    (void)::fsync(fd);
    ::close(fd);
}

void writeAtomicallyOrThrow(const std::string& path, const std::string& text,
                            const std::function<Status()>& beforeReplace,
                            const std::function<void(const std::string& why)>& replaceFailed)
{
    const std::string target = resolveTarget(path);
    struct stat st {};
    const bool exists = ::stat(target.c_str(), &st) == 0;
    if (exists && !S_ISREG(st.st_mode))
        throw ConfigError(path,
                          std::string("is not a regular file but ") + fileKindOf(st.st_mode) + "; nothing written");
    const mode_t mode = exists ? (st.st_mode & 07777) : mode_t{0644};
    const std::string tmp = writeTemporary(target, text, mode);
    // The backup is prepared beside the file but put in place only after `beforeReplace` (the
    // audit) returned: a refused change leaves FILE.bak as it was (issue 14.7).
    std::string bakTmp;
    try {
        if (exists) bakTmp = writeTemporary(target + ".bak", readTextOrThrow(target), mode);
        if (beforeReplace)
            if (const Status s = beforeReplace(); !s) throwConfigError(s.error());
    } catch (...) {
        ::unlink(tmp.c_str());
        if (!bakTmp.empty()) ::unlink(bakTmp.c_str());
        throw;
    }
    try {
        if (!bakTmp.empty()) replaceWith(std::exchange(bakTmp, std::string()), target + ".bak");
        replaceWith(tmp, target);
    } catch (const ConfigError& e) {
        ::unlink(tmp.c_str());
        if (!bakTmp.empty()) ::unlink(bakTmp.c_str());
        if (replaceFailed) replaceFailed(e.what());
        throw;
    }
    syncDirectory(directoryOf(target));
}

} // namespace

Status writeFileAtomically(const std::string& path, const std::string& text,
                           const std::function<Status()>& beforeReplace,
                           const std::function<void(const std::string& why)>& replaceFailed)
{
    return configResult([&] { writeAtomicallyOrThrow(path, text, beforeReplace, replaceFailed); });
}

Status saveConfigWithAudit(const std::string& path, const std::string& text, const std::vector<std::string>& auditLines)
{
    const std::string audit = auditLogPathFor(path);
    // The audit log gets the configuration's own permissions (0600 stays 0600).
    struct stat st {};
    const mode_t mode = ::stat(path.c_str(), &st) == 0 ? (st.st_mode & 0666) : mode_t{0644};
    return writeFileAtomically(
        path, text, [&] { return appendAuditLines(audit, auditLines, mode); },
        [&](const std::string& why) {
            // The rename's error is what the caller is told; the audit log was writable a moment
            // ago, so a failure here is a second one on top of the first.
            (void)appendAuditLines(audit, {auditNotAppliedLine(path, auditLines.size(), why)}, mode);
        });
}

std::string auditNotAppliedLine(const std::string& configPath, std::size_t auditedLines, const std::string& why)
{
    OrderedJson j;
    j["config"] = configPath;
    j["not_applied"] = auditedLines;
    j["reason"] = why;
    return j.dump();
}

std::string auditLogPathFor(const std::string& configPath)
{
    return configPath + ".audit.jsonl";
}

std::string isoUtc(std::chrono::system_clock::time_point t)
{
    const std::time_t tt = std::chrono::system_clock::to_time_t(t);
    std::tm tm{};
    gmtime_r(&tt, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
}

namespace {

/// The keys whose values differ between two objects (both objects' keys, sorted); [] otherwise.
std::vector<std::string> changedKeys(const Json& before, const Json& after)
{
    std::vector<std::string> keys;
    if (!before.is_object() && !after.is_object()) return keys;
    const auto differs = [&](const std::string& k) {
        const bool inBefore = before.is_object() && before.contains(k);
        const bool inAfter = after.is_object() && after.contains(k);
        return inBefore != inAfter || (inBefore && before.at(k) != after.at(k));
    };
    for (const Json* side : {&before, &after}) {
        if (!side->is_object()) continue;
        for (const auto& item : side->items())
            if (differs(item.key()) && std::find(keys.begin(), keys.end(), item.key()) == keys.end())
                keys.push_back(item.key());
    }
    std::sort(keys.begin(), keys.end());
    return keys;
}

} // namespace

std::vector<std::string> auditLines(const std::string& who, const std::string& when, const std::string& configPath,
                                    const std::vector<ConfigChange>& changes)
{
    std::vector<std::string> lines;
    for (const ConfigChange& c : changes) {
        OrderedJson j;
        j["who"] = who;
        j["when"] = when;
        j["config"] = configPath;
        j["field"] = c.field;
        if (isSecretField(c.field)) {
            // That it changed, and which of its keys: never the value (issue 14.11c).
            j["secret"] = true;
            j["changed_keys"] = changedKeys(c.oldValue, c.newValue);
        } else {
            j["old"] = OrderedJson::parse(c.oldValue.dump());
            j["new"] = OrderedJson::parse(c.newValue.dump());
        }
        lines.push_back(j.dump());
    }
    return lines;
}

Status appendAuditLines(const std::string& auditPath, const std::vector<std::string>& lines, unsigned mode)
{
    std::string text;
    for (const auto& l : lines)
        text += l + "\n";
    return configResult([&] {
        writeAndSync(auditPath, text, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC | O_NOFOLLOW,
                     static_cast<mode_t>(mode));
    });
}

} // namespace ns
