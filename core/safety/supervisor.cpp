#include "core/safety/supervisor.hpp"

#include "core/safety/transition_table.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace ns {
namespace {

using S = SafetyState;
using T = SafetyTrigger;

enum class Guard : std::uint8_t { None, NeedleRetracted, NeedleInserted, Booted, NotBooted, NeedleHeld, NotNeedleHeld };

struct Transition {
    S from;
    T trigger;
    S to;
    Guard guard;
};

// The state machine, all of it. The first row whose state, trigger and guard match is taken.
constexpr std::array kTable = {
    Transition{S::Off, T::PowerOn, S::Booting, Guard::None},
    Transition{S::Booting, T::BootComplete, S::Ready, Guard::None},
    Transition{S::Booting, T::BootFailed, S::Fault, Guard::None},
    // Engaging with the needle already in the body goes to Insert (orientation locked), never Align.
    Transition{S::Ready, T::Engage, S::Align, Guard::NeedleRetracted},
    Transition{S::Ready, T::Engage, S::Insert, Guard::NeedleInserted},
    Transition{S::Align, T::SelectInsert, S::Insert, Guard::None},
    Transition{S::Align, T::SelectRetract, S::Retract, Guard::None},
    // The needle hold: no steering while it is latched (the shaft would sweep toward the structure);
    // a hold while steering locks the orientation (insert), the depth then only comes out.
    Transition{S::Insert, T::SelectSteer, S::Steer, Guard::NotNeedleHeld},
    Transition{S::Steer, T::NeedleHold, S::Insert, Guard::None},
    Transition{S::Insert, T::SelectRetract, S::Retract, Guard::None},
    Transition{S::Insert, T::SelectAlign, S::Align, Guard::NeedleRetracted},
    Transition{S::Steer, T::SelectInsert, S::Insert, Guard::None},
    Transition{S::Steer, T::SelectRetract, S::Retract, Guard::None},
    Transition{S::Retract, T::SelectInsert, S::Insert, Guard::None},
    Transition{S::Retract, T::RetractComplete, S::Align, Guard::NeedleRetracted},
    Transition{S::Align, T::Disengage, S::Ready, Guard::None},
    Transition{S::Insert, T::Disengage, S::Ready, Guard::None},
    Transition{S::Steer, T::Disengage, S::Ready, Guard::None},
    Transition{S::Retract, T::Disengage, S::Ready, Guard::None},
    Transition{S::Booting, T::FaultDetected, S::Fault, Guard::None},
    Transition{S::Ready, T::FaultDetected, S::Fault, Guard::None},
    Transition{S::Align, T::FaultDetected, S::Fault, Guard::None},
    Transition{S::Insert, T::FaultDetected, S::Fault, Guard::None},
    Transition{S::Steer, T::FaultDetected, S::Fault, Guard::None},
    Transition{S::Retract, T::FaultDetected, S::Fault, Guard::None},
    Transition{S::Booting, T::EmergencyStop, S::EmergencyStop, Guard::None},
    Transition{S::Ready, T::EmergencyStop, S::EmergencyStop, Guard::None},
    Transition{S::Align, T::EmergencyStop, S::EmergencyStop, Guard::None},
    Transition{S::Insert, T::EmergencyStop, S::EmergencyStop, Guard::None},
    Transition{S::Steer, T::EmergencyStop, S::EmergencyStop, Guard::None},
    Transition{S::Retract, T::EmergencyStop, S::EmergencyStop, Guard::None},
    Transition{S::Fault, T::EmergencyStop, S::EmergencyStop, Guard::None},
    Transition{S::Fault, T::Rearm, S::Ready, Guard::Booted},
    Transition{S::Fault, T::Rearm, S::Off, Guard::NotBooted},
    Transition{S::EmergencyStop, T::Rearm, S::Ready, Guard::Booted},
    Transition{S::EmergencyStop, T::Rearm, S::Off, Guard::NotBooted},
    // Re-arming a latched needle hold keeps the state (refused in request() while the shaft is
    // still within the hold distance).
    Transition{S::Ready, T::Rearm, S::Ready, Guard::NeedleHeld},
    Transition{S::Align, T::Rearm, S::Align, Guard::NeedleHeld},
    Transition{S::Insert, T::Rearm, S::Insert, Guard::NeedleHeld},
    Transition{S::Retract, T::Rearm, S::Retract, Guard::NeedleHeld},
    Transition{S::Booting, T::PowerOff, S::Off, Guard::None},
    Transition{S::Ready, T::PowerOff, S::Off, Guard::None},
    Transition{S::Fault, T::PowerOff, S::Off, Guard::None},
    Transition{S::EmergencyStop, T::PowerOff, S::Off, Guard::None},
};

bool guardHolds(Guard g, const TransitionFacts& f)
{
    switch (g) {
    case Guard::None: return true;
    case Guard::NeedleRetracted: return f.needleRetracted;
    case Guard::NeedleInserted: return !f.needleRetracted;
    case Guard::Booted: return f.booted;
    case Guard::NotBooted: return !f.booted;
    case Guard::NeedleHeld: return f.needleHeld;
    case Guard::NotNeedleHeld: return !f.needleHeld;
    }
    return false;
}

bool isSlaveLeg(RigNode n)
{
    return n >= RigNode::SlaveLeg1 && n <= RigNode::SlaveLeg4;
}
bool isMasterNode(RigNode n)
{
    return n >= RigNode::MasterJoint1 && n <= RigNode::MasterHandle;
}

constexpr std::uint16_t kBaseReaction = kReactNeedleHold | kReactSlaveHold | kReactHandleRampToZero | kReactMasterHold;
constexpr std::uint16_t kEverythingStops = kReactNeedleHold | kReactNeedleQuickStop | kReactSlaveHold |
                                           kReactSlaveQuickStop | kReactHandleRampToZero | kReactMasterTorqueOff;

std::uint16_t reactionFor(FaultKind kind, RigNode node)
{
    std::uint16_t r = kBaseReaction;
    switch (kind) {
    case FaultKind::HeartbeatLost:
    case FaultKind::PdoStale:
    case FaultKind::DriveFault:
    case FaultKind::Emcy:
    case FaultKind::SlaveTrackingError:
        if (isSlaveLeg(node)) r |= kReactSlaveQuickStop;
        if (node == RigNode::NeedleDrive) r |= kReactNeedleQuickStop;
        if (isMasterNode(node)) r |= kReactMasterTorqueOff;
        break;
    case FaultKind::FkNotConverged:
    case FaultKind::FkBranchMismatch:
    case FaultKind::EncoderInconsistency:
    case FaultKind::EncoderStuck: r |= kReactMasterTorqueOff; break;
    case FaultKind::BusOff:
    case FaultKind::RigIo: // what the rig reads and sends can no longer be trusted
    case FaultKind::NonFinite:
    case FaultKind::EmergencyStop: r |= kEverythingStops; break;
    default: break;
    }
    if (r & kReactMasterTorqueOff) r &= static_cast<std::uint16_t>(~kReactMasterHold);
    return r;
}

bool finite4(const std::array<double, 4>& a)
{
    return std::isfinite(a[0]) && std::isfinite(a[1]) && std::isfinite(a[2]) && std::isfinite(a[3]);
}

bool hasLatched(const SafetyOutputs& out, FaultKind kind, RigNode node)
{
    for (std::size_t i = 0; i < out.faultCount; ++i)
        if (out.faults[i].kind == kind && out.faults[i].node == node) return true;
    return false;
}

RigNode nodeAfter(RigNode first, int i)
{
    return static_cast<RigNode>(static_cast<int>(first) + i);
}

// The detections below report through `add(kind, node, value, threshold)` (the supervisor's
// addDetection, a lambda: inlined, nothing allocated).

/// Heartbeats, stale PDOs, drive faults and EMCYs of the monitored nodes. `lastEmcy`: each node's
/// EMCY count at the last cycle (taken as it is on the first cycle).
template <class Add>
void detectNodeHealth(const RigState& rig, const SafetyConfig& config, const SafetyOutputs& out,
                      std::array<std::uint32_t, kRigNodeCount>& lastEmcy, bool& lastEmcyInitialised, const Add& add)
{
    if (!lastEmcyInitialised) {
        for (std::size_t i = 0; i < kRigNodeCount; ++i)
            lastEmcy[i] = rig.nodes[i].emcyCount;
        lastEmcyInitialised = true;
    }
    for (std::size_t i = 0; i < kRigNodeCount; ++i) {
        const NodeHealth& h = rig.nodes[i];
        const auto node = static_cast<RigNode>(i);
        const bool newEmcy = h.emcyCount != lastEmcy[i] && h.lastEmcyCode != 0;
        lastEmcy[i] = h.emcyCount;
        if (!config.monitored[i]) continue;
        if (!h.heartbeatOk) add(FaultKind::HeartbeatLost, node, h.heartbeatAge, 0);
        if (h.pdoStale) add(FaultKind::PdoStale, node, h.pdoAge, 0);
        const bool faulted = h.drive == DriveState::Fault || h.drive == DriveState::FaultReactionActive;
        if (faulted) add(FaultKind::DriveFault, node, h.lastEmcyCode, 0);
        // An EMCY is an event; its cause persists while the drive stays in Fault.
        if (newEmcy || (faulted && hasLatched(out, FaultKind::Emcy, node)))
            add(FaultKind::Emcy, node, h.lastEmcyCode, 0);
    }
}

/// No non-finite value anywhere the cycle uses.
bool finiteInputs(const SafetyInputs& in)
{
    const RigState& rig = in.rig;
    return std::isfinite(rig.time) && finite4(rig.masterJoint) && std::isfinite(rig.handlePosition) &&
           finite4(rig.legLength) && std::isfinite(rig.needleDepth) && std::isfinite(rig.needleForce) &&
           std::isfinite(in.needleForce) && finite4(in.legTrackingError) && std::isfinite(in.needleTrackingError) &&
           (!in.fkEvaluated || std::isfinite(in.fkResidual));
}

/// The master's forward kinematics: not converged, on another branch, inconsistent chains, a
/// frozen encoder.
template <class Add> void detectKinematics(const SafetyInputs& in, const SafetyConfig& config, const Add& add)
{
    switch (in.fkStatus) {
    case MasterFkStatus::Converged: break;
    case MasterFkStatus::BranchMismatch: add(FaultKind::FkBranchMismatch, RigNode::Count, 0, 0); break;
    default: add(FaultKind::FkNotConverged, RigNode::Count, static_cast<double>(in.fkStatus), 0); break;
    }
    if (std::isfinite(in.fkResidual) && in.fkResidual > config.residualLimit)
        add(FaultKind::EncoderInconsistency, RigNode::Count, in.fkResidual, config.residualLimit);
    // A frozen reading: here the chain is known.
    if (in.frozenEncoder.chain >= 0 && in.frozenEncoder.chain < 4)
        add(FaultKind::EncoderInconsistency, nodeAfter(RigNode::MasterJoint1, in.frozenEncoder.chain),
            in.frozenEncoder.mismatchChange, config.frozenEncoderLimit);
    // The engage probe: a chain that did not move under its own torque pulse.
    if (in.encoderProbe.chain >= 0 && in.encoderProbe.chain < 4)
        add(FaultKind::EncoderStuck, nodeAfter(RigNode::MasterJoint1, in.encoderProbe.chain),
            in.encoderProbe.othersMotion, config.encoderProbe.minMotion);
}

/// The slave's legs and needle drive against their last targets.
template <class Add> void detectSlaveTracking(const SafetyInputs& in, const SafetyConfig& config, const Add& add)
{
    for (int i = 0; i < 4; ++i) {
        if (in.legTrackingError[i] > config.trackingErrorLimit)
            add(FaultKind::SlaveTrackingError, nodeAfter(RigNode::SlaveLeg1, i), in.legTrackingError[i],
                config.trackingErrorLimit);
    }
    if (in.needleTrackingError > config.trackingErrorLimit)
        add(FaultKind::SlaveTrackingError, RigNode::NeedleDrive, in.needleTrackingError, config.trackingErrorLimit);
}

/// The supervisor's memory of the force sensor's sample counter, by reference.
struct ForceCounterWatch {
    std::uint8_t& last;
    std::uint32_t& sameFor; ///< cycles the counter has not moved
    bool& seen;
};

/// The force limit, the sensor's own flags, and a counter that stopped moving.
template <class Add>
void detectForceSensor(const SafetyInputs& in, const SafetyConfig& config, ForceCounterWatch& watch, const Add& add)
{
    const RigState& rig = in.rig;
    if (std::abs(in.needleForce) > config.forceLimit)
        add(FaultKind::ForceLimit, RigNode::ForceSensor, std::abs(in.needleForce), config.forceLimit);
    if (rig.forceOverload) add(FaultKind::ForceSensorOverload, RigNode::ForceSensor, 0, 0);
    if (rig.forceSensorFault) add(FaultKind::ForceSensorFault, RigNode::ForceSensor, 0, 0);
    if (watch.seen && rig.forceCounter == watch.last) {
        ++watch.sameFor;
    } else {
        watch.sameFor = 0;
    }
    watch.last = rig.forceCounter;
    watch.seen = true;
    if (watch.sameFor >= config.forceStaleCycles)
        add(FaultKind::ForceSensorStale, RigNode::ForceSensor, watch.sameFor, config.forceStaleCycles);
}

/// Overrun streaks, and the watchdog: the commands and the force feedback were stale for that
/// long. Detected in the late cycle itself, so the reaction goes out with its write.
template <class Add> void detectLoopTiming(const SafetyInputs& in, const SafetyConfig& config, const Add& add)
{
    if (in.overrunStreak >= config.overrunStreak)
        add(FaultKind::LoopOverrun, RigNode::Count, in.overrunStreak, config.overrunStreak);
    if (in.cycleLateness > config.watchdogLimit)
        add(FaultKind::LoopWatchdog, RigNode::Count, in.cycleLateness, config.watchdogLimit);
}

const char* unitOf(FaultKind k)
{
    switch (k) {
    case FaultKind::HeartbeatLost:
    case FaultKind::PdoStale: return "s";
    case FaultKind::EncoderInconsistency:
    case FaultKind::EncoderStuck: return "rad";
    case FaultKind::SlaveTrackingError: return "m";
    case FaultKind::ForceLimit: return "N";
    case FaultKind::ForceSensorStale:
    case FaultKind::LoopOverrun: return "cycles";
    case FaultKind::LoopWatchdog: return "s";
    default: return "";
    }
}

} // namespace

