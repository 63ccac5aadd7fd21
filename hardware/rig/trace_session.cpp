#include "hardware/rig/trace_session.hpp"

#include "core/config/config_error.hpp"
#include "core/control/pose_measurement.hpp"
#include "core/session/recorder.hpp"
#include "core/text/output_path.hpp"
#include "hardware/rig/canopen_rig.hpp"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <limits>
#include <linux/can/error.h>
#include <mutex>
#include <stdexcept>
#include <sys/stat.h>
#include <unistd.h>

namespace ns::rig {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// One bus of the offline manager: a frame handed in by the rebuild is received once; what the
/// manager sends (sendNmt while replaying the console's NMT commands) goes nowhere.
class FeedTransport final : public can::CanTransport {
public:
    explicit FeedTransport(std::string name) : name_(std::move(name)) {}
    void put(const can::CanFrame& f)
    {
        frame_ = f;
        has_ = true;
    }
    can::SendResult send(const can::CanFrame&) override { return can::SendResult::Ok; }
    bool receive(can::CanFrame& f) override
    {
        if (!has_) return false;
        f = frame_;
        has_ = false;
        return true;
    }
    void setFilters(std::span<const can::CanFilter>) override {}
    void setErrorMask(std::uint32_t) override {}
    can::TransportStats stats() const override { return {}; }
    std::string name() const override { return name_; }

private:
    std::string name_;
    can::CanFrame frame_{};
    bool has_ = false;
};

std::string hex(unsigned v, int width)
{
    char buf[16];
    std::snprintf(buf, sizeof buf, "0x%0*X", width, v);
    return buf;
}

} // namespace

std::vector<std::string> channelsNotRebuilt()
{
    return {"mode (supervisor state): off",
            "teleop_mode: 0 (disengaged)",
            "step (procedure step): set-target-and-entry",
            "clamp_flags: 0",
            "force_filtered: NaN (the tare is an operator action, not on the bus)",
            "compute_time: NaN",
            "period_error: SYNC interval minus the nominal period (not the loop's wake-up lateness)"};
}

struct TraceRebuilder::Impl {
    RigLayout layout;
    ControlCycleConfig cc;
    SampleSink sampleSink;
    EventSink eventSink;
    std::vector<std::unique_ptr<FeedTransport>> feeds;
    std::unique_ptr<canopen::CanopenManager> manager;
    TraceRebuildReport report;
    std::array<std::uint64_t, canopen::kMalformedKindCount> ownMalformed{}; ///< SDO answers decoded here

    std::vector<std::uint8_t> busSeen, syncPending;
    std::int64_t cycleNs = 0; ///< earliest SYNC of the open cycle
    RigCommand command{};
    std::array<bool, kRigNodeCount> commandSeen{};

    // What the events compare against.
    std::array<NmtState, kRigNodeCount> lastNmt{};
    std::array<canopen::Cia402State, kRigNodeCount> lastDrive{};
    std::array<std::uint32_t, kRigNodeCount> lastLosses{}, lastBootUps{};
    std::uint64_t lastEmcyTotal = 0;
    std::vector<std::uint8_t> lastBusOff;

    // Kinematics, as ControlCycle keeps them.
    PoseTracker tracker{};

    bool useMarks = true;
    bool started = false;
    std::int64_t t0Ns = 0;
    std::int64_t firstRecordNs = 0;
    std::int64_t lastRecordNs = 0;
    std::int64_t lastCycleNs = 0;
    std::vector<std::int64_t> lastBusNs;  ///< latest record time per bus (time-order checks)
    std::vector<std::int64_t> lastSyncNs; ///< time of the previous SYNC per bus
    double lastSampleTime = 0;
    std::vector<std::pair<std::int64_t, SessionEvent>> held; ///< events before the session start

    Impl(const Json& config, SampleSink s, EventSink e)
        : layout(RigLayout::fromJson(config)), cc(controlCycleConfigFromJson(config)), sampleSink(std::move(s)),
          eventSink(std::move(e))
    {
        std::vector<can::CanTransport*> buses;
        for (const auto& b : layout.buses) {
            feeds.push_back(std::make_unique<FeedTransport>(b.interface));
            buses.push_back(feeds.back().get());
            report.buses.push_back({b.name, b.interface, 0, 0});
        }
        manager = std::make_unique<canopen::CanopenManager>(
            managerNodeSpecs(layout), buses, layout.consoleNodeId,
            static_cast<std::int64_t>(std::llround(layout.consoleHeartbeatPeriod * 1e9)), layout.syncCobId);
        busSeen.assign(layout.buses.size(), 0);
        lastBusNs.assign(layout.buses.size(), 0);
        lastSyncNs.assign(layout.buses.size(), 0);
        syncPending.assign(layout.buses.size(), 0);
        lastBusOff.assign(layout.buses.size(), 0);
        lastNmt.fill(NmtState::Unknown);
        lastDrive.fill(canopen::Cia402State::Unknown);
        tracker.masterOptions.residualFaultThreshold = cc.control.safety.residualLimit;
        resetCommand();
    }

