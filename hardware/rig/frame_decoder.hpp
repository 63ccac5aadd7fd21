#pragma once
// The meaning of one frame on the rig's buses, in words, from the CANopen codec and the RigLayout:
// NMT commands, SYNC, EMCY (error code, its class in words, error register), heartbeats with
// the NMT state, SDO requests and answers (object, value, abort code in words), and each node's
// TPDO / RPDO with the physical values (statusword state, position in mm or deg, torque in
// N m, force in N). Frames the codec refuses are reported as malformed. Edge code (the
// diagnostics display, offline trace tools): it allocates the text.
#include "hardware/can/can_frame.hpp"
#include "hardware/rig/rig_layout.hpp"

#include <string>

namespace ns::rig {

enum class FrameKind : std::uint8_t {
    Nmt,
    Sync,
    Emcy,
    Tpdo,
    Rpdo,
    SdoRequest,  ///< 0x600 + id, console -> node
    SdoResponse, ///< 0x580 + id, node -> console
    Heartbeat,
    ErrorFrame,
    Unknown
};
const char* toString(FrameKind k);

struct DecodedFrame {
    FrameKind kind = FrameKind::Unknown;
    RigNode node = RigNode::Count; ///< the layout's node the frame belongs to (Count: none / console)
    std::uint8_t nodeId = 0;       ///< CANopen node id from the COB-ID (0 where none)
    bool malformed = false;        ///< the codec refused it (wrong length, bad command, ...)
    std::string what;              ///< short: "TPDO1 leg1", "heartbeat console", "SYNC"
    std::string meaning;           ///< the decoded content: "operation enabled, 12.345 mm"
};

/// Decodes a frame seen on layout.buses[bus] (any bus index is accepted; the node is looked up
/// on that bus first, then by id on any bus).
DecodedFrame decodeFrame(const RigLayout& layout, int bus, const can::CanFrame& frame);

} // namespace ns::rig