SafetyState transitionTarget(SafetyState from, SafetyTrigger trigger, const TransitionFacts& facts)
{
    for (const Transition& t : kTable)
        if (t.from == from && t.trigger == trigger && guardHolds(t.guard, facts)) return t.to;
    return S::Count;
}

const char* toString(SafetyState s)
{
    switch (s) {
    case S::Off: return "off";
    case S::Booting: return "booting";
    case S::Ready: return "ready";
    case S::Align: return "align";
    case S::Insert: return "insert";
    case S::Steer: return "steer";
    case S::Retract: return "retract";
    case S::Fault: return "fault";
    case S::EmergencyStop: return "emergency-stop";
    case S::Count: break;
    }
    return "unknown";
}

const char* toString(SafetyTrigger t)
{
    switch (t) {
    case T::PowerOn: return "power-on";
    case T::BootComplete: return "boot-complete";
    case T::BootFailed: return "boot-failed";
    case T::Engage: return "engage";
    case T::SelectAlign: return "select-align";
    case T::SelectInsert: return "select-insert";
    case T::SelectSteer: return "select-steer";
    case T::SelectRetract: return "select-retract";
    case T::RetractComplete: return "retract-complete";
    case T::Disengage: return "disengage";
    case T::FaultDetected: return "fault-detected";
    case T::EmergencyStop: return "emergency-stop";
    case T::Rearm: return "re-arm";
    case T::PowerOff: return "power-off";
    case T::ResetDriveFaults: return "reset-drive-faults";
    case T::NeedleHold: return "needle-hold";
    case T::Count: break;
    }
    return "unknown";
}

