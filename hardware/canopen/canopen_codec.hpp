#pragma once
// Wire encodings of the CANopen subset in CAN_PROTOCOL.md (CiA 301 + CiA 402), shared by the
// console's manager side and the simulated nodes. Pure functions on CanFrame; no allocation.
// Decoders return false (and touch nothing) for frames of the wrong length or kind: the caller
// counts those as malformed, never trusts them.
#include "hardware/can/can_frame.hpp"

#include <cstdint>

namespace ns::canopen {

using can::CanFrame;

// Function codes (COB-ID = function + node id).
constexpr std::uint32_t kNmtCobId = 0x000;
constexpr std::uint32_t kSyncCobId = 0x080;
constexpr std::uint32_t kEmcyBase = 0x080;
constexpr std::uint32_t kTpdo1Base = 0x180;
constexpr std::uint32_t kRpdo1Base = 0x200;
constexpr std::uint32_t kSdoTxBase = 0x580; ///< server -> client (node answers)
constexpr std::uint32_t kSdoRxBase = 0x600; ///< client -> server (console asks)
constexpr std::uint32_t kHeartbeatBase = 0x700;

enum class NmtCommand : std::uint8_t {
    Start = 0x01,
    Stop = 0x02,
    EnterPreOperational = 0x80,
    ResetNode = 0x81,
    ResetCommunication = 0x82
};
/// Heartbeat / boot-up state byte.
enum class NmtWireState : std::uint8_t { BootUp = 0x00, Stopped = 0x04, Operational = 0x05, PreOperational = 0x7F };
const char* toString(NmtWireState s);

CanFrame encodeNmt(NmtCommand cmd, std::uint8_t nodeId); ///< nodeId 0 = all nodes
bool decodeNmt(const CanFrame& f, NmtCommand& cmd, std::uint8_t& nodeId);

CanFrame encodeSync();
CanFrame encodeHeartbeat(std::uint8_t nodeId, NmtWireState state);
bool decodeHeartbeat(const CanFrame& f, std::uint8_t& nodeId, NmtWireState& state);

struct Emcy {
    std::uint16_t errorCode = 0;    ///< 0x0000 = error reset / no error
    std::uint8_t errorRegister = 0; ///< object 0x1001
    std::uint8_t vendor[5] = {};
};
CanFrame encodeEmcy(std::uint8_t nodeId, const Emcy& e);
bool decodeEmcy(const CanFrame& f, std::uint8_t& nodeId, Emcy& e);
/// Words for an EMCY error code class (CiA 301 table 21 / CiA 402 codes used here).
const char* describeEmcy(std::uint16_t errorCode);

// SDO expedited transfer (CiA 301 7.2.4.3).
enum class SdoKind : std::uint8_t {
    InitiateDownload, ///< client -> server, with 1..4 data bytes
    DownloadResponse, ///< server -> client
    InitiateUpload,   ///< client -> server
    UploadResponse,   ///< server -> client, expedited with 1..4 data bytes
    Abort             ///< either direction, data = abort code
};
struct Sdo {
    SdoKind kind = SdoKind::Abort;
    std::uint16_t index = 0;
    std::uint8_t subIndex = 0;
    std::uint32_t data = 0; ///< value (little-endian on the wire) or abort code
    std::uint8_t size = 4;  ///< 1..4 bytes for expedited data
};
CanFrame encodeSdoRequest(std::uint8_t nodeId, const Sdo& s);  ///< on 0x600 + id
CanFrame encodeSdoResponse(std::uint8_t nodeId, const Sdo& s); ///< on 0x580 + id
/// Decodes an 8-byte SDO frame (either direction); false for a malformed one.
bool decodeSdo(const CanFrame& f, Sdo& s);
/// Words for an SDO abort code (CiA 301 table 22).
const char* describeSdoAbort(std::uint32_t code);

// Fixed PDO mapping of CAN_PROTOCOL.md (6 bytes each, little-endian).
struct CspCommand {
    std::uint16_t controlword = 0;
    std::int32_t targetPosition = 0;
};
struct CstCommand {
    std::uint16_t controlword = 0;
    std::int16_t targetTorquePerMille = 0;
};
struct DriveFeedback {
    std::uint16_t statusword = 0;
    std::int32_t positionActual = 0;
};
struct ForceSample {
    std::int32_t forceMilliNewton = 0;
    std::uint16_t status = 0;
};

CanFrame encodeCspRpdo(std::uint8_t nodeId, const CspCommand& c);
CanFrame encodeCstRpdo(std::uint8_t nodeId, const CstCommand& c);
bool decodeCspRpdo(const CanFrame& f, CspCommand& c);
bool decodeCstRpdo(const CanFrame& f, CstCommand& c);
CanFrame encodeDriveTpdo(std::uint8_t nodeId, const DriveFeedback& fb);
bool decodeDriveTpdo(const CanFrame& f, DriveFeedback& fb);
CanFrame encodeForceTpdo(std::uint8_t nodeId, const ForceSample& s);
bool decodeForceTpdo(const CanFrame& f, ForceSample& s);

constexpr std::uint16_t kForceOverloadBit = 0x0001;
constexpr std::uint16_t kForceFaultBit = 0x0002;
constexpr std::uint8_t forceCounter(std::uint16_t status)
{
    return static_cast<std::uint8_t>(status >> 8);
}

// CiA 402 controlword commands and statusword decoding.
namespace cw {
constexpr std::uint16_t kShutdown = 0x0006;
constexpr std::uint16_t kSwitchOn = 0x0007;
constexpr std::uint16_t kEnableOperation = 0x000F;
constexpr std::uint16_t kDisableVoltage = 0x0000;
constexpr std::uint16_t kQuickStop = 0x0002;
constexpr std::uint16_t kFaultResetBit = 0x0080;
} // namespace cw

enum class Cia402State : std::uint8_t {
    NotReadyToSwitchOn,
    SwitchOnDisabled,
    ReadyToSwitchOn,
    SwitchedOn,
    OperationEnabled,
    QuickStopActive,
    FaultReactionActive,
    Fault,
    Unknown
};
Cia402State decodeStatusword(std::uint16_t statusword);
/// A statusword a drive in that state reports (the canonical bit pattern, for the simulator).
std::uint16_t statuswordFor(Cia402State s);
const char* toString(Cia402State s);

// Object dictionary indices used at boot.
namespace od {
constexpr std::uint16_t kDeviceType = 0x1000;
constexpr std::uint16_t kErrorRegister = 0x1001;
constexpr std::uint16_t kCommCyclePeriod = 0x1006;
constexpr std::uint16_t kConsumerHeartbeat = 0x1016;
constexpr std::uint16_t kProducerHeartbeat = 0x1017;
constexpr std::uint16_t kAbortConnection = 0x6007;
constexpr std::uint16_t kControlword = 0x6040;
constexpr std::uint16_t kStatusword = 0x6041;
constexpr std::uint16_t kModesOfOperation = 0x6060;
constexpr std::uint16_t kPositionActual = 0x6064;
constexpr std::uint16_t kTargetTorque = 0x6071;
constexpr std::uint16_t kTargetPosition = 0x607A;
constexpr std::uint16_t kSoftwarePositionLimit = 0x607D; ///< sub 1 min, sub 2 max (counts)
constexpr std::uint16_t kMaxProfileVelocity = 0x607F;
constexpr std::uint16_t kFollowingErrorWindow = 0x6065;
constexpr std::uint16_t kQuickStopOption = 0x605A;
} // namespace od
constexpr std::int8_t kModeCsp = 8;
constexpr std::int8_t kModeCst = 10;
constexpr std::uint16_t kAbortConnectionQuickStop = 3; ///< 0x6007 value: quick stop on heartbeat loss
constexpr std::uint16_t kQuickStopOptionDisable = 2;   ///< 0x605A value: quick stop ramp, then switch-on-disabled

} // namespace ns::canopen
