#include "ui/view_state.hpp"

namespace ns::ui {

SupervisorState displayStateOf(SafetyState state, bool clutchHeld)
{
    switch (state) {
    case SafetyState::Off: return SupervisorState::Off;
    case SafetyState::Booting: return SupervisorState::Booting;
    case SafetyState::Ready: return SupervisorState::Ready;
    case SafetyState::Align: return clutchHeld ? SupervisorState::Clutch : SupervisorState::Align;
    case SafetyState::Insert: return clutchHeld ? SupervisorState::Clutch : SupervisorState::Insert;
    case SafetyState::Steer: return clutchHeld ? SupervisorState::Clutch : SupervisorState::Steer;
    case SafetyState::Retract: return clutchHeld ? SupervisorState::Clutch : SupervisorState::Retract;
    case SafetyState::Fault: return SupervisorState::Fault;
    case SafetyState::EmergencyStop: return SupervisorState::EmergencyStop;
    case SafetyState::Count: break;
    }
    return SupervisorState::Off;
}

} // namespace ns::ui