    void resetCommand()
    {
        command = RigCommand{};
        command.masterJointTorque.fill(kNaN);
        command.legTarget.fill(kNaN);
        command.handleForce = kNaN;
        command.needleDepthTarget = kNaN;
        commandSeen.fill(false);
    }

    int busOf(const std::string& interface) const
    {
        for (std::size_t i = 0; i < layout.buses.size(); ++i)
            if (layout.buses[i].interface == interface) return static_cast<int>(i);
        return -1;
    }

    void event(std::int64_t tNs, SessionEventKind kind, const std::string& text, std::uint8_t from = 0,
               std::uint8_t to = 0, double v0 = 0, double v1 = 0)
    {
        SessionEvent e;
        e.kind = kind;
        e.from = from;
        e.to = to;
        e.value = {v0, v1};
        e.setReason(text.c_str());
        ++report.events;
        if (!started) {
            held.emplace_back(tNs, e);
            return;
        }
        e.time = static_cast<double>(tNs - t0Ns) * 1e-9;
        eventSink(e);
    }

    void flushHeld(std::int64_t originNs)
    {
        for (auto& [t, e] : held) {
            const double dt = static_cast<double>(t - originNs) * 1e-9;
            if (dt < 0) {
                // Before the session start (the boot): at time 0, the offset in the text.
                char prefix[48];
                std::snprintf(prefix, sizeof prefix, "[t = %.1f ms] ", dt * 1e3);
                const std::string text = prefix + std::string(e.reason);
                e.setReason(text.c_str());
                e.time = 0;
            } else {
                e.time = dt;
            }
            eventSink(e);
        }
        held.clear();
    }

    bool isConsoleFrame(const can::TraceRecord& r, int bus) const
    {
        if (useMarks && r.direction == can::TraceDirection::Tx) return true;
        if (useMarks && r.direction == can::TraceDirection::Rx) return false;
        const can::CanFrame& f = r.frame;
        if (f.extended || f.rtr) return false;
        using canopen::CobFunction;
        const canopen::CobId c = canopen::classifyCobId(f.id, layout.syncCobId);
        if (c.function == CobFunction::Nmt || c.function == CobFunction::Sync || isConsoleHeartbeat(c)) return true;
        return (c.function == CobFunction::Rpdo1 || c.function == CobFunction::SdoRx) &&
               manager->indexOf(bus, c.node) >= 0;
    }

    bool isConsoleHeartbeat(const canopen::CobId& c) const
    {
        return c.function == canopen::CobFunction::Heartbeat && c.node == layout.consoleNodeId;
    }

    void feed(const can::TraceRecord& r)
    {
        ++report.records;
        const std::int64_t t = r.frame.timestampNs;
        if (report.records == 1) firstRecordNs = t;
        lastRecordNs = std::max(lastRecordNs, t);
        const int bus = busOf(r.interface);
        if (bus < 0) {
            ++report.foreignInterface;
            return;
        }
        checkAgainstConfiguration(r, bus);
        busSeen[static_cast<std::size_t>(bus)] = 1;
        ++report.buses[static_cast<std::size_t>(bus)].frames;
        if (r.frame.error) {
            ++report.errorFrames;
            input(bus, r.frame, t);
            return;
        }
        if (isConsoleFrame(r, bus)) {
            ++report.framesOut;
            output(bus, r.frame, t);
        } else {
            ++report.framesIn;
            input(bus, r.frame, t);
        }
    }

