#pragma once
// The console's side of the CiA 402 drive state machine: from the drive's statusword and the
// operator's request, the controlword to send this cycle.
//   Enable:     Switch-on-disabled -0x06-> Ready -0x07-> Switched-on -0x0F-> Operation enabled
//               (one transition per cycle; from Quick-stop-active it first disables voltage)
//   QuickStop:  0x02.   Disable: 0x00 (disable voltage).   Hold: keep the present state.
//   FaultReset: a rising edge of bit 7, only while requested and only from Fault; a fault is
//               latched until such a request clears it and never reset automatically.
// No allocation; called every cycle.
#include "core/rig/rig_types.hpp"
#include "hardware/canopen/canopen_codec.hpp"

#include <cstdint>

namespace ns::canopen {

class Cia402Drive {
public:
    /// The drive's latest statusword (from its TPDO).
    void onStatusword(std::uint16_t statusword);
    /// Controlword for this cycle; remembers it for the fault-reset edge.
    std::uint16_t controlword(DriveRequest request);

    Cia402State state() const { return state_; }
    std::uint16_t statusword() const { return statusword_; }
    bool known() const { return known_; }
    /// A fault was reported and no fault-reset request has cleared it since.
    bool faultLatched() const { return faultLatched_; }
    std::uint32_t faultCount() const { return faults_; }
    std::uint16_t lastControlword() const { return lastControlword_; }
    void reset();

private:
    static std::uint16_t holdControlword(Cia402State s);

    Cia402State state_ = Cia402State::Unknown;
    std::uint16_t statusword_ = 0;
    std::uint16_t lastControlword_ = 0;
    bool known_ = false;
    bool faultLatched_ = false;
    bool resetIssued_ = false;         ///< a reset edge was sent since the fault was latched
    bool edgeSentThisRequest_ = false; ///< the present FaultReset request has had its edge
    std::uint32_t faults_ = 0;
};

/// CiA 402 state as the rig reports it.
DriveState toDriveState(Cia402State s);

} // namespace ns::canopen