const char* toString(FaultKind k)
{
    switch (k) {
    case FaultKind::None: return "none";
    case FaultKind::HeartbeatLost: return "heartbeat-lost";
    case FaultKind::PdoStale: return "pdo-stale";
    case FaultKind::DriveFault: return "drive-fault";
    case FaultKind::Emcy: return "emcy";
    case FaultKind::BusOff: return "bus-off";
    case FaultKind::FkNotConverged: return "fk-not-converged";
    case FaultKind::FkBranchMismatch: return "fk-branch-mismatch";
    case FaultKind::EncoderInconsistency: return "encoder-inconsistency";
    case FaultKind::EncoderStuck: return "encoder-stuck";
    case FaultKind::SlaveTrackingError: return "slave-tracking-error";
    case FaultKind::ForceLimit: return "force-limit";
    case FaultKind::ForceSensorOverload: return "force-sensor-overload";
    case FaultKind::ForceSensorFault: return "force-sensor-fault";
    case FaultKind::ForceSensorStale: return "force-sensor-stale";
    case FaultKind::NonFinite: return "non-finite-value";
    case FaultKind::LoopOverrun: return "loop-overrun-streak";
    case FaultKind::EmergencyStop: return "emergency-stop";
    case FaultKind::LoopWatchdog: return "loop-watchdog";
    case FaultKind::RigIo: return "rig-io-error";
    case FaultKind::NeedleHold: return "needle-hold";
    case FaultKind::Count: break;
    }
    return "unknown";
}