    /// Time order per bus, and frames the configured bus cannot carry.
    void checkAgainstConfiguration(const can::TraceRecord& r, int bus)
    {
        const auto b = static_cast<std::size_t>(bus);
        const std::int64_t t = r.frame.timestampNs;
        if (report.buses[b].frames > 0 && t < lastBusNs[b]) ++report.timeReversals;
        lastBusNs[b] = std::max(lastBusNs[b], t);
        // Frames a microsecond apart are normal in a trace (the clock is the host's); two SYNCs of
        // one bus at the same time are not (they are a control period apart).
        if (!r.frame.extended && !r.frame.error && r.frame.id == layout.syncCobId) {
            if (report.buses[b].syncs > 0 && t == lastSyncNs[b]) ++report.equalTimes;
            lastSyncNs[b] = t;
        }
        if (r.frame.fd && !layout.buses[b].fd) {
            throw TraceContradiction("record " + std::to_string(report.records) + " (" + r.interface + ", t = " +
                                     std::to_string(t / 1000000000) + "." + std::to_string(t % 1000000000 / 1000) +
                                     " s): a CAN FD frame on bus '" + layout.buses[b].name +
                                     "', which the configuration declares classic CAN (\"fd\": false)");
        }
    }

    void output(int bus, const can::CanFrame& f, std::int64_t t)
    {
        using canopen::CobFunction;
        const auto bad = [&] { ++report.badOutputs; };
        if (f.extended || f.rtr) return bad();
        const canopen::CobId c = canopen::classifyCobId(f.id, layout.syncCobId);
        if (c.function == CobFunction::Nmt) {
            canopen::NmtCommand cmd{};
            std::uint8_t nodeId = 0;
            if (!canopen::decodeNmt(f, cmd, nodeId)) return bad();
            if (nodeId == 0) {
                for (std::size_t i = 0; i < manager->nodeCount(); ++i)
                    if (manager->node(i).spec.bus == bus) manager->sendNmt(cmd, static_cast<int>(i), t);
            } else {
                const int idx = manager->indexOf(bus, nodeId);
                if (idx < 0) return bad();
                manager->sendNmt(cmd, idx, t);
            }
            changes(t, "console NMT command " + nmtCommandName(cmd));
            return;
        }
        if (c.function == CobFunction::Sync) {
            if (f.len > 1) return bad();
            sync(bus, t);
            return;
        }
        if (isConsoleHeartbeat(c)) return;
        const int idx = manager->indexOf(bus, c.node);
        if (idx < 0) return bad();
        if (c.function == CobFunction::Rpdo1) {
            std::uint16_t cw = 0;
            if (!decodeRigCommand(layout, static_cast<std::size_t>(idx), f, command, cw)) return bad();
            commandSeen[static_cast<std::size_t>(idx)] = true;
            return;
        }
        if (c.function == CobFunction::SdoRx) {
            canopen::Sdo s;
            if (f.len != 8 || !canopen::decodeSdo(f, s)) return bad();
            return;
        }
        bad();
    }

    static std::string nmtCommandName(canopen::NmtCommand c)
    {
        switch (c) {
        case canopen::NmtCommand::Start: return "start";
        case canopen::NmtCommand::Stop: return "stop";
        case canopen::NmtCommand::EnterPreOperational: return "enter pre-operational";
        case canopen::NmtCommand::ResetNode: return "reset node";
        case canopen::NmtCommand::ResetCommunication: return "reset communication";
        }
        return "unknown";
    }

    void input(int bus, const can::CanFrame& f, std::int64_t t)
    {
        const canopen::CobId c = canopen::classifyCobId(f.id, layout.syncCobId);
        const int idx = c.node == 0 ? -1 : manager->indexOf(bus, c.node);
        if (!f.error && !f.extended && !f.rtr && c.function == canopen::CobFunction::SdoTx && idx >= 0) {
            // An SDO answer: offline no transfer is pending, so the manager would call it "not
            // for us". Decoded here; an abort is worth an event.
            canopen::Sdo s;
            if (f.len != 8) {
                ++ownMalformed[static_cast<std::size_t>(canopen::MalformedKind::WrongDlc)];
            } else if (!canopen::decodeSdo(f, s)) {
                ++ownMalformed[static_cast<std::size_t>(canopen::MalformedKind::InvalidContent)];
            } else if (s.kind == canopen::SdoKind::Abort) {
                ++report.sdoAborts;
                event(t, SessionEventKind::Note,
                      "SDO abort from " + manager->describeNode(static_cast<std::size_t>(idx)) + " on " +
                          hex(s.index, 4) + ":" + std::to_string(s.subIndex) + ": " + hex(s.data, 8) + " " +
                          canopen::describeSdoAbort(s.data));
            }
            manager->processInput(t); // heartbeat timeouts up to now
            changes(t, {});
            return;
        }
        feeds[static_cast<std::size_t>(bus)]->put(f);
        manager->processInput(t);
        changes(t, {});
    }

