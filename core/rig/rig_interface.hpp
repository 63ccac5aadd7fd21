#pragma once
// The hardware boundary the control loop drives (in the spirit of ros2_control):
// configure -> activate -> { read, write }* -> deactivate. Implemented once, over CANopen
// (hardware/rig/canopen_rig), whatever the transport. read/write are real-time safe.
#include "core/rig/rig_diagnostics.hpp"
#include "core/rig/rig_types.hpp"

#include <string>

namespace ns {

enum class RigResult : std::uint8_t { Ok, Error };
inline const char* toString(RigResult r)
{
    return r == RigResult::Ok ? "ok" : "error";
}

class RigInterface {
public:
    virtual ~RigInterface() = default;
    /// Not real-time: boots the bus, configures nodes. On Error, lastError() says why.
    virtual RigResult configure() = 0;
    virtual RigResult activate() = 0;
    /// Real-time: decode what arrived since the last call into state; never blocks.
    virtual RigResult read(RigState& state) = 0;
    /// Real-time: encode and send the command (PDOs, SYNC, heartbeat).
    virtual RigResult write(const RigCommand& command) = 0;
    virtual RigResult deactivate() = 0;
    virtual std::string lastError() const = 0;
    /// Real-time: the loop calls this after write() each cycle to publish bus counters with the
    /// snapshot. Must not allocate or block. Default: nothing to report.
    virtual void fillDiagnostics(RigDiagnostics& out) { (void)out; }
};

} // namespace ns
