#pragma once
// Helpers shared by the test executables.
#include "core/config/json_reader.hpp"
#include "hardware/can/candump_log.hpp"

#include <Eigen/Core>
#include <string>
#include <vector>

namespace ns::test {

/// Path of a file under resources/ in the source tree.
std::string resourcePath(const std::string& relative);
/// Reads a whole file; throws std::runtime_error when it cannot.
std::string readFile(const std::string& path);

struct ProcessResult {
    int exitCode = -1;
    std::string out;
    std::string err;
};
/// Runs the `needlesteer` CLI with arguments and standard input; waits at most timeoutMs (times
/// kSlowdown in a sanitizer build, support/sanitizer.hpp).
ProcessResult runCli(const std::vector<std::string>& args, const std::string& stdinText = {}, int timeoutMs = 60000);
/// The last line of a command's output, parsed as JSON (the summary line of `--json` output).
Json lastJson(const std::string& out);
/// A JSON array [x, y, z] in millimetres as a vector in metres.
Eigen::Vector3d mmVec(const Json& j);

/// A candump file the test wrote (can::readCandumpFile); throws std::runtime_error with the
/// reader's message when it cannot be read (the test fails with it).
std::vector<can::TraceRecord> readTrace(const std::string& path);

/// A TCP port on the loopback interface that was free a moment ago (bound to port 0, then closed).
int freeTcpPort();

} // namespace ns::test