    void changes(std::int64_t t, const std::string& cause)
    {
        for (std::size_t i = 0; i < manager->nodeCount(); ++i) {
            const canopen::NodeRuntime& n = manager->node(i);
            const auto who = [&] { return manager->describeNode(i); }; // only when there is news
            if (n.heartbeat.bootUps() != lastBootUps[i]) {
                lastBootUps[i] = n.heartbeat.bootUps();
                ++report.bootUps;
                event(t, SessionEventKind::Note, "boot-up of " + who());
            }
            if (n.heartbeat.losses() != lastLosses[i]) {
                lastLosses[i] = n.heartbeat.losses();
                ++report.heartbeatLosses;
                char text[120];
                std::snprintf(text, sizeof text, "heartbeat lost: %s (nothing for %.0f ms)", who().c_str(),
                              static_cast<double>(n.heartbeat.timeoutNs()) * 1e-6);
                event(t, SessionEventKind::Fault, text, 0, 0, static_cast<double>(n.heartbeat.timeoutNs()) * 1e-9);
            }
            if (n.nmt != lastNmt[i]) {
                ++report.nmtChanges;
                event(t, SessionEventKind::Note,
                      who() + ": NMT " + toString(lastNmt[i]) + " -> " + toString(n.nmt) +
                          (cause.empty() ? std::string(" (heartbeat)") : " (" + cause + ")"),
                      static_cast<std::uint8_t>(lastNmt[i]), static_cast<std::uint8_t>(n.nmt));
                lastNmt[i] = n.nmt;
            }
            if (layout.nodes[i].isDrive() && n.drive.known() && n.drive.state() != lastDrive[i]) {
                event(t, SessionEventKind::Note,
                      who() + ": CiA 402 " + canopen::toString(lastDrive[i]) + " -> " +
                          canopen::toString(n.drive.state()),
                      static_cast<std::uint8_t>(lastDrive[i]), static_cast<std::uint8_t>(n.drive.state()));
                lastDrive[i] = n.drive.state();
            }
        }
        const canopen::EmcyHistory& h = manager->emcyHistory();
        if (h.total() != lastEmcyTotal) {
            const std::uint64_t fresh = std::min<std::uint64_t>(h.total() - lastEmcyTotal, h.size());
            for (std::size_t k = h.size() - fresh; k < h.size(); ++k) {
                const canopen::EmcyRecord& r = h.at(k);
                const int idx = manager->indexOf(r.bus, r.nodeId);
                const std::string who =
                    idx >= 0 ? manager->describeNode(static_cast<std::size_t>(idx)) : "node " + hex(r.nodeId, 2);
                ++report.emcyFrames;
                if (r.emcy.errorCode == 0) {
                    event(t, SessionEventKind::FaultCleared, "EMCY from " + who + ": error reset", 0, 0, 0,
                          r.emcy.errorRegister);
                } else {
                    event(t, SessionEventKind::Fault,
                          "EMCY from " + who + ": " + hex(r.emcy.errorCode, 4) + " " +
                              canopen::describeEmcy(r.emcy.errorCode) + " (error register " +
                              hex(r.emcy.errorRegister, 2) + ")",
                          0, 0, r.emcy.errorCode, r.emcy.errorRegister);
                }
            }
            lastEmcyTotal = h.total();
        }
        for (std::size_t b = 0; b < lastBusOff.size(); ++b) {
            const std::uint8_t off = manager->busOff(static_cast<int>(b)) ? 1 : 0;
            if (off == lastBusOff[b]) continue;
            lastBusOff[b] = off;
            event(t, off ? SessionEventKind::Fault : SessionEventKind::FaultCleared,
                  "bus '" + layout.buses[b].name + "' (" + layout.buses[b].interface + ") " +
                      (off ? "bus-off" : "recovered from bus-off"));
        }
    }

    void sync(int bus, std::int64_t t)
    {
        ++report.buses[static_cast<std::size_t>(bus)].syncs;
        auto& pending = syncPending[static_cast<std::size_t>(bus)];
        if (pending) {
            // A second SYNC on this bus before the others sent theirs: a gap in some trace.
            ++report.syncMismatch;
            closeCycle();
        }
        bool any = false;
        for (auto p : syncPending)
            any = any || p;
        cycleNs = any ? std::min(cycleNs, t) : t;
        pending = 1;
        for (std::size_t b = 0; b < syncPending.size(); ++b)
            if (busSeen[b] && !syncPending[b]) return;
        closeCycle();
    }

