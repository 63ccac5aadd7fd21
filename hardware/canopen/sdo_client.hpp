#pragma once
// SDO client (CiA 301 expedited transfers only): one transfer at a time with one server.
// Non-blocking: start a transfer, offer the frames received on 0x580 + node, poll for the
// timeout. On timeout the client aborts the transfer towards the server (0x05040000), as the
// protocol asks. No allocation; safe to poll from any loop.
#include "hardware/can/transport.hpp"
#include "hardware/canopen/canopen_codec.hpp"

#include <cstdint>

namespace ns::canopen {

enum class SdoStatus : std::uint8_t {
    Idle,      ///< nothing started (or reset)
    Pending,   ///< request sent, waiting for the answer
    Done,      ///< answered: value() holds the uploaded value
    Aborted,   ///< the server (or this client, on a protocol error) aborted: abortCode()
    TimedOut,  ///< no answer within the timeout
    SendFailed ///< the request could not be queued on the transport
};
const char* toString(SdoStatus s);

class SdoClient {
public:
    explicit SdoClient(std::uint8_t nodeId = 0) : nodeId_(nodeId) {}
    void setNode(std::uint8_t nodeId) { nodeId_ = nodeId; }
    std::uint8_t nodeId() const { return nodeId_; }

    /// Starts reading index:sub. False when a transfer is pending or the send failed.
    bool startUpload(can::CanTransport& bus, std::uint16_t index, std::uint8_t sub, std::int64_t nowNs,
                     std::int64_t timeoutNs);
    /// Starts writing `size` (1..4) bytes of value to index:sub. False when busy or the send failed.
    bool startDownload(can::CanTransport& bus, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                       std::uint8_t size, std::int64_t nowNs, std::int64_t timeoutNs);

    enum class Accept : std::uint8_t {
        NotMine,   ///< not on this node's response COB-ID
        Consumed,  ///< answered (or aborted) the pending transfer
        Unexpected ///< an SDO on our COB-ID that answers nothing pending (the caller counts it)
    };
    /// Offers a decoded SDO frame from 0x580 + node. A response of the wrong kind for the pending
    /// request aborts the transfer with 0x05040001 (sent to the server).
    Accept handleResponse(can::CanTransport& bus, std::uint32_t cobId, const Sdo& sdo);

    /// Checks the timeout; returns the status after the check.
    SdoStatus poll(can::CanTransport& bus, std::int64_t nowNs);

    SdoStatus status() const { return status_; }
    bool busy() const { return status_ == SdoStatus::Pending; }
    /// Back to Idle; the result of the last transfer is kept until the next start.
    void reset() { status_ = SdoStatus::Idle; }

    std::uint32_t value() const { return value_; }   ///< uploaded value (Done after an upload)
    std::uint8_t valueSize() const { return size_; } ///< bytes the server indicated
    std::uint32_t abortCode() const { return abortCode_; }
    bool abortedByServer() const { return abortedByServer_; }
    std::uint16_t index() const { return index_; }
    std::uint8_t subIndex() const { return sub_; }
    bool isUpload() const { return upload_; }
    std::uint64_t transfers() const { return transfers_; }

private:
    bool start(can::CanTransport& bus, const Sdo& request, std::int64_t nowNs, std::int64_t timeoutNs);
    void abortTowardsServer(can::CanTransport& bus, std::uint32_t code);

    std::uint8_t nodeId_ = 0;
    SdoStatus status_ = SdoStatus::Idle;
    bool upload_ = false;
    std::uint16_t index_ = 0;
    std::uint8_t sub_ = 0;
    std::uint32_t value_ = 0;
    std::uint8_t size_ = 0;
    std::uint32_t abortCode_ = 0;
    bool abortedByServer_ = false;
    std::int64_t deadlineNs_ = 0;
    std::uint64_t transfers_ = 0;
};

constexpr std::uint32_t kSdoAbortTimeout = 0x05040000;
constexpr std::uint32_t kSdoAbortCommandSpecifier = 0x05040001;
constexpr std::uint32_t kSdoAbortNoObject = 0x06020000;
constexpr std::uint32_t kSdoAbortNoSubIndex = 0x06090011;
constexpr std::uint32_t kSdoAbortReadOnly = 0x06010002;
constexpr std::uint32_t kSdoAbortWriteOnly = 0x06010001;
constexpr std::uint32_t kSdoAbortLength = 0x06070010;
constexpr std::uint32_t kSdoAbortInvalidValue = 0x06090030;
constexpr std::uint32_t kSdoAbortValueTooHigh = 0x06090031;
constexpr std::uint32_t kSdoAbortValueTooLow = 0x06090032;
constexpr std::uint32_t kSdoAbortDeviceState = 0x08000022;

} // namespace ns::canopen
