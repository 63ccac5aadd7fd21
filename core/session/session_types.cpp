#include "core/session/session_types.hpp"

namespace ns {

const char* toString(SupervisorState s)
{
    switch (s) {
    case SupervisorState::Off: return "off";
    case SupervisorState::Booting: return "booting";
    case SupervisorState::Ready: return "ready";
    case SupervisorState::Align: return "align";
    case SupervisorState::Insert: return "insert";
    case SupervisorState::Steer: return "steer";
    case SupervisorState::Clutch: return "clutch";
    case SupervisorState::Retract: return "retract";
    case SupervisorState::Fault: return "fault";
    case SupervisorState::EmergencyStop: return "emergency-stop";
    }
    return "unknown";
}

const char* toString(ProcedureStep s)
{
    switch (s) {
    case ProcedureStep::SetTarget: return "set-target";
    case ProcedureStep::Align: return "align";
    case ProcedureStep::Insert: return "insert";
    case ProcedureStep::Check: return "check";
    case ProcedureStep::Steer: return "steer";
    case ProcedureStep::Retract: return "retract";
    case ProcedureStep::Done: return "done";
    }
    return "unknown";
}

const char* toString(SessionEventKind k)
{
    switch (k) {
    case SessionEventKind::StateTransition: return "state";
    case SessionEventKind::Fault: return "fault";
    case SessionEventKind::FaultCleared: return "fault-cleared";
    case SessionEventKind::Puncture: return "puncture";
    case SessionEventKind::ProcedureStep: return "step";
    case SessionEventKind::OperatorAction: return "operator";
    case SessionEventKind::Note: return "note";
    }
    return "unknown";
}

} // namespace ns