const char* toString(Refusal r)
{
    switch (r) {
    case Refusal::None: return "none";
    case Refusal::NotAllowedInState: return "not allowed in this state";
    case Refusal::CauseStillPresent: return "the cause is still present";
    case Refusal::EmergencyStopPressed: return "the emergency stop is still pressed";
    case Refusal::NeedleHeld: return "the needle is held near the critical structure";
    }
    return "unknown";
}

namespace {

/// snprintf appended at `n` into buf (truncating, never overflowing).
struct TextBuffer {
    char* buf;
    std::size_t size;
    std::size_t n = 0;
    template <class... Args> void append(const char* fmt, Args... args)
    {
        if (n + 1 >= size) return;
        int w = 0;
        if constexpr (sizeof...(Args) == 0)
            w = std::snprintf(buf + n, size - n, "%s", fmt); // a literal, never a format
        else
            w = std::snprintf(buf + n, size - n, fmt, args...);
        if (w > 0) n = std::min(size - 1, n + static_cast<std::size_t>(w));
    }
};

/// The fault, where it was, and its value against its limit, in the units an operator reads.
void appendFault(TextBuffer& t, const SupervisorEvent& e)
{
    t.append("%s", toString(e.fault));
    if (e.node != RigNode::Count) t.append(" on %s", toString(e.node));
    constexpr double kDegPerRad = 180 / 3.14159265358979323846;
    if (e.fault == FaultKind::RigIo) {
        const auto bits = static_cast<unsigned>(e.value);
        t.append((bits & kRigReadFailed) && (bits & kRigWriteFailed) ? ", read and write failed"
                 : (bits & kRigWriteFailed)                          ? ", write failed"
                                                                     : ", read failed");
    } else if (e.fault == FaultKind::Emcy || e.fault == FaultKind::DriveFault) {
        t.append(", code 0x%04X", static_cast<unsigned>(e.value));
    } else if (e.fault == FaultKind::EncoderInconsistency) {
        t.append(", residual %.3f deg > %.3f deg", e.value * kDegPerRad, e.threshold * kDegPerRad);
    } else if (e.fault == FaultKind::EncoderStuck) {
        t.append(", no change under the engage probe's pulse; others moved %.3f deg", e.value * kDegPerRad);
    } else if (e.fault == FaultKind::NeedleHold) {
        t.append(", needle %.2f mm from the critical structure, hold at %.2f mm", e.value * 1e3, e.threshold * 1e3);
    } else if (e.fault == FaultKind::SlaveTrackingError) {
        t.append(", %.2f mm > %.2f mm", e.value * 1e3, e.threshold * 1e3);
    } else if (e.threshold != 0) {
        t.append(", %.4g %s > %.4g %s", e.value, unitOf(e.fault), e.threshold, unitOf(e.fault));
    }
}

} // namespace