    bool drivesEnabled() const
    {
        bool any = false;
        for (std::size_t i = 0; i < kRigNodeCount; ++i) {
            const NodeLayout& n = layout.nodes[i];
            if (!busSeen[static_cast<std::size_t>(n.bus)]) continue;
            const auto& rt = manager->node(i);
            const bool ok =
                n.isDrive() ? rt.pdoSeen && rt.drive.state() == canopen::Cia402State::OperationEnabled : rt.pdoSeen;
            if (!ok) return false;
            any = true;
        }
        return any;
    }

    void closeCycle()
    {
        std::fill(syncPending.begin(), syncPending.end(), 0);
        const std::int64_t t = cycleNs;
        if (!started) {
            if (!drivesEnabled()) {
                ++report.activationCycles;
                resetCommand();
                return;
            }
            started = true;
            report.started = true;
            t0Ns = t;
            report.startWallTime = static_cast<double>(t) * 1e-9;
            flushHeld(t0Ns);
        }
        // A cycle whose SYNC is earlier than the last sample's (a trace whose time stamps go back)
        // is not stored: the samples of a session are in time order, the replay relies on it.
        if (report.samples > 0 && t < lastCycleNs) {
            ++report.reversedCycles;
            resetCommand();
            return;
        }
        RigState st{};
        fillRigState(layout, *manager, t, t0Ns, 0, st);
        const auto seen = [&](RigNode n) { return busSeen[static_cast<std::size_t>(layout.node(n).bus)] != 0; };
        const auto idx = [](RigNode n) { return static_cast<std::size_t>(n); };
        for (std::size_t i = 0; i < kRigNodeCount; ++i) {
            if (layout.nodes[i].isDrive() && busSeen[static_cast<std::size_t>(layout.nodes[i].bus)] &&
                !commandSeen[i]) {
                ++report.missingCommands;
            }
        }
        ControlSample s{};
        s.time = static_cast<double>(t - t0Ns) * 1e-9;
        MeasuredParts parts;
        for (std::size_t m = 0; m < 4; ++m)
            parts.masterJoint[m] = seen(static_cast<RigNode>(idx(RigNode::MasterJoint1) + m));
        parts.slaveLegs = seen(RigNode::SlaveLeg1);
        parts.needleDepth = seen(RigNode::NeedleDrive);
        writePose(measurePose(cc.master, cc.slave, st, tracker, parts), s);
        s.handlePosition = seen(RigNode::MasterHandle) ? st.handlePosition : kNaN;
        if (parts.slaveLegs)
            s.legLength = st.legLength;
        else
            s.legLength.fill(kNaN);
        s.needleDepth = parts.needleDepth ? st.needleDepth : kNaN;
        s.forceRaw = seen(RigNode::ForceSensor) ? st.needleForce : kNaN;
        s.legTarget = command.legTarget;
        s.needleDepthTarget = command.needleDepthTarget;
        s.handleForceCommand = command.handleForce;
        s.masterTorqueCommand = command.masterJointTorque;
        s.forceFiltered = kNaN;
        s.mode = SafetyState::Off;
        s.teleopMode = 0;
        s.step = ProcedureStep::SetTargetAndEntry;
        s.clampFlags = 0;
        s.periodError = 0;
        if (report.samples > 0) {
            s.periodError = static_cast<double>(t - lastCycleNs) * 1e-9 - layout.period;
            if (s.periodError < -0.25 * layout.period) ++report.fastSyncs;
            report.maxPeriodError = std::max(report.maxPeriodError, std::abs(s.periodError));
        }
        s.computeTime = kNaN;
        lastCycleNs = t;
        lastSampleTime = s.time;
        ++report.samples;
        report.duration = s.time;
        resetCommand();
        sampleSink(s);
    }

    void finish()
    {
        if (!started) flushHeld(firstRecordNs);
        const auto& m = manager->statistics().malformed;
        report.malformedTotal = 0;
        for (std::size_t k = 0; k < canopen::kMalformedKindCount; ++k) {
            report.malformed[k] = m[k] + ownMalformed[k];
            report.malformedTotal += report.malformed[k];
        }
        std::string text = "rebuilt from the CAN trace: " + std::to_string(report.records) + " records, " +
                           std::to_string(report.malformedTotal) + " malformed frames";
        std::string kinds;
        for (std::size_t k = 0; k < canopen::kMalformedKindCount; ++k) {
            if (report.malformed[k] == 0) continue;
            kinds += (kinds.empty() ? "" : ", ") +
                     std::string(canopen::toString(static_cast<canopen::MalformedKind>(k))) + " " +
                     std::to_string(report.malformed[k]);
        }
        if (!kinds.empty()) text += " (" + kinds + ")";
        if (report.badOutputs) text += ", " + std::to_string(report.badOutputs) + " undecodable console frames";
        note(text, {static_cast<double>(report.malformedTotal), static_cast<double>(report.records)});
        // The time stamps in a note of their own: an event's reason holds 119 characters.
        std::string times;
        if (report.timeReversals)
            times = std::to_string(report.timeReversals) + " trace records earlier than the one before on their bus";
        if (report.equalTimes)
            times += (times.empty() ? "" : ", ") + std::to_string(report.equalTimes) +
                     " SYNCs with the same time as the SYNC before";
        if (report.reversedCycles)
            times += (times.empty() ? "" : ", ") + std::to_string(report.reversedCycles) +
                     " cycles earlier than the sample before (not stored)";
        if (!times.empty())
            note(times, {static_cast<double>(report.timeReversals), static_cast<double>(report.equalTimes)});
    }

