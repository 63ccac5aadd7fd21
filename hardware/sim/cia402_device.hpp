#pragma once
// The device side of the CiA 402 state machine (CiA 402-2 figure "state machine"), as a
// simulated drive runs it: controlword commands, the automatic transitions, quick stop, fault
// reaction and the fault reset on a rising edge of controlword bit 7. The statusword adds the
// bits a real drive sets (voltage enabled, remote, target reached, following error).
#include "hardware/canopen/canopen_codec.hpp"

#include <cstdint>

namespace ns::sim {

class Cia402Device {
public:
    /// Power-on: Not-ready-to-switch-on, then (automatically) Switch-on-disabled.
    Cia402Device() = default;

    /// Applies one controlword (at most one transition per call; transition numbers of CiA 402).
    void applyControlword(std::uint16_t controlword);
    /// An internal fault (13): any state -> Fault-reaction-active.
    void raiseFault();
    /// The fault reaction is over (14): Fault-reaction-active -> Fault.
    void completeFaultReaction();
    /// A quick stop from outside the controlword (e.g. the console heartbeat is lost):
    /// Operation-enabled -> Quick-stop-active (11). Returns true if it changed the state.
    bool externalQuickStop();
    /// The quick stop ramp is over: Quick-stop-active -> Switch-on-disabled (quick stop option
    /// codes 1..3 of 0x605A; with 5..8 the drive stays in Quick-stop-active).
    void completeQuickStop();
    /// An external "disable voltage" reaction (abort connection option 2).
    void externalDisable();
    /// Power-on/reset-node: back to Switch-on-disabled with the fault cleared.
    void reset();

    canopen::Cia402State state() const { return state_; }
    bool operationEnabled() const { return state_ == canopen::Cia402State::OperationEnabled; }
    /// True once after the state entered Operation-enabled (the drive takes the actual position as reference).
    bool takeEnteredOperation();
    std::uint16_t statusword() const;
    void setTargetReached(bool r) { targetReached_ = r; }
    void setFollowingError(bool f) { followingError_ = f; }
    std::uint32_t transitions() const { return transitions_; }

private:
    void go(canopen::Cia402State s);

    canopen::Cia402State state_ = canopen::Cia402State::SwitchOnDisabled;
    std::uint16_t lastControlword_ = 0;
    bool enteredOperation_ = false;
    bool targetReached_ = false;
    bool followingError_ = false;
    std::uint32_t transitions_ = 0;
};

} // namespace ns::sim
