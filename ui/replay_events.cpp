#include "ui/replay_events.hpp"

#include <cstring>

namespace ns::ui {

namespace {

bool isEmergencyStop(const SessionEvent& e)
{
    return e.kind == SessionEventKind::OperatorAction && std::strncmp(e.reason, "emergency stop pressed", 22) == 0;
}

QString reasonOf(const SessionEvent& e)
{
    return QString::fromUtf8(e.reason, static_cast<qsizetype>(strnlen(e.reason, sizeof e.reason)));
}

} // namespace

QString replayEventKind(const SessionEvent& e)
{
    if (isEmergencyStop(e)) return QStringLiteral("E-stop");
    switch (e.kind) {
    case SessionEventKind::StateTransition: return QStringLiteral("state");
    case SessionEventKind::Fault: return QStringLiteral("fault");
    case SessionEventKind::FaultCleared: return QStringLiteral("fault cleared");
    case SessionEventKind::Puncture: return QStringLiteral("puncture");
    case SessionEventKind::ProcedureStep: return QStringLiteral("step");
    case SessionEventKind::OperatorAction: return QStringLiteral("operator");
    case SessionEventKind::Note: return QStringLiteral("note");
    }
    return QStringLiteral("event");
}

QString replayEventText(const SessionEvent& e)
{
    const QString reason = reasonOf(e);
    const auto withReason = [&](const QString& head) { return reason.isEmpty() ? head : head + ": " + reason; };
    switch (e.kind) {
    case SessionEventKind::StateTransition:
        if (e.from < static_cast<std::uint8_t>(SafetyState::Count) &&
            e.to < static_cast<std::uint8_t>(SafetyState::Count))
            return withReason(
                QString("%1 -> %2")
                    .arg(toString(static_cast<SafetyState>(e.from)), toString(static_cast<SafetyState>(e.to))));
        break;
    case SessionEventKind::ProcedureStep:
        if (e.from < static_cast<std::uint8_t>(ProcedureStep::Count) &&
            e.to < static_cast<std::uint8_t>(ProcedureStep::Count)) {
            if (e.from == e.to)
                return withReason(QString("%1 (refused)").arg(toString(static_cast<ProcedureStep>(e.to))));
            return withReason(
                QString("%1 -> %2")
                    .arg(toString(static_cast<ProcedureStep>(e.from)), toString(static_cast<ProcedureStep>(e.to))));
        }
        break;
    case SessionEventKind::Puncture:
        return withReason(QString("%1 N at %2 mm").arg(e.value[0], 0, 'f', 2).arg(1e3 * e.value[1], 0, 'f', 1));
    default: break;
    }
    return reason;
}

QString replayEventLine(const SessionEvent& e, double start)
{
    return QString("%1 s  %2: %3").arg(e.time - start, 0, 'f', 2).arg(replayEventKind(e), replayEventText(e));
}

bool isReplayMarker(const SessionEvent& e)
{
    return e.kind == SessionEventKind::Fault || e.kind == SessionEventKind::Puncture || isEmergencyStop(e) ||
           (e.kind == SessionEventKind::ProcedureStep && e.from != e.to);
}

QColor replayMarkerColour(const SessionEvent& e)
{
    if (isEmergencyStop(e)) return QColor(150, 0, 0);
    switch (e.kind) {
    case SessionEventKind::Fault: return QColor(214, 38, 38);
    case SessionEventKind::Puncture: return QColor(176, 40, 166);
    case SessionEventKind::ProcedureStep: return QColor(90, 100, 115);
    default: break;
    }
    return QColor(120, 128, 140);
}

} // namespace ns::ui
