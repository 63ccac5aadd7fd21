#include "hardware/canopen/cia402_drive.hpp"

namespace ns::canopen {

namespace {
bool isFault(Cia402State s)
{
    return s == Cia402State::Fault || s == Cia402State::FaultReactionActive;
}
} // namespace

void Cia402Drive::onStatusword(std::uint16_t sw)
{
    const Cia402State next = decodeStatusword(sw);
    if (isFault(next) && !isFault(state_)) ++faults_;
    if (isFault(next)) faultLatched_ = true;
    // Only an explicit request clears the latch, and only once the drive has left Fault.
    if (faultLatched_ && resetIssued_ && !isFault(next) && next != Cia402State::Unknown) {
        faultLatched_ = false;
        resetIssued_ = false;
    }
    state_ = next;
    statusword_ = sw;
    known_ = true;
}

std::uint16_t Cia402Drive::holdControlword(Cia402State s)
{
    switch (s) {
    case Cia402State::ReadyToSwitchOn: return cw::kShutdown;
    case Cia402State::SwitchedOn: return cw::kSwitchOn;
    case Cia402State::OperationEnabled: return cw::kEnableOperation;
    case Cia402State::QuickStopActive: return cw::kQuickStop;
    default: return cw::kDisableVoltage;
    }
}

std::uint16_t Cia402Drive::controlword(DriveRequest request)
{
    std::uint16_t out = cw::kDisableVoltage;
    if (request != DriveRequest::FaultReset) edgeSentThisRequest_ = false;
    switch (request) {
    case DriveRequest::Hold: out = holdControlword(state_); break;
    case DriveRequest::QuickStop: out = cw::kQuickStop; break;
    case DriveRequest::Disable: out = cw::kDisableVoltage; break;
    case DriveRequest::FaultReset:
        // One rising edge of bit 7 per request: high from the first cycle of the request while the
        // drive is in fault; a fault that comes back during the same request is not reset again.
        if (faultLatched_ && !edgeSentThisRequest_) {
            out = cw::kFaultResetBit;
            edgeSentThisRequest_ = true;
            resetIssued_ = true;
        } else if (faultLatched_ && (lastControlword_ & cw::kFaultResetBit)) {
            out = cw::kFaultResetBit;
        } else {
            out = holdControlword(state_);
        }
        break;
    case DriveRequest::Enable:
        if (faultLatched_) {
            out = cw::kDisableVoltage; // a latched fault needs an explicit reset first
            break;
        }
        switch (state_) {
        case Cia402State::SwitchOnDisabled: out = cw::kShutdown; break;
        case Cia402State::ReadyToSwitchOn: out = cw::kSwitchOn; break;
        case Cia402State::SwitchedOn:
        case Cia402State::OperationEnabled: out = cw::kEnableOperation; break;
        default: out = cw::kDisableVoltage; break; // not ready, quick stop, unknown: go through disabled
        }
        break;
    }
    lastControlword_ = out;
    return out;
}

void Cia402Drive::reset()
{
    *this = Cia402Drive{};
}

DriveState toDriveState(Cia402State s)
{
    switch (s) {
    case Cia402State::NotReadyToSwitchOn: return DriveState::NotReadyToSwitchOn;
    case Cia402State::SwitchOnDisabled: return DriveState::SwitchOnDisabled;
    case Cia402State::ReadyToSwitchOn: return DriveState::ReadyToSwitchOn;
    case Cia402State::SwitchedOn: return DriveState::SwitchedOn;
    case Cia402State::OperationEnabled: return DriveState::OperationEnabled;
    case Cia402State::QuickStopActive: return DriveState::QuickStopActive;
    case Cia402State::FaultReactionActive: return DriveState::FaultReactionActive;
    case Cia402State::Fault: return DriveState::Fault;
    case Cia402State::Unknown: break;
    }
    return DriveState::Unknown;
}

} // namespace ns::canopen
