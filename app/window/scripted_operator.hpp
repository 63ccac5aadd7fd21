#pragma once
// `needlesteer-console --script align-insert`: a scripted operator on the simulated rig, the
// operator's hand (the virtual-master dock) and buttons (the controller's slots) on a GUI timer,
// looking at the snapshot: tare, set the target, engage, aim the master at the target's image
// over 3 s, lock orientation, push the handle in until "target reached".
// Moved unchanged out of needlesteer_console.cpp: the scenario library (`needlesteer scenario`'s
// scripts as classes) is to take its place.
#include "core/config/json_reader.hpp"

class QObject;
class QTimer;

namespace ns::ui {

class ConsoleRuntime;

/// The script's target (the phantom's target centre, mm): off the home axis so the operator must
/// aim (as in `needlesteer scenario target-tracking`, paper Fig. 17).
inline constexpr double kScriptTargetMm[3] = {6.0, -4.0, -40.0};

/// Starts the script on `timer` (display rate) for the running simulated stack of `runtime`;
/// `config` is the running configuration (its phantom target is aimed at). `context` owns the
/// timer's connection. Nothing happens when the runtime does not run on the simulated rig.
void startScriptedOperator(ConsoleRuntime& runtime, const Json& config, QTimer& timer, QObject* context);

} // namespace ns::ui