    void note(const std::string& text, std::array<double, 2> value)
    {
        SessionEvent e;
        e.kind = SessionEventKind::Note;
        e.time = started ? lastSampleTime : 0;
        e.value = {value[0], value[1]};
        e.setReason(text.c_str());
        ++report.events;
        eventSink(e);
    }
};

TraceRebuilder::TraceRebuilder(const Json& config, SampleSink samples, EventSink events)
    : impl_(std::make_unique<Impl>(config, std::move(samples), std::move(events)))
{
}
Result<std::unique_ptr<TraceRebuilder>> TraceRebuilder::create(const Json& config, SampleSink samples, EventSink events)
{
    return configResult([&] {
        return std::unique_ptr<TraceRebuilder>(new TraceRebuilder(config, std::move(samples), std::move(events)));
    });
}
TraceRebuilder::~TraceRebuilder() = default;
void TraceRebuilder::setUseDirectionMarks(bool use)
{
    impl_->useMarks = use;
}
void TraceRebuilder::feed(const can::TraceRecord& record)
{
    impl_->feed(record);
}
std::uint64_t TraceRebuilder::feedCandump(std::istream& in)
{
    can::CandumpReader reader(in);
    can::TraceRecord r;
    std::uint64_t refused = 0;
    for (;;) {
        const Result<bool> more = reader.next(r);
        if (!more) {
            ++refused; // a refused line: the reader goes on with the next one
            continue;
        }
        if (!*more) break;
        feed(r);
    }
    return refused;
}
void TraceRebuilder::finish()
{
    impl_->finish();
}
const TraceRebuildReport& TraceRebuilder::report() const
{
    return impl_->report;
}
const RigLayout& TraceRebuilder::layout() const
{
    return impl_->layout;
}

Status mergeCandumpFiles(const std::vector<std::string>& paths,
                         const std::function<void(const can::TraceRecord&)>& sink, std::uint64_t* nonMonotonic)
{
    struct Input {
        std::string path;
        std::unique_ptr<std::ifstream> stream;
        std::unique_ptr<can::CandumpReader> reader;
        can::TraceRecord record;
        bool has = false;
        std::int64_t lastNs = std::numeric_limits<std::int64_t>::min();
    };
    std::vector<Input> in(paths.size());
    const auto advance = [&](Input& f) -> Status {
        const Result<bool> more = f.reader->next(f.record);
        // Named with the file: "T.log: line 12: identifier '12G' is not hexadecimal".
        if (!more) return Error{f.path + ": " + more.error().what, more.error().why};
        f.has = *more;
        if (f.has) {
            if (f.record.frame.timestampNs < f.lastNs && nonMonotonic) ++*nonMonotonic;
            f.lastNs = f.record.frame.timestampNs;
        }
        return {};
    };
    for (std::size_t i = 0; i < paths.size(); ++i) {
        in[i].path = paths[i];
        in[i].stream = std::make_unique<std::ifstream>(paths[i], std::ios::binary);
        if (!*in[i].stream) return Error{paths[i], "cannot open the trace"};
        in[i].reader = std::make_unique<can::CandumpReader>(*in[i].stream);
        if (Status s = advance(in[i]); !s) return s;
    }
    for (;;) {
        Input* best = nullptr;
        for (auto& f : in) {
            if (!f.has) continue;
            if (!best) {
                best = &f;
                continue;
            }
            const std::int64_t a = f.record.frame.timestampNs, b = best->record.frame.timestampNs;
            const bool fTx = f.record.direction == can::TraceDirection::Tx;
            const bool bTx = best->record.direction == can::TraceDirection::Tx;
            if (a < b || (a == b && !fTx && bTx)) best = &f;
        }
        if (!best) return {};
        sink(best->record);
        if (Status s = advance(*best); !s) return s;
    }
}

