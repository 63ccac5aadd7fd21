#include "support/test_support.hpp"

#include "support/sanitizer.hpp"

#include <QProcess>
#include <QStringList>
#include <arpa/inet.h>
#include <fstream>
#include <netinet/in.h>
#include <sstream>
#include <stdexcept>
#include <sys/socket.h>
#include <unistd.h>

namespace ns::test {

std::string resourcePath(const std::string& relative)
{
    return std::string(NEEDLESTEER_SOURCE_DIR) + "/resources/" + relative;
}

std::string readFile(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error("cannot open " + path);
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

ProcessResult runCli(const std::vector<std::string>& args, const std::string& stdinText, int timeoutMs)
{
    QProcess p;
    QStringList qargs;
    for (const auto& a : args)
        qargs << QString::fromStdString(a);
    p.start(QString::fromUtf8(NEEDLESTEER_CLI), qargs);
    ProcessResult r;
    if (!p.waitForStarted(10000)) {
        r.err = "could not start " + std::string(NEEDLESTEER_CLI);
        return r;
    }
    p.write(stdinText.data(), static_cast<qint64>(stdinText.size()));
    p.closeWriteChannel();
    // The CLI of a sanitizer build runs several times slower: the same run gets more time.
    const int limitMs = timeoutMs * kSlowdown;
    if (!p.waitForFinished(limitMs)) {
        p.kill();
        p.waitForFinished();
        r.err = "timed out after " + std::to_string(limitMs) + " ms";
        return r;
    }
    r.exitCode = p.exitStatus() == QProcess::NormalExit ? p.exitCode() : -1;
    r.out = p.readAllStandardOutput().toStdString();
    r.err = p.readAllStandardError().toStdString();
    return r;
}

Json lastJson(const std::string& out)
{
    const auto end = out.find_last_not_of('\n');
    const auto start = out.rfind('\n', end);
    return Json::parse(out.substr(start == std::string::npos ? 0 : start + 1));
}

Eigen::Vector3d mmVec(const Json& j)
{
    return Eigen::Vector3d(j[0].get<double>(), j[1].get<double>(), j[2].get<double>()) * 1e-3;
}

std::vector<can::TraceRecord> readTrace(const std::string& path)
{
    auto read = can::readCandumpFile(path);
    if (!read) throw std::runtime_error(read.error().message());
    return std::move(read).value();
}

int freeTcpPort()
{
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in sa{};
    sa.sin_family = AF_INET;
    sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa);
    socklen_t len = sizeof sa;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&sa), &len);
    ::close(fd);
    return ntohs(sa.sin_port);
}

} // namespace ns::test
