#pragma once
// The window's geometry (master, slave, phantom) read from a rig configuration: what the console
// draws, the same for a live run, a replayed session's stored configuration and the tests.
#include "core/config/json_reader.hpp"
#include "ui/main_window.hpp"

namespace ns::app {

/// An Error naming the field and the reason when a section is missing or invalid.
Result<ui::ConsoleGeometry> consoleGeometryFromJson(const Json& config);

} // namespace ns::app