namespace {

/// Samples and events handed from the rebuild to the recorder thread, bounded: the rebuild waits
/// while the recorder catches up (offline, nothing is real-time here).
class HandOver final : public SampleSource, public EventSource {
public:
    explicit HandOver(std::size_t capacity) : capacity_(capacity) {}
    void push(const ControlSample& s)
    {
        std::unique_lock lock(mutex_);
        space_.wait(lock, [&] { return samples_.size() < capacity_ || closed_; });
        samples_.push_back(s);
    }
    void push(const SessionEvent& e)
    {
        std::lock_guard lock(mutex_);
        events_.push_back(e);
    }
    void close()
    {
        std::lock_guard lock(mutex_);
        closed_ = true;
        space_.notify_all();
    }
    std::size_t pop(std::span<ControlSample> out) override
    {
        std::lock_guard lock(mutex_);
        const std::size_t n = std::min(out.size(), samples_.size());
        std::copy_n(samples_.begin(), n, out.begin());
        samples_.erase(samples_.begin(), samples_.begin() + static_cast<std::ptrdiff_t>(n));
        space_.notify_all();
        return n;
    }
    std::size_t pop(std::span<SessionEvent> out) override
    {
        std::lock_guard lock(mutex_);
        const std::size_t n = std::min(out.size(), events_.size());
        std::copy_n(events_.begin(), n, out.begin());
        events_.erase(events_.begin(), events_.begin() + static_cast<std::ptrdiff_t>(n));
        return n;
    }

private:
    std::size_t capacity_;
    std::mutex mutex_;
    std::condition_variable space_;
    std::deque<ControlSample> samples_;
    std::deque<SessionEvent> events_;
    bool closed_ = false;
};

/// Every trace a regular file (a FIFO would be opened twice: its writer killed by SIGPIPE, the
/// second open blocking forever), and the output none of the inputs (with --overwrite it would
/// be destroyed before it is read) and a regular file (core/text/output_path: the check every
/// command that writes a file makes).
Status checkTraceInputs(const std::vector<std::string>& tracePaths, const TraceSessionOptions& options)
{
    OutputPathRules rules{"--out", {}, false, options.overwrite};
    for (const auto& p : tracePaths) {
        struct stat st {};
        if (::stat(p.c_str(), &st) != 0) return Error{p, std::string("cannot open the trace: ") + std::strerror(errno)};
        if (!S_ISREG(st.st_mode))
            return Error{p, "not a regular file (a trace is read from a file: save a pipe to one first)"};
        std::ifstream probe(p, std::ios::binary);
        if (!probe) return Error{p, "cannot open the trace"};
        rules.inputs.push_back({"the trace", p});
    }
    for (const auto& p : options.protectedInputs)
        rules.inputs.push_back({"the input", p});
    return checkOutputPath(options.outPath, rules);
}

/// The session file and what SQLite keeps beside it.
void removeSessionFiles(const std::string& path)
{
    for (const char* suffix : {"", "-wal", "-shm", "-journal"})
        std::remove((path + suffix).c_str());
}

/// Where the rebuild writes before the rename: beside `out` (same file system), hidden, named
/// by the process (two rebuilds into the same --out do not share it).
std::string buildingPathFor(const std::string& out)
{
    const auto slash = out.find_last_of('/');
    const std::string dir = slash == std::string::npos ? std::string() : out.substr(0, slash + 1);
    const std::string base = slash == std::string::npos ? out : out.substr(slash + 1);
    return dir + "." + base + ".rebuilding-" + std::to_string(::getpid());
}

/// The complete session at `building` replaces `out`: the old file's WAL and shared-memory
/// files go first (SQLite would otherwise read a stale -wal beside the new file).
Status putSessionInPlace(const std::string& building, const std::string& out)
{
    for (const char* suffix : {"-wal", "-shm", "-journal"})
        std::remove((out + suffix).c_str());
    if (::rename(building.c_str(), out.c_str()) != 0) {
        const std::string why = std::strerror(errno);
        removeSessionFiles(building);
        return Error{out, "cannot put the rebuilt session in place (" + why + "); nothing changed there"};
    }
    return {};
}

/// A trace whose SYNC runs clearly faster than can.period_us was taken with another profile.
Status checkSyncPeriod(const TraceRebuildReport& r, const RigLayout& layout)
{
    if (r.samples < 10 || r.fastSyncs * 2 <= r.samples) return {};
    const double mean = r.duration / static_cast<double>(r.samples - 1);
    char text[256];
    std::snprintf(text, sizeof text,
                  "the trace's SYNC comes every %.3g ms on average (%llu of %llu intervals shorter than 3/4 of the "
                  "period), the configuration's can.period_us is %.0f: the trace was taken with another profile",
                  mean * 1e3, static_cast<unsigned long long>(r.fastSyncs),
                  static_cast<unsigned long long>(r.samples - 1), layout.period * 1e6);
    return Error{"", text};
}

/// Every record of the merged traces fed to the rebuilder, then the SYNC period checked. The
/// rebuilder's TraceContradiction (thrown from inside the merge's callback) becomes the Error here.
Status feedTraces(const std::vector<std::string>& tracePaths, TraceRebuilder& rebuilder, std::uint64_t& nonMonotonic)
{
    try {
        const Status merged = mergeCandumpFiles(
            tracePaths, [&](const can::TraceRecord& r) { rebuilder.feed(r); }, &nonMonotonic);
        if (!merged) return Error{kUnreadableTrace, merged.error().message()};
        rebuilder.finish();
        return checkSyncPeriod(rebuilder.report(), rebuilder.layout());
    } catch (const TraceContradiction& e) { // thrown by the rebuilder inside the merge's callback
        return Error{"", e.what()};
    }
}

std::string joined(const std::vector<std::string>& v, const char* sep)
{
    std::string s;
    for (const auto& x : v)
        s += (s.empty() ? "" : sep) + x;
    return s;
}

} // namespace

