#include "hardware/canopen/sdo_client.hpp"

namespace ns::canopen {

const char* toString(SdoStatus s)
{
    switch (s) {
    case SdoStatus::Idle: return "idle";
    case SdoStatus::Pending: return "pending";
    case SdoStatus::Done: return "done";
    case SdoStatus::Aborted: return "aborted";
    case SdoStatus::TimedOut: return "timed-out";
    case SdoStatus::SendFailed: return "send-failed";
    }
    return "unknown";
}

bool SdoClient::start(can::CanTransport& bus, const Sdo& request, std::int64_t nowNs, std::int64_t timeoutNs)
{
    if (status_ == SdoStatus::Pending) return false;
    upload_ = request.kind == SdoKind::InitiateUpload;
    index_ = request.index;
    sub_ = request.subIndex;
    value_ = upload_ ? 0 : request.data;
    size_ = upload_ ? 0 : request.size;
    abortCode_ = 0;
    abortedByServer_ = false;
    deadlineNs_ = nowNs + timeoutNs;
    ++transfers_;
    if (bus.send(encodeSdoRequest(nodeId_, request)) != can::SendResult::Ok) {
        status_ = SdoStatus::SendFailed;
        return false;
    }
    status_ = SdoStatus::Pending;
    return true;
}

bool SdoClient::startUpload(can::CanTransport& bus, std::uint16_t index, std::uint8_t sub, std::int64_t nowNs,
                            std::int64_t timeoutNs)
{
    Sdo s;
    s.kind = SdoKind::InitiateUpload;
    s.index = index;
    s.subIndex = sub;
    s.data = 0;
    return start(bus, s, nowNs, timeoutNs);
}

bool SdoClient::startDownload(can::CanTransport& bus, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                              std::uint8_t size, std::int64_t nowNs, std::int64_t timeoutNs)
{
    Sdo s;
    s.kind = SdoKind::InitiateDownload;
    s.index = index;
    s.subIndex = sub;
    s.size = size < 1 ? 1 : (size > 4 ? 4 : size);
    s.data = s.size < 4 ? (value & ((1u << (8 * s.size)) - 1u)) : value;
    return start(bus, s, nowNs, timeoutNs);
}

void SdoClient::abortTowardsServer(can::CanTransport& bus, std::uint32_t code)
{
    Sdo a;
    a.kind = SdoKind::Abort;
    a.index = index_;
    a.subIndex = sub_;
    a.data = code;
    (void)bus.send(encodeSdoRequest(nodeId_, a));
}

SdoClient::Accept SdoClient::handleResponse(can::CanTransport& bus, std::uint32_t cobId, const Sdo& sdo)
{
    if (cobId != kSdoTxBase + nodeId_) return Accept::NotMine;
    if (status_ != SdoStatus::Pending || sdo.index != index_ || sdo.subIndex != sub_) return Accept::Unexpected;
    switch (sdo.kind) {
    case SdoKind::Abort:
        status_ = SdoStatus::Aborted;
        abortCode_ = sdo.data;
        abortedByServer_ = true;
        return Accept::Consumed;
    case SdoKind::UploadResponse:
        if (upload_) {
            value_ = sdo.data;
            size_ = sdo.size;
            status_ = SdoStatus::Done;
            return Accept::Consumed;
        }
        break;
    case SdoKind::DownloadResponse:
        if (!upload_) {
            status_ = SdoStatus::Done;
            return Accept::Consumed;
        }
        break;
    default: break;
    }
    // The right object but the wrong answer: a protocol error, abort it on both sides.
    abortTowardsServer(bus, kSdoAbortCommandSpecifier);
    status_ = SdoStatus::Aborted;
    abortCode_ = kSdoAbortCommandSpecifier;
    abortedByServer_ = false;
    return Accept::Consumed;
}

SdoStatus SdoClient::poll(can::CanTransport& bus, std::int64_t nowNs)
{
    if (status_ == SdoStatus::Pending && nowNs >= deadlineNs_) {
        abortTowardsServer(bus, kSdoAbortTimeout);
        status_ = SdoStatus::TimedOut;
        abortCode_ = kSdoAbortTimeout;
    }
    return status_;
}

} // namespace ns::canopen
