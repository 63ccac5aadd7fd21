#include "hardware/sim/sim_node.hpp"

#include "hardware/canopen/sdo_client.hpp"

namespace ns::sim {

using namespace ns::canopen;

SimNode::SimNode(std::string name, std::uint8_t id, std::uint32_t deviceType) : name_(std::move(name)), id_(id)
{
    od_.add(od::kDeviceType, 0, 4, OdAccess::ReadOnly, deviceType);
    od_.add(od::kErrorRegister, 0, 1, OdAccess::ReadOnly, 0);
    od_.add(od::kCommCyclePeriod, 0, 4, OdAccess::ReadWrite, 0, false, true);
    od_.add(od::kConsumerHeartbeat, 0, 1, OdAccess::ReadOnly, 1);
    od_.add(od::kConsumerHeartbeat, 1, 4, OdAccess::ReadWrite, 0, false, true);
    od_.add(od::kProducerHeartbeat, 0, 2, OdAccess::ReadWrite, 0, false, true);
}

bool SimNode::send(can::CanFrame f)
{
    if (!out_ || faults_.powerOff) return false;
    return out_->send(f) == can::SendResult::Ok;
}

bool SimNode::sendPdo(can::CanFrame f)
{
    if (faults_.pdoSilent) return false;
    if (fd_) {
        f.fd = true;
        f.brs = true;
    }
    return send(f);
}

void SimNode::sendEmcy(std::uint16_t code, std::uint8_t errorRegister)
{
    od_.set(od::kErrorRegister, 0, errorRegister);
    lastEmcy_ = code;
    if (nmt_ == NmtWireState::Stopped) return; // EMCY is not sent in Stopped
    Emcy e;
    e.errorCode = code;
    e.errorRegister = errorRegister;
    if (send(encodeEmcy(id_, e))) ++emcySent_;
}

void SimNode::bootUp(std::int64_t nowNs)
{
    nmt_ = NmtWireState::PreOperational;
    heartbeatPeriodMs_ = static_cast<std::uint16_t>(od_.get(od::kProducerHeartbeat));
    nextHeartbeatNs_ = nowNs + static_cast<std::int64_t>(heartbeatPeriodMs_) * 1'000'000;
    consoleSeen_ = false;
    consoleLost_ = false;
    send(encodeHeartbeat(id_, NmtWireState::BootUp));
}

void SimNode::powerOn(std::int64_t nowNs)
{
    od_.resetAll();
    onResetApplication();
    bootUp(nowNs);
}

void SimNode::handleFrame(const can::CanFrame& f, std::int64_t nowNs)
{
    if (faults_.powerOff || f.error || f.rtr || f.extended) return;
    if (f.id == kNmtCobId) {
        NmtCommand cmd{};
        std::uint8_t target = 0;
        if (!decodeNmt(f, cmd, target) || (target != 0 && target != id_)) return;
        const bool wasOperational = operational();
        switch (cmd) {
        case NmtCommand::Start: nmt_ = NmtWireState::Operational; break;
        case NmtCommand::Stop: nmt_ = NmtWireState::Stopped; break;
        case NmtCommand::EnterPreOperational: nmt_ = NmtWireState::PreOperational; break;
        case NmtCommand::ResetNode:
            od_.resetAll();
            onResetApplication();
            bootUp(nowNs);
            break;
        case NmtCommand::ResetCommunication:
            od_.resetCommunication();
            bootUp(nowNs);
            break;
        }
        if (wasOperational && !operational()) onLeftOperational();
        return;
    }
    if (f.id == syncCobId_) {
        if (operational() && f.len == 0) {
            ++syncs_;
            onSync(nowNs);
        }
        return;
    }
    if (f.id == kSdoRxBase + id_) {
        if (nmt_ == NmtWireState::PreOperational || nmt_ == NmtWireState::Operational) handleSdo(f);
        return;
    }
    if (f.id == kRpdo1Base + id_) {
        if (operational()) onRpdo(f);
        return;
    }
    std::uint8_t producer = 0;
    NmtWireState state{};
    if (decodeHeartbeat(f, producer, state)) {
        const std::uint32_t consumer = od_.get(od::kConsumerHeartbeat, 1);
        const auto watched = static_cast<std::uint8_t>((consumer >> 16) & 0x7F);
        if ((consumer & 0xFFFF) != 0 && producer == watched) {
            consoleSeen_ = true;
            consoleLost_ = false;
            consoleLastNs_ = nowNs;
        }
    }
}

void SimNode::handleSdo(const can::CanFrame& f)
{
    Sdo req;
    if (!decodeSdo(f, req)) {
        // Not a request this server understands: abort with "command specifier not valid".
        Sdo a;
        a.kind = SdoKind::Abort;
        a.index = static_cast<std::uint16_t>(f.data[1] | (f.data[2] << 8));
        a.subIndex = f.data[3];
        a.data = kSdoAbortCommandSpecifier;
        if (f.len == 8 && send(encodeSdoResponse(id_, a))) ++sdoAborts_;
        return;
    }
    if (req.kind == SdoKind::Abort) return; // the client gave up; nothing is pending on our side
    ++sdoRequests_;
    if (faults_.sdoSilent || req.index == faults_.sdoIgnoreIndex) return;
    Sdo resp;
    resp.index = req.index;
    resp.subIndex = req.subIndex;
    std::uint32_t abort = 0;
    if (req.kind == SdoKind::InitiateUpload) {
        std::uint32_t v = 0;
        std::uint8_t size = 4;
        abort = od_.read(req.index, req.subIndex, v, size);
        if (!abort) {
            resp.kind = SdoKind::UploadResponse;
            resp.data = v;
            resp.size = size;
        }
    } else if (req.kind == SdoKind::InitiateDownload) {
        // Ask the dictionary first (existence, access, length, range), then the device.
        std::uint32_t before = 0;
        std::uint8_t size = 0;
        const bool readable = od_.read(req.index, req.subIndex, before, size) == 0;
        abort = od_.write(req.index, req.subIndex, req.data, req.size);
        if (!abort) {
            abort = vetoWrite(req.index, req.subIndex, req.data);
            if (abort && readable) od_.set(req.index, req.subIndex, before);
        }
        if (!abort) {
            resp.kind = SdoKind::DownloadResponse;
            if (req.index == od::kProducerHeartbeat) {
                heartbeatPeriodMs_ = static_cast<std::uint16_t>(od_.get(od::kProducerHeartbeat));
                nextHeartbeatNs_ = 0; // restart the producer: first heartbeat at the next poll
            }
            if (req.index == od::kConsumerHeartbeat) {
                consoleSeen_ = false;
                consoleLost_ = false;
            }
            onWritten(req.index, req.subIndex);
        }
    } else {
        abort = kSdoAbortCommandSpecifier;
    }
    if (abort) {
        resp.kind = SdoKind::Abort;
        resp.data = abort;
        ++sdoAborts_;
    }
    send(encodeSdoResponse(id_, resp));
}

void SimNode::poll(std::int64_t nowNs)
{
    if (faults_.powerOff) return;
    if (heartbeatPeriodMs_ != 0) {
        const std::int64_t period = static_cast<std::int64_t>(heartbeatPeriodMs_) * 1'000'000;
        if (nextHeartbeatNs_ == 0) nextHeartbeatNs_ = nowNs;
        if (nowNs >= nextHeartbeatNs_) {
            nextHeartbeatNs_ += period;
            if (nextHeartbeatNs_ <= nowNs) nextHeartbeatNs_ = nowNs + period;
            if (!faults_.heartbeatSilent && send(encodeHeartbeat(id_, nmt_))) ++heartbeatsSent_;
        }
    }
    const std::uint32_t consumer = od_.get(od::kConsumerHeartbeat, 1);
    const std::int64_t timeoutNs = static_cast<std::int64_t>(consumer & 0xFFFF) * 1'000'000;
    if (timeoutNs > 0 && consoleSeen_ && !consoleLost_ && nowNs - consoleLastNs_ > timeoutNs) {
        consoleLost_ = true;
        sendEmcy(0x8130, 0x11); // heartbeat error; error register: generic + communication
        onConsoleHeartbeatLost(nowNs);
    }
}

} // namespace ns::sim
