#pragma once
// Helpers shared by the test executables.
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

} // namespace ns::test
