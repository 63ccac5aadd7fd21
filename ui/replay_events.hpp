#pragma once
// What a recorded event says, in words, for the replay's event list, its previous/next event
// line and the markers on its seek bar (faults, emergency stops, punctures, procedure steps).
// Plain functions: no widget.
#include "core/session/session_types.hpp"

#include <QColor>
#include <QString>

namespace ns::ui {

/// The kind as the operator reads it: "fault", "fault cleared", "puncture", "step", "state",
/// "E-stop", "operator", "note".
QString replayEventKind(const SessionEvent& e);
/// The event's text: "insert -> check (depth-reached ...)", "1.20 N at 6.0 mm", the reason.
QString replayEventText(const SessionEvent& e);
/// "12.35 s  fault: force-sensor heartbeat late ..." (time relative to `start`).
QString replayEventLine(const SessionEvent& e, double start);
/// Marked on the seek bar: faults, emergency stops, punctures, procedure steps.
bool isReplayMarker(const SessionEvent& e);
QColor replayMarkerColour(const SessionEvent& e);

} // namespace ns::ui
