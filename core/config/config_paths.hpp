#pragma once
// Where the shipped rig configuration is found: $NEEDLESTEER_CONFIG, the installed share
// directory next to the executable (../share/needlesteer/config/default-rig.json), else the
// source tree's resources/config/default-rig.json.
#include <string>

namespace ns {

std::string defaultRigConfigPath();

} // namespace ns
