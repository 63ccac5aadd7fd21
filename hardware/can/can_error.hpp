#pragma once
// Decoding of SocketCAN error frames (linux/can/error.h semantics) into named conditions,
// a text for the operator, and the bus state the transport reports.
//
// An error frame is a CanFrame with error = true; its id holds the CAN_ERR_* class bits and
// its 8 data bytes the details: data[0] the bit where arbitration was lost, data[1] controller
// problems, data[2] protocol violation type, data[3] its location in the frame, data[4] the
// transceiver status, data[6]/data[7] the TX/RX error counters (valid with CAN_ERR_CNT).
#include "hardware/can/can_frame.hpp"
#include "hardware/can/transport.hpp"

#include <cstdint>
#include <string>

namespace ns::can {

/// Error classes (CanFrame::id of an error frame), values of linux/can/error.h.
namespace err {
constexpr std::uint32_t kTxTimeout = 0x001;
constexpr std::uint32_t kLostArbitration = 0x002;
constexpr std::uint32_t kController = 0x004;
constexpr std::uint32_t kProtocol = 0x008;
constexpr std::uint32_t kTransceiver = 0x010;
constexpr std::uint32_t kNoAck = 0x020;
constexpr std::uint32_t kBusOff = 0x040;
constexpr std::uint32_t kBusError = 0x080;
constexpr std::uint32_t kRestarted = 0x100;
constexpr std::uint32_t kCounters = 0x200;
constexpr std::uint32_t kAllClasses = 0x3FF;
/// SocketCAN's CAN_ERR_FLAG: marks an error frame in a raw can_id (and in candump's text).
constexpr std::uint32_t kErrorFlag = 0x20000000;
/// Classes a transport always listens to so that it can track the bus state.
constexpr std::uint32_t kStateClasses = kController | kBusOff | kRestarted | kCounters;
} // namespace err

/// data[1] controller problem bits.
struct ControllerProblems {
    bool rxOverflow = false;
    bool txOverflow = false;
    bool rxWarning = false;
    bool txWarning = false;
    bool rxPassive = false;
    bool txPassive = false;
    bool backToActive = false; ///< CAN_ERR_CRTL_ACTIVE: recovered to error-active
    std::uint8_t raw = 0;
};

/// data[2] protocol violation type bits and data[3] location.
struct ProtocolViolation {
    bool singleBit = false;
    bool form = false;
    bool stuff = false;
    bool dominantBit = false;  ///< unable to send a dominant bit (BIT0)
    bool recessiveBit = false; ///< unable to send a recessive bit (BIT1)
    bool overload = false;
    bool activeErrorAnnouncement = false;
    bool onTransmission = false; ///< the error occurred while this node was transmitting
    std::uint8_t type = 0;       ///< raw data[2]
    std::uint8_t location = 0;   ///< raw data[3] (CAN_ERR_PROT_LOC_*)
};

struct CanErrorInfo {
    std::uint32_t classes = 0; ///< CAN_ERR_* class bits
    bool txTimeout = false;
    bool lostArbitration = false;
    int lostArbitrationBit = -1; ///< bit position from data[0], -1 when unspecified (0)
    bool controllerProblem = false;
    ControllerProblems controller;
    bool protocolViolation = false;
    ProtocolViolation protocol;
    bool transceiverProblem = false;
    std::uint8_t transceiverStatus = 0; ///< raw data[4] (CAN_ERR_TRX_*)
    bool noAck = false;
    bool busOff = false;
    bool busError = false;
    bool restarted = false;
    bool countersValid = false; ///< CAN_ERR_CNT: data[6] / data[7] hold the counters
    std::uint8_t txErrorCount = 0;
    std::uint8_t rxErrorCount = 0;
    // The state these conditions imply (most severe wins).
    bool errorWarning = false;
    bool errorPassive = false;
};

/// Decodes an error frame; a frame without `error` decodes to all-false (classes 0).
/// Real-time safe: no allocation.
CanErrorInfo decodeErrorFrame(const CanFrame& frame);

/// One line describing the error for logs and the diagnostics panel, e.g.
/// "bus-off; controller: TX error-passive; counters TX 131 RX 0".
std::string describeError(const CanErrorInfo& info);

/// Name of a CAN_ERR_PROT_LOC_* location ("ACK slot", "CRC sequence", ...), "unspecified" for 0.
const char* protocolLocationName(std::uint8_t location);
/// Text of a CAN_ERR_TRX_* transceiver status ("CANH short to GND", ...).
const char* transceiverStatusName(std::uint8_t status);

/// The bus state an error frame moves a controller to, given the state before it: bus-off and
/// restarts are explicit; warning / passive / back-to-active come from data[1] and, when valid,
/// from the error counters (96 = warning, 128 = passive).
BusState nextBusState(BusState before, const CanErrorInfo& info);

/// Applies a received error frame to transport statistics (errorFrames, busOffEvents, state).
/// Real-time safe.
void applyErrorFrame(TransportStats& stats, const CanErrorInfo& info);

/// Builds an error frame (len 8) from class bits and the 8 detail bytes (simulated faults, tests).
CanFrame makeErrorFrame(std::uint32_t classes, std::array<std::uint8_t, 8> data = {});

} // namespace ns::can
