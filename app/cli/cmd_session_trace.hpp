#pragma once
// `needlesteer session from-trace` (dispatched by cmd_session.cpp).
#include "app/cli/command.hpp"

#include <string>
#include <vector>

namespace ns::cli {

/// Rebuilds a session from candump traces; prints a JSON report. Exit 0, 1 (no session start
/// found in the trace, output refused), 2 (usage, unreadable trace line).
int runSessionFromTrace(CommandContext& ctx, const std::vector<std::string>& args);

} // namespace ns::cli