std::size_t formatEvent(const SupervisorEvent& e, char* out, std::size_t size)
{
    if (size == 0) return 0;
    TextBuffer t{out, size};
    out[0] = '\0';
    if (e.refusal != Refusal::None) {
        t.append("%s refused in %s: %s", toString(e.trigger), toString(e.from), toString(e.refusal));
        if (e.fault != FaultKind::None) t.append(", %s", toString(e.fault));
    } else if (e.fault != FaultKind::None && e.from == e.to) {
        appendFault(t, e); // a new fault while already in Fault
    } else {
        t.append("%s -> %s: ", toString(e.from), toString(e.to));
        if (e.fault != FaultKind::None)
            appendFault(t, e);
        else
            t.append("%s", toString(e.trigger));
    }
    return t.n;
}

std::string describe(const SupervisorEvent& e)
{
    char text[160];
    formatEvent(e, text, sizeof text);
    char stamp[32];
    std::snprintf(stamp, sizeof stamp, "%.3f s: ", e.time);
    return std::string(stamp) + text;
}

bool SafetyOutputs::hasFault(FaultKind k) const
{
    for (std::size_t i = 0; i < faultCount; ++i)
        if (faults[i].kind == k) return true;
    return false;
}

Supervisor::Supervisor(const SafetyConfig& config) : config_(config)
{
    out_.driveRequests.fill(DriveRequest::Disable);
}

void Supervisor::pushEvent(const SupervisorEvent& e)
{
    if (pendingCount_ < pending_.size()) {
        pending_[pendingCount_++] = e;
    } else {
        ++pendingDropped_;
    }
}

bool Supervisor::transition(SafetyTrigger trigger, double time, FaultKind fault, RigNode node, double value,
                            double threshold)
{
    TransitionFacts facts;
    facts.needleRetracted = needleDepth_ <= config_.retractedDepth;
    facts.booted = booted_;
    facts.needleHeld = out_.needleHold.latched;
    const SafetyState to = transitionTarget(state_, trigger, facts);
    if (to == S::Count) return false;
    SupervisorEvent e;
    e.time = time;
    e.from = state_;
    e.to = to;
    e.trigger = trigger;
    e.fault = fault;
    e.node = node;
    e.value = value;
    e.threshold = threshold;
    pushEvent(e);
    state_ = to;
    return true;
}

