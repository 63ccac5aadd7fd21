#include "core/rig/rig_types.hpp"

namespace ns {

const char* toString(RigNode n)
{
    switch (n) {
    case RigNode::MasterJoint1: return "master-joint-1";
    case RigNode::MasterJoint2: return "master-joint-2";
    case RigNode::MasterJoint3: return "master-joint-3";
    case RigNode::MasterJoint4: return "master-joint-4";
    case RigNode::MasterHandle: return "master-handle";
    case RigNode::SlaveLeg1: return "slave-leg-1";
    case RigNode::SlaveLeg2: return "slave-leg-2";
    case RigNode::SlaveLeg3: return "slave-leg-3";
    case RigNode::SlaveLeg4: return "slave-leg-4";
    case RigNode::NeedleDrive: return "needle-drive";
    case RigNode::ForceSensor: return "force-sensor";
    case RigNode::Count: break;
    }
    return "unknown-node";
}

const char* toString(DriveState s)
{
    switch (s) {
    case DriveState::Unknown: return "unknown";
    case DriveState::NotReadyToSwitchOn: return "not-ready-to-switch-on";
    case DriveState::SwitchOnDisabled: return "switch-on-disabled";
    case DriveState::ReadyToSwitchOn: return "ready-to-switch-on";
    case DriveState::SwitchedOn: return "switched-on";
    case DriveState::OperationEnabled: return "operation-enabled";
    case DriveState::QuickStopActive: return "quick-stop-active";
    case DriveState::FaultReactionActive: return "fault-reaction-active";
    case DriveState::Fault: return "fault";
    }
    return "unknown";
}

const char* toString(NmtState s)
{
    switch (s) {
    case NmtState::Unknown: return "unknown";
    case NmtState::Initialising: return "initialising";
    case NmtState::PreOperational: return "pre-operational";
    case NmtState::Operational: return "operational";
    case NmtState::Stopped: return "stopped";
    }
    return "unknown";
}

} // namespace ns
