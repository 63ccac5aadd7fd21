#include "support/test_support.hpp"

#include "support/sanitizer.hpp"

#include <QProcess>
#include <QStringList>
#include <fstream>
#include <sstream>
#include <stdexcept>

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

} // namespace ns::test
