#include "hardware/canopen/boot_sequence.hpp"

#include <cstdio>

namespace ns::canopen {

namespace {
std::string hex(std::uint32_t v, int width)
{
    char buf[24];
    std::snprintf(buf, sizeof buf, "0x%0*X", width, v);
    return buf;
}
std::string ms(std::int64_t ns)
{
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g ms", static_cast<double>(ns) * 1e-6);
    return buf;
}
} // namespace

const char* toString(BootPhase p)
{
    switch (p) {
    case BootPhase::Idle: return "idle";
    case BootPhase::WaitBootUp: return "waiting-for-boot-up";
    case BootPhase::Configure: return "configuring";
    case BootPhase::WaitOperational: return "starting";
    case BootPhase::Done: return "done";
    case BootPhase::Failed: return "failed";
    }
    return "unknown";
}

BootSequence::BootSequence(CanopenManager& manager, std::vector<std::vector<SdoStep>> plans, BootOptions options)
    : manager_(manager), plans_(std::move(plans)), options_(options)
{
    plans_.resize(manager_.nodeCount());
    nextStep_.assign(manager_.nodeCount(), 0);
}

void BootSequence::start(std::int64_t nowNs)
{
    attempts_ = 0;
    attemptError_.clear();
    error_.clear();
    beginAttempt(nowNs);
}

void BootSequence::beginAttempt(std::int64_t nowNs)
{
    ++attempts_;
    for (std::size_t i = 0; i < manager_.nodeCount(); ++i)
        manager_.node(i).sdo.reset();
    manager_.markBootUpsUnseen();
    manager_.sendNmt(NmtCommand::ResetCommunication, -1, nowNs);
    deadlineNs_ = nowNs + options_.bootTimeoutNs;
    phase_ = BootPhase::WaitBootUp;
}

void BootSequence::failAttempt(std::int64_t nowNs, std::string reason)
{
    attemptError_ = std::move(reason);
    if (attempts_ <= options_.retries) {
        beginAttempt(nowNs);
        return;
    }
    // Leave the network quiet and safe: pre-operational nodes send no PDOs.
    manager_.sendNmt(NmtCommand::EnterPreOperational, -1, nowNs);
    phase_ = BootPhase::Failed;
    error_ = "boot failed after " + std::to_string(attempts_) + (attempts_ == 1 ? " attempt: " : " attempts: ") +
             attemptError_;
}

std::string BootSequence::describeStep(std::size_t node, const SdoStep& s) const
{
    std::string what = hex(s.index, 4) + ":" + hex(s.subIndex, 2).substr(2);
    if (s.what && *s.what) what += std::string(" (") + s.what + ")";
    (void)node;
    return what;
}

bool BootSequence::startStep(std::size_t i, std::int64_t nowNs)
{
    const SdoStep& s = plans_[i][nextStep_[i]];
    auto& bus = manager_.busOf(i);
    auto& sdo = manager_.node(i).sdo;
    if (s.op == SdoStep::Op::Write)
        return sdo.startDownload(bus, s.index, s.subIndex, s.value, s.size, nowNs, options_.sdoTimeoutNs);
    return sdo.startUpload(bus, s.index, s.subIndex, nowNs, options_.sdoTimeoutNs);
}

bool BootSequence::stepConfigure(std::int64_t nowNs)
{
    bool allDone = true;
    for (std::size_t i = 0; i < manager_.nodeCount(); ++i) {
        auto& plan = plans_[i];
        auto& sdo = manager_.node(i).sdo;
        while (nextStep_[i] < plan.size()) {
            const SdoStep& s = plan[nextStep_[i]];
            const SdoStatus st = sdo.status();
            if (st == SdoStatus::Idle) {
                if (!startStep(i, nowNs)) {
                    failAttempt(nowNs, manager_.describeNode(i) + ": could not send SDO " + describeStep(i, s) +
                                           " (transmit queue full or bus-off)");
                    return false;
                }
                break;
            }
            if (st == SdoStatus::Pending) break;
            if (st == SdoStatus::TimedOut) {
                failAttempt(nowNs, manager_.describeNode(i) + " did not answer SDO " + describeStep(i, s) + " within " +
                                       ms(options_.sdoTimeoutNs));
                return false;
            }
            if (st == SdoStatus::Aborted) {
                const std::uint32_t code = sdo.abortCode();
                failAttempt(nowNs, manager_.describeNode(i) +
                                       (sdo.abortedByServer() ? " refused " : " answered wrongly to ") +
                                       (s.op == SdoStep::Op::Write ? "SDO write " : "SDO read ") + describeStep(i, s) +
                                       (s.op == SdoStep::Op::Write ? " = " + std::to_string(s.value) : std::string()) +
                                       ": abort " + hex(code, 8) + " (" + describeSdoAbort(code) + ")");
                return false;
            }
            if (st == SdoStatus::SendFailed) {
                failAttempt(nowNs, manager_.describeNode(i) + ": could not send SDO " + describeStep(i, s));
                return false;
            }
            // Done.
            if (s.op == SdoStep::Op::VerifyEquals && sdo.value() != s.value) {
                failAttempt(nowNs, manager_.describeNode(i) + " reports " + describeStep(i, s) + " = " +
                                       hex(sdo.value(), 8) + ", expected " + hex(s.value, 8));
                return false;
            }
            sdo.reset();
            ++nextStep_[i];
        }
        if (nextStep_[i] < plan.size()) allDone = false;
    }
    return allDone;
}

BootPhase BootSequence::poll(std::int64_t nowNs)
{
    switch (phase_) {
    case BootPhase::Idle:
    case BootPhase::Done:
    case BootPhase::Failed: return phase_;
    case BootPhase::WaitBootUp: {
        std::size_t missing = manager_.nodeCount();
        for (std::size_t i = 0; i < manager_.nodeCount(); ++i) {
            if (!manager_.node(i).bootUpSeen) {
                missing = i;
                break;
            }
        }
        if (missing == manager_.nodeCount()) {
            nextStep_.assign(manager_.nodeCount(), 0);
            phase_ = BootPhase::Configure;
            return poll(nowNs);
        }
        if (nowNs >= deadlineNs_) {
            failAttempt(nowNs, manager_.describeNode(missing) + " did not send its boot-up message within " +
                                   ms(options_.bootTimeoutNs) + " of the reset communication");
        }
        return phase_;
    }
    case BootPhase::Configure:
        if (stepConfigure(nowNs)) {
            manager_.sendNmt(NmtCommand::Start, -1, nowNs);
            phase_ = BootPhase::WaitOperational;
            return phase_;
        }
        if (phase_ == BootPhase::Configure && nowNs >= deadlineNs_) {
            failAttempt(nowNs, "configuration did not finish within " + ms(options_.bootTimeoutNs));
        }
        return phase_;
    case BootPhase::WaitOperational: {
        std::size_t missing = manager_.nodeCount();
        for (std::size_t i = 0; i < manager_.nodeCount(); ++i) {
            const auto& n = manager_.node(i);
            const bool confirmed = n.heartbeat.alive(nowNs) && n.heartbeat.lastState() == NmtWireState::Operational &&
                                   n.heartbeat.lastNs() >= n.nmtCommandNs;
            if (!confirmed) {
                missing = i;
                break;
            }
        }
        if (missing == manager_.nodeCount()) {
            phase_ = BootPhase::Done;
            return phase_;
        }
        if (nowNs >= deadlineNs_) {
            const auto& n = manager_.node(missing);
            std::string why = n.heartbeat.alive(nowNs) ? std::string("its heartbeat reports ") +
                                                             toString(toNmtState(n.heartbeat.lastState()))
                                                       : std::string("no heartbeat");
            failAttempt(nowNs, manager_.describeNode(missing) + " did not become operational within " +
                                   ms(options_.bootTimeoutNs) + " (" + why + ")");
        }
        return phase_;
    }
    }
    return phase_;
}

} // namespace ns::canopen