RequestResult Supervisor::request(SafetyTrigger trigger, double time)
{
    RequestResult r;
    auto refuse = [&](Refusal why, FaultKind fault, RigNode node) {
        r.accepted = false;
        r.refusal = why;
        r.blockingFault = fault;
        r.state = state_;
        SupervisorEvent e;
        e.time = time;
        e.from = e.to = state_;
        e.trigger = trigger;
        e.refusal = why;
        e.fault = fault;
        e.node = node;
        pushEvent(e);
        return r;
    };
    auto accept = [&] {
        r.accepted = true;
        r.state = state_;
        return r;
    };

    if (trigger == T::ResetDriveFaults) {
        if (state_ != S::Fault && state_ != S::EmergencyStop)
            return refuse(Refusal::NotAllowedInState, FaultKind::None, RigNode::Count);
        faultResetRemaining_ = config_.faultResetCycles;
        return accept();
    }
    if (trigger == T::FaultDetected || trigger == T::NeedleHold)
        return refuse(Refusal::NotAllowedInState, FaultKind::None, RigNode::Count);
    const NeedleHoldStatus& hold = out_.needleHold;
    if (trigger == T::SelectSteer && hold.latched)
        return refuse(Refusal::NeedleHeld, FaultKind::NeedleHold, RigNode::Count);
    if (trigger == T::Rearm && state_ != S::Fault && state_ != S::EmergencyStop && hold.latched && hold.causePresent)
        return refuse(Refusal::CauseStillPresent, FaultKind::NeedleHold, RigNode::Count);
    if (trigger == T::Rearm && (state_ == S::Fault || state_ == S::EmergencyStop)) {
        if (emergencyPressed_) return refuse(Refusal::EmergencyStopPressed, FaultKind::EmergencyStop, RigNode::Count);
        for (std::size_t i = 0; i < out_.faultCount; ++i) {
            const ActiveFault& f = out_.faults[i];
            if (f.causePresent) return refuse(Refusal::CauseStillPresent, f.kind, f.node);
        }
    }
    if (trigger == T::EmergencyStop) {
        // A soft stop (the GUI's button): latched like the hardware one; its cause ends with the click.
        const bool first = out_.faultCount == 0;
        if (!transition(trigger, time, FaultKind::EmergencyStop, RigNode::Count, 0, 0))
            return refuse(Refusal::NotAllowedInState, FaultKind::None, RigNode::Count);
        if (first) {
            captureHolds(lastRig_, lastHandleForce_, period_);
            out_.detectedAt = time;
        }
        addLatched(FaultKind::EmergencyStop, RigNode::Count, time, 0, 0, emergencyPressed_);
        return accept(); // the reactions go out with this cycle's update()
    }
    if (!transition(trigger, time, FaultKind::None, RigNode::Count, 0, 0))
        return refuse(Refusal::NotAllowedInState, FaultKind::None, RigNode::Count);

    switch (trigger) {
    case T::BootComplete: booted_ = true; break;
    case T::PowerOff:
        booted_ = false;
        clearFaults();
        break;
    case T::Rearm:
        clearFaults();
        if (!out_.needleHold.causePresent) out_.needleHold = {}; // from Fault: only once the shaft is clear
        break;
    default: break;
    }
    return accept();
}

void Supervisor::clearFaults()
{
    out_.faultCount = 0;
    out_.faultsDropped = 0;
    out_.detectedAt = 0;
    out_.cyclesSinceDetection = 0;
    out_.reactionLatencyCycles = 0;
    out_.cyclesToSafeState = 0;
    out_.reactions = 0;
    out_.handleForceCeiling = 0;
    faultResetRemaining_ = 0;
}

void Supervisor::addDetection(FaultKind kind, RigNode node, double value, double threshold)
{
    if (detectionCount_ < detections_.size()) detections_[detectionCount_++] = {kind, node, value, threshold};
}

bool Supervisor::latched(FaultKind kind, RigNode node) const
{
    return hasLatched(out_, kind, node);
}

bool Supervisor::addLatched(FaultKind kind, RigNode node, double time, double value, double threshold,
                            bool causePresent)
{
    for (std::size_t i = 0; i < out_.faultCount; ++i) {
        ActiveFault& f = out_.faults[i];
        if (f.kind == kind && f.node == node) {
            f.causePresent = f.causePresent || causePresent;
            if (causePresent) ++f.occurrences;
            return false;
        }
    }
    if (out_.faultCount >= SafetyOutputs::kMaxFaults) {
        ++out_.faultsDropped;
        return true;
    }
    ActiveFault& f = out_.faults[out_.faultCount++];
    f.kind = kind;
    f.node = node;
    f.detectedAt = time;
    f.value = value;
    f.threshold = threshold;
    f.causePresent = causePresent;
    f.occurrences = causePresent ? 1 : 0;
    return true;
}

