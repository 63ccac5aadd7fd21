#include "hardware/rig/canopen_rig.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <thread>

namespace ns::rig {
namespace {

using canopen::SdoStep;

std::int64_t toNs(double s)
{
    return static_cast<std::int64_t>(std::llround(s * 1e9));
}

std::int32_t toCounts(double value, double countsPerUnit)
{
    const double c = std::round(value * countsPerUnit);
    if (c >= static_cast<double>(std::numeric_limits<std::int32_t>::max()))
        return std::numeric_limits<std::int32_t>::max();
    if (c <= static_cast<double>(std::numeric_limits<std::int32_t>::min()))
        return std::numeric_limits<std::int32_t>::min();
    return static_cast<std::int32_t>(c);
}

std::int16_t toPerMille(double torque, double rated)
{
    const double p = std::round(torque / rated * 1000.0);
    if (p >= 32767.0) return 32767;
    if (p <= -32767.0) return -32767;
    return static_cast<std::int16_t>(p);
}

} // namespace

std::vector<canopen::NodeSpec> managerNodeSpecs(const RigLayout& l)
{
    std::vector<canopen::NodeSpec> specs;
    const auto timeout = toNs(l.heartbeatTimeoutFactor * l.nodeHeartbeatPeriod);
    for (const auto& n : l.nodes) {
        canopen::NodeSpec s;
        s.name = n.name;
        s.id = n.id;
        s.bus = n.bus;
        s.tpdo = n.kind == NodeKind::ForceSensor ? canopen::TpdoLayout::Force : canopen::TpdoLayout::Drive;
        s.heartbeatTimeoutNs = timeout;
        specs.push_back(std::move(s));
    }
    return specs;
}

namespace {

std::vector<std::vector<SdoStep>> bootPlans(const RigLayout& l)
{
    std::vector<std::vector<SdoStep>> plans;
    for (const auto& n : l.nodes)
        plans.push_back(bootPlan(l, n));
    return plans;
}

} // namespace

std::vector<SdoStep> bootPlan(const RigLayout& l, const NodeLayout& n)
{
    namespace od = canopen::od;
    using Op = SdoStep::Op;
    std::vector<SdoStep> p;
    p.push_back({Op::VerifyEquals, od::kDeviceType, 0, expectedDeviceType(n.kind), 4, "device type"});
    if (n.isDrive()) {
        p.push_back({Op::Write, od::kModesOfOperation, 0, static_cast<std::uint8_t>(n.modeOfOperation()), 1,
                     "modes of operation"});
    }
    if (n.isCsp() || n.kind == NodeKind::HandleCst) {
        p.push_back({Op::Write, od::kSoftwarePositionLimit, 1,
                     static_cast<std::uint32_t>(toCounts(n.positionMin, n.countsPerUnit)), 4,
                     "software position limit (min)"});
        p.push_back({Op::Write, od::kSoftwarePositionLimit, 2,
                     static_cast<std::uint32_t>(toCounts(n.positionMax, n.countsPerUnit)), 4,
                     "software position limit (max)"});
    }
    if (n.isCsp()) {
        p.push_back({Op::Write, od::kFollowingErrorWindow, 0,
                     static_cast<std::uint32_t>(toCounts(n.followingError, n.countsPerUnit)), 4,
                     "following error window"});
    }
    p.push_back({Op::Write, od::kProducerHeartbeat, 0,
                 static_cast<std::uint32_t>(std::lround(l.nodeHeartbeatPeriod * 1e3)), 2, "producer heartbeat time"});
    if (n.isDrive()) {
        const auto consumerMs =
            static_cast<std::uint32_t>(std::lround(l.heartbeatTimeoutFactor * l.consoleHeartbeatPeriod * 1e3));
        p.push_back({Op::Write, od::kConsumerHeartbeat, 1,
                     (static_cast<std::uint32_t>(l.consoleNodeId) << 16) | (consumerMs & 0xFFFF), 4,
                     "consumer heartbeat time of the console"});
        p.push_back({Op::Write, od::kAbortConnection, 0, canopen::kAbortConnectionQuickStop, 2,
                     "abort connection option code (quick stop)"});
        // After a quick stop the drive must end in Switch-on-disabled, so that no controlword but
        // an explicit bring-up (0x06, 0x07, 0x0F) moves it again (0x0F alone would resume it).
        p.push_back({Op::Write, od::kQuickStopOption, 0, canopen::kQuickStopOptionDisable, 2,
                     "quick stop option code (stop, then switch-on-disabled)"});
    }
    p.push_back({Op::Write, od::kCommCyclePeriod, 0, static_cast<std::uint32_t>(std::lround(l.period * 1e6)), 4,
                 "communication cycle period"});
    return p;
}

CanopenRig::CanopenRig(RigLayout layout, std::vector<can::CanTransport*> buses, const can::BusClock& clock,
                       CanopenRigOptions options)
    : layout_(std::move(layout)), clock_(clock), options_(std::move(options)),
      manager_(managerNodeSpecs(layout_), std::move(buses), layout_.consoleNodeId, toNs(layout_.consoleHeartbeatPeriod),
               layout_.syncCobId)
{
    canopen::BootOptions bo;
    bo.bootTimeoutNs = toNs(layout_.bootTimeout);
    bo.sdoTimeoutNs = toNs(layout_.sdoTimeout);
    bo.retries = layout_.bootRetries;
    boot_ = std::make_unique<canopen::BootSequence>(manager_, bootPlans(layout_), bo);
}

void CanopenRig::idle()
{
    if (options_.idle) {
        options_.idle();
        return;
    }
    std::this_thread::sleep_for(std::chrono::nanoseconds(toNs(layout_.period)));
}

void CanopenRig::startConfigure()
{
    configured_ = false;
    active_ = false;
    lastSyncNs_ = syncResumedNs_ = 0;
    manager_.restartHeartbeat();
    boot_->start(clock_.nowNs());
}

canopen::BootPhase CanopenRig::pollConfigure()
{
    const std::int64_t now = clock_.nowNs();
    manager_.processInput(now);
    manager_.produceHeartbeat(now);
    const auto phase = boot_->poll(now);
    if (phase == canopen::BootPhase::Done) configured_ = true;
    if (phase == canopen::BootPhase::Failed) lastError_ = boot_->error();
    return phase;
}

RigResult CanopenRig::configure()
{
    lastError_.clear();
    ioError_.store(nullptr, std::memory_order_relaxed);
    startConfigure();
    for (;;) {
        const auto phase = pollConfigure();
        if (phase == canopen::BootPhase::Done) return RigResult::Ok;
        if (phase == canopen::BootPhase::Failed) return RigResult::Error;
        idle();
    }
}

void CanopenRig::sendCommands(const RigCommand& c, bool holdTargets)
{
    for (std::size_t i = 0; i < kRigNodeCount; ++i) {
        const NodeLayout& n = layout_.nodes[i];
        if (!n.isDrive()) continue;
        auto& rt = manager_.node(i);
        const DriveRequest request = holdTargets ? DriveRequest::Enable : c.driveRequest[i];
        const std::uint16_t cw = rt.drive.controlword(request);
        can::CanFrame f;
        if (n.isCsp()) {
            double target =
                n.kind == NodeKind::NeedleCsp ? c.needleDepthTarget : c.legTarget[i - index(RigNode::SlaveLeg1)];
            std::int32_t counts = 0;
            if (holdTargets || !std::isfinite(target)) {
                if (!holdTargets) ++invalidCommands_;
                counts = rt.feedback.positionActual; // hold where the drive is
            } else {
                counts = toCounts(target, n.countsPerUnit);
            }
            f = canopen::encodeCspRpdo(n.id, {cw, counts});
        } else {
            double torque = 0;
            if (!holdTargets) {
                torque = n.kind == NodeKind::HandleCst ? c.handleForce * n.pinionRadius
                                                       : c.masterJointTorque[i - index(RigNode::MasterJoint1)];
                if (!std::isfinite(torque)) {
                    ++invalidCommands_;
                    torque = 0;
                }
            }
            f = canopen::encodeCstRpdo(n.id, {cw, toPerMille(torque, n.ratedTorque)});
        }
        if (layout_.buses[static_cast<std::size_t>(n.bus)].fd) {
            f.fd = true;
            f.brs = true;
        }
        manager_.send(n.bus, f);
    }
    manager_.sendSync();
    lastSyncNs_ = clock_.nowNs();
    manager_.produceHeartbeat(lastSyncNs_);
}

RigResult CanopenRig::activate()
{
    if (!configured_) {
        lastError_ = "activate: the rig is not configured (configure() first)";
        return RigResult::Error;
    }
    lastError_.clear();
    ioError_.store(nullptr, std::memory_order_relaxed);
    const std::int64_t deadline = clock_.nowNs() + toNs(options_.activateTimeout);
    RigCommand hold{};
    for (;;) {
        const std::int64_t now = clock_.nowNs();
        manager_.processInput(now);
        bool allEnabled = true;
        std::size_t first = kRigNodeCount;
        for (std::size_t i = 0; i < kRigNodeCount; ++i) {
            const auto& rt = manager_.node(i);
            const bool ok = layout_.nodes[i].isDrive()
                                ? rt.pdoSeen && rt.drive.state() == canopen::Cia402State::OperationEnabled
                                : rt.pdoSeen;
            if (layout_.nodes[i].isDrive() && rt.drive.faultLatched()) {
                char buf[64];
                std::snprintf(buf, sizeof buf, "0x%04X", rt.lastEmcyCode);
                lastError_ = "activate: " + manager_.describeNode(i) + " is in fault (last EMCY " + buf + ": " +
                             canopen::describeEmcy(rt.lastEmcyCode) + "); reset the fault before activating";
                return RigResult::Error;
            }
            if (!ok && first == kRigNodeCount) first = i;
            allEnabled = allEnabled && ok;
        }
        if (allEnabled) break;
        if (now >= deadline) {
            const auto& rt = manager_.node(first);
            lastError_ = "activate: " + manager_.describeNode(first) +
                         (rt.pdoSeen ? std::string(" did not reach operation-enabled (state ") +
                                           canopen::toString(rt.drive.state()) + ")"
                                     : std::string(" sent no PDO")) +
                         " within " + std::to_string(static_cast<int>(options_.activateTimeout * 1e3)) + " ms";
            return RigResult::Error;
        }
        sendCommands(hold, true);
        idle();
    }
    active_ = true;
    activatedNs_ = clock_.nowNs();
    malformedBaseline_ = manager_.statistics().malformedTotal();
    cycles_ = 0;
    return RigResult::Ok;
}

RigResult CanopenRig::read(RigState& s)
{
    const std::int64_t now = clock_.nowNs();
    manager_.processInput(now);
    // SYNC-triggered PDOs can only be late relative to SYNCs: after a pause of the console's
    // SYNCs (the hand-over from activate() to the loop's thread, a stalled loop) the nodes get
    // the staleness window again from now, as they did at activate().
    if (lastSyncNs_ != 0 && now - lastSyncNs_ > toNs(2 * layout_.period)) syncResumedNs_ = now;
    fillRigState(layout_, manager_, now, active_ ? activatedNs_ : now, malformedBaseline_, s, syncResumedNs_);
    ioError_.store(configured_ ? nullptr : "read: the rig is not configured (configure() first)",
                   std::memory_order_relaxed);
    return configured_ ? RigResult::Ok : RigResult::Error;
}

std::string CanopenRig::lastError() const
{
    const char* io = ioError_.load(std::memory_order_relaxed);
    return io ? std::string(io) : lastError_;
}

std::size_t CanopenRig::lastErrorText(char* out, std::size_t size) const
{
    if (size == 0) return 0;
    const char* io = ioError_.load(std::memory_order_relaxed);
    const int n = std::snprintf(out, size, "%s", io ? io : lastError_.c_str());
    return n < 0 ? 0 : std::min(size - 1, static_cast<std::size_t>(n));
}

void fillRigState(const RigLayout& layout, const canopen::CanopenManager& manager, std::int64_t now,
                  std::int64_t noPdoSinceNs, std::uint64_t malformedBaseline, RigState& s, std::int64_t staleSinceNs)
{
    const auto index = [](RigNode n) { return static_cast<std::size_t>(n); };
    s.time = static_cast<double>(now) * 1e-9;
    const std::int64_t staleNs = toNs(layout.period * layout.pdoStaleCycles);
    for (std::size_t i = 0; i < kRigNodeCount; ++i) {
        const NodeLayout& n = layout.nodes[i];
        const auto& rt = manager.node(i);
        NodeHealth& h = s.nodes[i];
        h.nmt = rt.nmt;
        h.heartbeatOk = rt.heartbeat.alive(now);
        h.heartbeatAge = rt.heartbeat.ageSeconds(now);
        const std::int64_t since = rt.pdoSeen ? rt.lastPdoNs : noPdoSinceNs;
        h.pdoAge = static_cast<double>(now - since) * 1e-9;
        h.pdoStale = !rt.pdoSeen || now - std::max(rt.lastPdoNs, staleSinceNs) > staleNs;
        h.lastEmcyCode = rt.lastEmcyCode;
        h.emcyCount = rt.emcyCount;
        if (n.kind == NodeKind::ForceSensor) {
            h.drive = !rt.pdoSeen ? DriveState::Unknown
                                  : ((rt.force.status & canopen::kForceFaultBit) ? DriveState::Fault
                                                                                 : DriveState::OperationEnabled);
            s.needleForce = rt.force.forceMilliNewton * 1e-3;
            s.forceOverload = (rt.force.status & canopen::kForceOverloadBit) != 0;
            s.forceSensorFault = (rt.force.status & canopen::kForceFaultBit) != 0;
            s.forceCounter = canopen::forceCounter(rt.force.status);
            continue;
        }
        h.drive = rt.drive.known() ? canopen::toDriveState(rt.drive.state()) : DriveState::Unknown;
        const double v = rt.feedback.positionActual / n.countsPerUnit;
        switch (n.kind) {
        case NodeKind::JointCst: s.masterJoint[i - index(RigNode::MasterJoint1)] = v; break;
        case NodeKind::HandleCst: s.handlePosition = v; break;
        case NodeKind::LegCsp: s.legLength[i - index(RigNode::SlaveLeg1)] = v; break;
        case NodeKind::NeedleCsp: s.needleDepth = v; break;
        case NodeKind::ForceSensor: break;
        }
    }
    s.busOff = manager.anyBusOff();
    s.malformedFrames = static_cast<std::uint32_t>(manager.statistics().malformedTotal() - malformedBaseline);
}

bool decodeRigCommand(const RigLayout& layout, std::size_t i, const can::CanFrame& f, RigCommand& c,
                      std::uint16_t& controlword)
{
    if (i >= kRigNodeCount) return false;
    const NodeLayout& n = layout.nodes[i];
    if (!n.isDrive() || f.error || f.rtr || f.extended || f.id != canopen::kRpdo1Base + n.id) return false;
    const auto index = [](RigNode r) { return static_cast<std::size_t>(r); };
    if (n.isCsp()) {
        canopen::CspCommand csp;
        if (!canopen::decodeCspRpdo(f, csp)) return false;
        const double target = csp.targetPosition / n.countsPerUnit;
        if (n.kind == NodeKind::NeedleCsp) {
            c.needleDepthTarget = target;
        } else {
            c.legTarget[i - index(RigNode::SlaveLeg1)] = target;
        }
        controlword = csp.controlword;
        return true;
    }
    canopen::CstCommand cst;
    if (!canopen::decodeCstRpdo(f, cst)) return false;
    const double torque = cst.targetTorquePerMille * n.ratedTorque / 1000.0;
    if (n.kind == NodeKind::HandleCst) {
        c.handleForce = n.pinionRadius > 0 ? torque / n.pinionRadius : 0.0;
    } else {
        c.masterJointTorque[i - index(RigNode::MasterJoint1)] = torque;
    }
    controlword = cst.controlword;
    return true;
}

void CanopenRig::fillDiagnostics(RigDiagnostics& out)
{
    const std::int64_t now = clock_.nowNs();
    const std::size_t buses = std::min(layout_.buses.size(), out.buses.size());
    out.busCount = static_cast<std::uint8_t>(buses);
    for (std::size_t i = 0; i < buses; ++i) {
        BusDiagnostics& b = out.buses[i];
        if (i < monitors_.size() && monitors_[i]) {
            monitors_[i]->fillDiagnostics(b, now);
            continue;
        }
        const std::string& name = layout_.buses[i].name;
        const std::size_t n = std::min(name.size(), sizeof(b.name) - 1);
        std::memcpy(b.name, name.data(), n);
        b.name[n] = '\0';
        const can::TransportStats st = manager_.bus(static_cast<int>(i)).stats();
        b.framesIn = st.rxFrames;
        b.framesOut = st.txFrames;
        b.sendFailures = st.txDropped;
        b.errorFrames = st.errorFrames;
        b.busOffEvents = st.busOffEvents;
        b.kernelDrops = st.rxDropped;
        b.state = static_cast<std::uint8_t>(st.state);
        b.bitrate = layout_.buses[i].nominalBitrate;
    }
    const canopen::ManagerStatistics& ms = manager_.statistics();
    out.malformedFrames = ms.malformedTotal();
    out.sdoAborts = ms.sdoAborts;
    out.sdoTimeouts = ms.sdoTimeouts;
    const canopen::EmcyHistory& h = manager_.emcyHistory();
    out.emcyTotal = h.total();
    const std::size_t kept = std::min(h.size(), out.emcy.size());
    out.emcyCount = static_cast<std::uint8_t>(kept);
    for (std::size_t i = 0; i < kept; ++i) {
        const canopen::EmcyRecord& r = h.at(h.size() - kept + i);
        EmcyDiagnostics& e = out.emcy[i];
        e.time = static_cast<double>(r.timeNs) * 1e-9;
        e.bus = static_cast<std::uint8_t>(r.bus);
        e.nodeId = r.nodeId;
        e.errorCode = r.emcy.errorCode;
        e.errorRegister = r.emcy.errorRegister;
        std::copy(std::begin(r.emcy.vendor), std::end(r.emcy.vendor), e.vendor.begin());
    }
}

RigResult CanopenRig::write(const RigCommand& command)
{
    if (!active_) {
        ioError_.store("write: the rig is not active (activate() first)", std::memory_order_relaxed);
        return RigResult::Error;
    }
    sendCommands(command, false);
    ++cycles_;
    const bool busOff = manager_.anyBusOff();
    // After the read's verdict: a write failure stands until the next read.
    if (busOff) ioError_.store("write: a CAN bus is bus-off", std::memory_order_relaxed);
    return busOff ? RigResult::Error : RigResult::Ok;
}

RigResult CanopenRig::deactivate()
{
    if (!configured_) return RigResult::Ok;
    RigCommand off{};
    off.driveRequest.fill(DriveRequest::Disable);
    const std::int64_t deadline = clock_.nowNs() + toNs(options_.deactivateTimeout);
    bool allOff = false;
    while (!allOff) {
        const std::int64_t now = clock_.nowNs();
        manager_.processInput(now);
        allOff = true;
        for (std::size_t i = 0; i < kRigNodeCount; ++i) {
            const auto& rt = manager_.node(i);
            if (!layout_.nodes[i].isDrive()) continue;
            const auto st = rt.drive.state();
            if (st == canopen::Cia402State::OperationEnabled || st == canopen::Cia402State::SwitchedOn ||
                st == canopen::Cia402State::ReadyToSwitchOn || st == canopen::Cia402State::QuickStopActive) {
                allOff = false;
            }
        }
        if (allOff || now >= deadline) break;
        // Hold the CSP targets at the actual positions while the drives switch off.
        for (std::size_t i = 0; i < kRigNodeCount; ++i) {
            const NodeLayout& n = layout_.nodes[i];
            if (!n.isCsp()) continue;
            const double v = manager_.node(i).feedback.positionActual / n.countsPerUnit;
            if (n.kind == NodeKind::NeedleCsp) {
                off.needleDepthTarget = v;
            } else {
                off.legTarget[i - index(RigNode::SlaveLeg1)] = v;
            }
        }
        sendCommands(off, false);
        idle();
    }
    manager_.sendNmt(canopen::NmtCommand::EnterPreOperational, -1, clock_.nowNs());
    active_ = false;
    if (!allOff) {
        lastError_ = "deactivate: drives did not all switch off within " +
                     std::to_string(static_cast<int>(options_.deactivateTimeout * 1e3)) + " ms";
        return RigResult::Error;
    }
    return RigResult::Ok;
}

RigStatistics CanopenRig::statistics() const
{
    const auto& m = manager_.statistics();
    RigStatistics r;
    r.framesIn = m.framesIn;
    r.framesOut = m.framesOut;
    r.sendFailures = m.sendFailures;
    r.errorFrames = m.errorFrames;
    r.busOffEvents = m.busOffEvents;
    r.malformed = m.malformed;
    r.malformedTotal = m.malformedTotal();
    r.sdoAborts = m.sdoAborts;
    r.sdoTimeouts = m.sdoTimeouts;
    r.bootAttempts = static_cast<std::uint64_t>(boot_->attempts());
    r.emcyFrames = m.emcyFrames;
    r.syncsSent = m.syncsSent;
    r.heartbeatLosses = m.heartbeatLosses;
    r.invalidCommands = invalidCommands_;
    r.cycles = cycles_;
    return r;
}

} // namespace ns::rig