Result<TraceRebuildReport> rebuildSessionFromTraces(const std::vector<std::string>& tracePaths, const Json& config,
                                                    const TraceSessionOptions& options)
{
    if (tracePaths.empty()) return Error{"", "no trace file given"};
    if (Status inputs = checkTraceInputs(tracePaths, options); !inputs) return inputs.error();
    HandOver hand(8192);
    Result<std::unique_ptr<TraceRebuilder>> made = TraceRebuilder::create(
        config, [&](const ControlSample& s) { hand.push(s); }, [&](const SessionEvent& e) { hand.push(e); });
    if (!made) return made.error();
    TraceRebuilder& rebuilder = **made;

    rebuilder.setUseDirectionMarks(options.useDirectionMarks);
    // The session is built beside --out under a name of its own and put in place by a rename
    // only when it is complete: a failed rebuild with --overwrite leaves the old session intact.
    if (!options.overwrite && std::filesystem::exists(options.outPath))
        return Error{options.outPath, "a file of that name exists (refusing to overwrite)"};
    const std::string building = buildingPathFor(options.outPath);
    RecorderOptions ro;
    ro.path = building;
    ro.overwrite = false; // a name no other run uses: never replace anything there
    ro.rigName = options.rigName;
    ro.configJson = options.configText;
    ro.nominalRateHz = 1.0 / rebuilder.layout().period;
    ro.operatorNotes = "rebuilt from the CAN trace " + joined(tracePaths, ", ") +
                       " (needlesteer session from-trace); not on the bus: " + joined(channelsNotRebuilt(), "; ");
    if (!options.operatorNotes.empty()) ro.operatorNotes += ". " + options.operatorNotes;
    ro.pollInterval = std::chrono::milliseconds(2);
    ro.commitInterval = std::chrono::milliseconds(500);
    Recorder recorder(ro, hand, &hand);
    if (Status started = recorder.start(); !started) return started.error();
    const auto abandon = [&] {
        hand.close();
        recorder.stop();
        removeSessionFiles(building);
    };
    std::uint64_t nonMonotonic = 0;
    Status fed;
    try {
        fed = feedTraces(tracePaths, rebuilder, nonMonotonic);
    } catch (...) { // out of memory (the configuration was read by create()): no file left behind
        abandon();
        throw;
    }
    if (!fed) {
        abandon();
        return fed.error();
    }
    recorder.stop();
    const RecorderStatus st = recorder.status();
    if (st.state != RecorderState::Stopped) return Error{options.outPath, st.message};
    TraceRebuildReport report = rebuilder.report();
    report.nonMonotonic = nonMonotonic;
    // No cycle with the drives enabled: no session (an empty file would only mislead), and an
    // old one at --out stays.
    if (!report.started) {
        removeSessionFiles(building);
        return report;
    }
    if (Status placed = putSessionInPlace(building, options.outPath); !placed) return placed.error();
    return report;
}

} // namespace ns::rig