void Supervisor::captureHolds(const RigState& rig, double lastHandleForce, double period)
{
    // Hold where the rig is; a non-finite channel holds its last finite measurement instead.
    rememberFinite(rig);
    out_.holdLegs = finiteLegs_;
    out_.holdNeedleDepth = finiteNeedleDepth_;
    out_.holdMasterJoints = finiteMasterJoints_;
    rampStartForce_ = std::abs(std::isfinite(lastHandleForce) ? lastHandleForce : 0.0);
    out_.cyclesSinceDetection = 0;
    out_.reactionLatencyCycles = 1; // the reaction is in this cycle's outputs, written this cycle
    const double step = config_.handleRampRate * period;
    const auto rampCycles = step > 0 ? static_cast<std::uint32_t>(std::ceil(rampStartForce_ / step)) : 0u;
    out_.cyclesToSafeState = std::max<std::uint32_t>(1, rampCycles);
}

void Supervisor::rememberFinite(const RigState& rig)
{
    for (int i = 0; i < 4; ++i) {
        if (std::isfinite(rig.legLength[i])) finiteLegs_[i] = rig.legLength[i];
        if (std::isfinite(rig.masterJoint[i])) finiteMasterJoints_[i] = rig.masterJoint[i];
    }
    if (std::isfinite(rig.needleDepth)) finiteNeedleDepth_ = rig.needleDepth;
}

void Supervisor::detect(const SafetyInputs& in)
{
    detectionCount_ = 0;
    const RigState& rig = in.rig;
    const bool powered = state_ != S::Off;
    const bool monitoring = powered && state_ != S::Booting; // nodes are configured from Ready on
    const bool kinematic = state_ == S::Ready || isEngaged(state_) || state_ == S::Fault || state_ == S::EmergencyStop;
    const auto add = [this](FaultKind kind, RigNode node, double value, double threshold) {
        addDetection(kind, node, value, threshold);
    };

    if (powered && in.emergencyStopPressed) add(FaultKind::EmergencyStop, RigNode::Count, 1, 0);
    if (!monitoring) return;

    detectNodeHealth(rig, config_, out_, lastEmcyCount_, emcyInitialised_, add);
    if (rig.busOff) add(FaultKind::BusOff, RigNode::Count, 1, 0);
    if (in.rigIoFailed != 0) add(FaultKind::RigIo, RigNode::Count, in.rigIoFailed, 0);
    if (!finiteInputs(in)) add(FaultKind::NonFinite, RigNode::Count, 0, 0);
    if (kinematic && in.fkEvaluated) detectKinematics(in, config_, add);
    if (in.slaveCommanded) detectSlaveTracking(in, config_, add);
    if (config_.monitored[static_cast<std::size_t>(RigNode::ForceSensor)]) {
        ForceCounterWatch watch{lastForceCounter_, forceCounterSame_, forceCounterSeen_};
        detectForceSensor(in, config_, watch, add);
    }
    detectLoopTiming(in, config_, add);
}

void Supervisor::computeReactions(const SafetyInputs& in)
{
    const RigState& rig = in.rig;
    std::uint16_t r = 0;
    if (state_ == S::Fault || state_ == S::EmergencyStop) {
        for (std::size_t i = 0; i < out_.faultCount; ++i)
            r |= reactionFor(out_.faults[i].kind, out_.faults[i].node);
        if (state_ == S::EmergencyStop) r |= kEverythingStops;
        if (out_.faultCount == 0) r |= kBaseReaction; // e.g. boot failed: hold whatever there is
        if (r & kReactMasterTorqueOff) r &= static_cast<std::uint16_t>(~kReactMasterHold);
        const double step = config_.handleRampRate * period_;
        out_.handleForceCeiling =
            std::max(0.0, rampStartForce_ - step * static_cast<double>(out_.cyclesSinceDetection + 1));
    } else {
        out_.handleForceCeiling = 0;
    }
    if (out_.needleHold.latched) r |= kReactNeedleNoAdvance;
    out_.reactions = r;

    // Drive requests.
    for (std::size_t i = 0; i < kRigNodeCount; ++i) {
        DriveRequest q = DriveRequest::Hold;
        const auto node = static_cast<RigNode>(i);
        switch (state_) {
        case S::Off: q = DriveRequest::Disable; break;
        case S::Booting: q = DriveRequest::Hold; break;
        default: q = DriveRequest::Enable; break;
        }
        if (r & kReactSlaveQuickStop && isSlaveLeg(node)) q = DriveRequest::QuickStop;
        if (r & kReactNeedleQuickStop && node == RigNode::NeedleDrive) q = DriveRequest::QuickStop;
        if (r & kReactMasterTorqueOff && isMasterNode(node) && node != RigNode::MasterHandle)
            q = DriveRequest::QuickStop;
        if (state_ == S::EmergencyStop) q = DriveRequest::QuickStop;
        if (node == RigNode::ForceSensor) q = DriveRequest::Hold; // a sensor has no drive state machine
        if (faultResetRemaining_ > 0 && node != RigNode::ForceSensor) {
            const DriveState d = rig.nodes[i].drive;
            if (d == DriveState::Fault || d == DriveState::FaultReactionActive) q = DriveRequest::FaultReset;
        }
        out_.driveRequests[i] = q;
    }
    if (faultResetRemaining_ > 0) --faultResetRemaining_;
}

