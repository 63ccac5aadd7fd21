#include "hardware/sim/cia402_device.hpp"

namespace ns::sim {

using canopen::Cia402State;

namespace {
// Controlword commands (CiA 402 table "command coding"): bits 7, 3, 2, 1, 0.
bool isShutdown(std::uint16_t c)
{
    return (c & 0x0087) == 0x0006;
}
bool isSwitchOn(std::uint16_t c)
{
    return (c & 0x008F) == 0x0007;
}
bool isEnableOperation(std::uint16_t c)
{
    return (c & 0x008F) == 0x000F;
}
bool isDisableVoltage(std::uint16_t c)
{
    return (c & 0x0082) == 0x0000;
}
bool isQuickStop(std::uint16_t c)
{
    return (c & 0x0086) == 0x0002;
}
} // namespace

void Cia402Device::go(Cia402State s)
{
    if (s == state_) return;
    if (s == Cia402State::OperationEnabled) enteredOperation_ = true;
    state_ = s;
    ++transitions_;
}

void Cia402Device::applyControlword(std::uint16_t c)
{
    const bool resetEdge = (c & canopen::cw::kFaultResetBit) && !(lastControlword_ & canopen::cw::kFaultResetBit);
    lastControlword_ = c;
    switch (state_) {
    case Cia402State::NotReadyToSwitchOn: go(Cia402State::SwitchOnDisabled); break; // 1
    case Cia402State::SwitchOnDisabled:
        if (isShutdown(c)) go(Cia402State::ReadyToSwitchOn); // 2
        break;
    case Cia402State::ReadyToSwitchOn:
        if (isSwitchOn(c) || isEnableOperation(c)) {
            go(Cia402State::SwitchedOn); // 3
        } else if (isDisableVoltage(c) || isQuickStop(c)) {
            go(Cia402State::SwitchOnDisabled); // 7
        }
        break;
    case Cia402State::SwitchedOn:
        if (isEnableOperation(c)) {
            go(Cia402State::OperationEnabled); // 4
        } else if (isShutdown(c)) {
            go(Cia402State::ReadyToSwitchOn); // 6
        } else if (isDisableVoltage(c) || isQuickStop(c)) {
            go(Cia402State::SwitchOnDisabled); // 10
        }
        break;
    case Cia402State::OperationEnabled:
        if (isSwitchOn(c)) {
            go(Cia402State::SwitchedOn); // 5
        } else if (isShutdown(c)) {
            go(Cia402State::ReadyToSwitchOn); // 8
        } else if (isDisableVoltage(c)) {
            go(Cia402State::SwitchOnDisabled); // 9
        } else if (isQuickStop(c)) {
            go(Cia402State::QuickStopActive); // 11
        }
        break;
    case Cia402State::QuickStopActive:
        if (isDisableVoltage(c)) {
            go(Cia402State::SwitchOnDisabled); // 12
        } else if (isEnableOperation(c)) {
            go(Cia402State::OperationEnabled); // 16
        }
        break;
    case Cia402State::FaultReactionActive: break; // 14 is automatic
    case Cia402State::Fault:
        if (resetEdge) {
            go(Cia402State::SwitchOnDisabled); // 15
            followingError_ = false;
        }
        break;
    case Cia402State::Unknown: go(Cia402State::SwitchOnDisabled); break;
    }
}

void Cia402Device::raiseFault()
{
    if (state_ == Cia402State::Fault || state_ == Cia402State::FaultReactionActive) return;
    go(Cia402State::FaultReactionActive);
}

void Cia402Device::completeFaultReaction()
{
    if (state_ == Cia402State::FaultReactionActive) go(Cia402State::Fault);
}

bool Cia402Device::externalQuickStop()
{
    if (state_ != Cia402State::OperationEnabled) return false;
    go(Cia402State::QuickStopActive);
    return true;
}

void Cia402Device::completeQuickStop()
{
    if (state_ == Cia402State::QuickStopActive) go(Cia402State::SwitchOnDisabled);
}

void Cia402Device::externalDisable()
{
    if (state_ == Cia402State::Fault || state_ == Cia402State::FaultReactionActive) return;
    go(Cia402State::SwitchOnDisabled);
}

void Cia402Device::reset()
{
    state_ = Cia402State::SwitchOnDisabled;
    lastControlword_ = 0;
    enteredOperation_ = false;
    targetReached_ = false;
    followingError_ = false;
}

bool Cia402Device::takeEnteredOperation()
{
    const bool e = enteredOperation_;
    enteredOperation_ = false;
    return e;
}

std::uint16_t Cia402Device::statusword() const
{
    std::uint16_t sw = canopen::statuswordFor(state_);
    if (state_ == Cia402State::ReadyToSwitchOn || state_ == Cia402State::SwitchedOn ||
        state_ == Cia402State::OperationEnabled || state_ == Cia402State::QuickStopActive) {
        sw |= 0x0010; // voltage enabled
    }
    sw |= 0x0200; // remote: the controlword is obeyed
    if (targetReached_) sw |= 0x0400;
    if (state_ == Cia402State::OperationEnabled) sw |= 0x1000; // CSP/CST: the drive follows the command value
    if (followingError_) sw |= 0x2000;
    return sw;
}

} // namespace ns::sim
