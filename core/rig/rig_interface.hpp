#pragma once
// The hardware boundary the control loop drives (in the spirit of ros2_control):
// configure -> activate -> { read, write }* -> deactivate. Implemented once, over CANopen
// (hardware/rig/canopen_rig), whatever the transport. read/write are real-time safe.
#include "core/rig/rig_diagnostics.hpp"
#include "core/rig/rig_types.hpp"

#include <algorithm>
#include <cstddef>
#include <cstring>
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
    /// Real-time: lastError() copied into out (truncated, NUL-terminated), for the loop to name
    /// a failed read/write in the fault it raises; returns the length written. The default
    /// goes through lastError() (which may allocate): implementations override it without.
    virtual std::size_t lastErrorText(char* out, std::size_t size) const
    {
        if (size == 0) return 0;
        const std::string e = lastError();
        const std::size_t n = std::min(e.size(), size - 1);
        std::memcpy(out, e.data(), n);
        out[n] = '\0';
        return n;
    }
    /// Real-time: the loop calls this after write() each cycle to publish bus counters with the
    /// snapshot. Must not allocate or block. Default: nothing to report.
    virtual void fillDiagnostics(RigDiagnostics& out) { (void)out; }
};

} // namespace ns