void Supervisor::detectNeedleHold(const SafetyInputs& in, double now)
{
    NeedleHoldStatus& h = out_.needleHold;
    h.causePresent = std::isfinite(in.breachDistance) && in.breachDistance <= config_.breachHold;
    if (!h.causePresent || h.latched || !(state_ == S::Ready || isEngaged(state_))) return;
    h.latched = true;
    h.detectedAt = now;
    h.distance = in.breachDistance;
    h.threshold = config_.breachHold;
    h.depth = std::isfinite(in.rig.needleDepth) ? in.rig.needleDepth : finiteNeedleDepth_;
    if (transition(T::NeedleHold, now, FaultKind::NeedleHold, RigNode::Count, h.distance, h.threshold)) return;
    SupervisorEvent e; // no transition from this state: the hold is still told
    e.time = now;
    e.from = e.to = state_;
    e.trigger = T::NeedleHold;
    e.fault = FaultKind::NeedleHold;
    e.value = h.distance;
    e.threshold = h.threshold;
    pushEvent(e);
}

const SafetyOutputs& Supervisor::update(const SafetyInputs& in)
{
    const double now = std::isfinite(in.time) ? in.time : in.rig.time;
    period_ = in.period > 0 ? in.period : period_;
    if (std::isfinite(in.rig.needleDepth)) needleDepth_ = in.rig.needleDepth;
    emergencyPressed_ = in.emergencyStopPressed;

    detect(in);

    // Latch: refresh the causes of the listed faults, add new ones, transition on the first.
    for (std::size_t i = 0; i < out_.faultCount; ++i) {
        // Detected again below if still there (the hardware stop button is a level; a soft stop's
        // cause ended with its click).
        out_.faults[i].causePresent = false;
    }
    bool detectedNow = false;
    for (std::size_t k = 0; k < detectionCount_; ++k) {
        const Detection& d = detections_[k];
        const bool firstOfEpisode = out_.faultCount == 0 && state_ != S::Fault && state_ != S::EmergencyStop;
        if (firstOfEpisode) {
            captureHolds(in.rig, in.lastHandleForce, period_);
            out_.detectedAt = now;
            detectedNow = true;
        }
        if (!addLatched(d.kind, d.node, now, d.value, d.threshold, true)) continue;
        const SafetyTrigger trig = d.kind == FaultKind::EmergencyStop ? T::EmergencyStop : T::FaultDetected;
        if (!transition(trig, now, d.kind, d.node, d.value, d.threshold)) {
            // Already latched in Fault / EmergencyStop: still tell the operator about the new fault.
            SupervisorEvent e;
            e.time = now;
            e.from = e.to = state_;
            e.trigger = T::FaultDetected;
            e.fault = d.kind;
            e.node = d.node;
            e.value = d.value;
            e.threshold = d.threshold;
            pushEvent(e);
        }
    }
    if (!detectedNow && out_.faultCount > 0 && (state_ == S::Fault || state_ == S::EmergencyStop))
        ++out_.cyclesSinceDetection;
    detectNeedleHold(in, now);

    computeReactions(in);
    out_.state = state_;
    lastRig_ = in.rig;
    lastHandleForce_ = in.lastHandleForce;
    rememberFinite(in.rig);

    out_.eventCount = pendingCount_;
    for (std::size_t i = 0; i < pendingCount_; ++i)
        out_.events[i] = pending_[i];
    out_.eventsDropped = pendingDropped_;
    pendingCount_ = 0;
    pendingDropped_ = 0;
    return out_;
}

void applySafetyReactions(const SafetyOutputs& out, RigCommand& command)
{
    command.driveRequest = out.driveRequests;
    const std::uint16_t r = out.reactions;
    if (r & kReactNeedleNoAdvance)
        command.needleDepthTarget = std::min(command.needleDepthTarget, out.needleHold.depth);
    if (r & kReactNeedleHold) command.needleDepthTarget = out.holdNeedleDepth;
    if (r & kReactSlaveHold) command.legTarget = out.holdLegs;
    if (r & kReactHandleRampToZero)
        command.handleForce = std::clamp(command.handleForce, -out.handleForceCeiling, out.handleForceCeiling);
    if (r & kReactMasterTorqueOff) command.masterJointTorque = {0, 0, 0, 0};
    if (!std::isfinite(command.handleForce)) command.handleForce = 0;
}

} // namespace ns
