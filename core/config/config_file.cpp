#include "core/config/config_file.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fcntl.h>
#include <fstream>
#include <sstream>
#include <unistd.h>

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
            const int saved = errno;
            ::close(fd);
            errno = saved;
            fileError(path, "cannot write");
        }
        done += static_cast<std::size_t>(n);
    }
}

void writeAndSync(const std::string& path, const std::string& text, int flags)
{
    const int fd = ::open(path.c_str(), flags, 0644);
    if (fd < 0) fileError(path, "cannot open for writing");
    writeAll(path, fd, text);
    if (::fsync(fd) != 0) {
        const int saved = errno;
        ::close(fd);
        errno = saved;
        fileError(path, "cannot flush to disk");
    }
    if (::close(fd) != 0) fileError(path, "cannot close");
}

} // namespace

std::string readConfigText(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in) throw ConfigError(path, "cannot open the configuration file");
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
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

std::string applyChangesToText(const std::string& text, const std::vector<ConfigChange>& changes,
                               const std::string& sourceName)
{
    OrderedJson doc;
    try {
        doc = OrderedJson::parse(text);
    } catch (const OrderedJson::parse_error& e) {
        throw ConfigError(sourceName, std::string("invalid JSON: ") + e.what());
    }
    for (const ConfigChange& c : changes) {
        const OrderedJson::json_pointer ptr(jsonPointerOf(c.field));
        if (!doc.contains(ptr) && !doc.contains(ptr.parent_pointer()))
            throw ConfigError(c.field, "no such field in " + sourceName);
        doc[ptr] = OrderedJson::parse(c.newValue.dump());
    }
    return doc.dump(2) + "\n";
}

void writeFileAtomically(const std::string& path, const std::string& text)
{
    const std::string tmp = path + ".tmp";
    writeAndSync(tmp, text, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC);
    if (::access(path.c_str(), F_OK) == 0) {
        std::string previous;
        try {
            previous = readConfigText(path);
        } catch (...) {
            ::unlink(tmp.c_str());
            throw;
        }
        writeAndSync(path + ".bak", previous, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC);
    }
    if (::rename(tmp.c_str(), path.c_str()) != 0) {
        const int saved = errno;
        ::unlink(tmp.c_str());
        errno = saved;
        fileError(path, "cannot replace");
    }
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
        j["old"] = OrderedJson::parse(c.oldValue.dump());
        j["new"] = OrderedJson::parse(c.newValue.dump());
        lines.push_back(j.dump());
    }
    return lines;
}

void appendAuditLines(const std::string& auditPath, const std::vector<std::string>& lines)
{
    std::string text;
    for (const auto& l : lines)
        text += l + "\n";
    writeAndSync(auditPath, text, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC);
}

} // namespace ns
