#include "core/session/session_types.hpp"

namespace ns {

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
