#pragma once
// A session rebuilt offline from candump traces of the console's buses (`needlesteer session
// from-trace`): the frames go through the console's own decoders (a CanopenManager with the node
// table of the RigLayout, fillRigState / decodeRigCommand of canopen_rig), and every SYNC period
// becomes one ControlSample with the console's kinematics (master FK, slave FK, needle tip).
//
// Cycles. The console sends, each control cycle, its RPDOs then one SYNC on every bus; a cycle of
// the trace ends when every bus seen so far has sent its SYNC. Its inputs are the TPDOs received
// before that (what read() decoded), its outputs the RPDOs sent since the previous cycle. The
// session starts (sample time 0) at the first cycle whose inputs show every drive of the traced
// buses in operation-enabled and every traced node's PDO: activate() stops sending there and the
// loop's first cycle follows; the earlier SYNC periods (the activation) are counted, not stored.
//
// Frames the console sent (by the trace's T/R mark, or by COB-ID when there is none: NMT, SYNC,
// RPDO 0x200+id, SDO request 0x600+id, the console heartbeat) are decoded as its outputs; NMT
// commands update the manager's view as sendNmt() does. Everything else is dispatched to the
// manager as received, which counts what it does not trust (wrong DLC, unknown COB-ID, PDO of a
// node not operational, ...) and never decodes it as data. SDO answers are decoded here (no
// transfer is pending offline): aborts become events, bad ones are counted as malformed.
//
// Not on the bus, so not rebuilt (see README.md): the supervisor state (mode = Off), teleop mode
// (0 = disengaged), procedure step (set-target-and-entry), clamp flags (0), the filtered force
// (NaN: the tare is an operator action), compute time (NaN). periodError is the SYNC interval
// minus the nominal period. Commands of a node whose RPDO is missing in a cycle are NaN, and so
// are the measurements of a bus without frames in the trace.
#include "core/config/json_reader.hpp"
#include "core/control/control_cycle.hpp"
#include "core/session/session_types.hpp"
#include "core/text/result.hpp"
#include "hardware/can/candump_log.hpp"
#include "hardware/canopen/canopen_manager.hpp"
#include "hardware/rig/rig_layout.hpp"

#include <array>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace ns::rig {

struct TraceBusCount {
    std::string name;      ///< layout bus name ("master", "slave")
    std::string interface; ///< interface name in the trace
    std::uint64_t frames = 0;
    std::uint64_t syncs = 0;
};

/// What a rebuild read, decoded, refused and produced.
struct TraceRebuildReport {
    std::uint64_t records = 0;          ///< trace lines read
    std::uint64_t foreignInterface = 0; ///< records of interfaces that are no configured bus (skipped)
    std::uint64_t errorFrames = 0;
    std::uint64_t framesOut = 0; ///< frames the console sent
    std::uint64_t framesIn = 0;  ///< frames dispatched to the manager as received
    std::vector<TraceBusCount> buses;
    std::array<std::uint64_t, canopen::kMalformedKindCount> malformed{}; ///< received, per MalformedKind
    std::uint64_t malformedTotal = 0;
    std::uint64_t badOutputs = 0;      ///< console frames of a known kind that did not decode (length, content)
    std::uint64_t syncMismatch = 0;    ///< cycles closed with a SYNC missing on a bus (trace gaps)
    std::uint64_t missingCommands = 0; ///< node commands absent from a cycle (stored as NaN)
    std::uint64_t nonMonotonic = 0;    ///< records whose time went backwards in their file
    std::uint64_t timeReversals = 0;   ///< records earlier than the previous one of their bus (as fed)
    std::uint64_t equalTimes = 0;      ///< SYNCs with exactly the time of the previous SYNC of their bus
    std::uint64_t reversedCycles = 0;  ///< cycles whose SYNC came before the last sample's (not stored)
    std::uint64_t fastSyncs = 0;       ///< SYNC intervals shorter than 3/4 of can.period_us
    std::uint64_t emcyFrames = 0;
    std::uint64_t sdoAborts = 0;
    std::uint64_t heartbeatLosses = 0;
    std::uint64_t bootUps = 0;
    std::uint64_t nmtChanges = 0;
    std::uint64_t activationCycles = 0; ///< SYNC periods before the session start (not stored)
    bool started = false;               ///< the drives reached operation-enabled: samples exist
    std::uint64_t samples = 0;
    std::uint64_t events = 0;
    double startWallTime = 0;  ///< s since the epoch, the first sample's SYNC (the trace's clock)
    double duration = 0;       ///< s, first to last sample
    double maxPeriodError = 0; ///< s, largest |SYNC interval - period|
};

/// The streaming rebuild: feed() the records in time order (per bus in file order); samples and
/// events come out through the callbacks (event times are relative to the session start; events
/// before it are held until it is known and stored at time 0 with their offset in the text).
class TraceRebuilder {
public:
    using SampleSink = std::function<void(const ControlSample&)>;
    using EventSink = std::function<void(const SessionEvent&)>;

    /// The rebuilder for `config`, or the Error naming the field of a section it cannot read
    /// (the "can", "master", "slave" sections...) and why.
    static Result<std::unique_ptr<TraceRebuilder>> create(const Json& config, SampleSink samples, EventSink events);
    ~TraceRebuilder();
    TraceRebuilder(const TraceRebuilder&) = delete;
    TraceRebuilder& operator=(const TraceRebuilder&) = delete;

    /// false: ignore the traces' T/R marks and tell the console's frames by COB-ID alone (for a
    /// trace taken on the nodes' side, e.g. `rig-sim --trace`, whose marks are the other way round).
    void setUseDirectionMarks(bool use);
    void feed(const can::TraceRecord& record);
    /// Feeds every readable line of one candump text in file order, skipping (and counting) the
    /// lines the reader refuses; returns how many it refused. Tolerant: for untrusted bytes (the
    /// fuzz target, the regression inputs it found); the CLI's strict path stops at a bad line.
    std::uint64_t feedCandump(std::istream& in);
    /// Flushes held events and the malformed-frame summary event; call once after the last feed.
    void finish();
    const TraceRebuildReport& report() const;
    const RigLayout& layout() const;

private:
    TraceRebuilder(const Json& config, SampleSink samples, EventSink events); // may throw ConfigError
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// Merges several candump files by time (ties: received frames first, then file order) and
/// hands each record to `sink`; an Error naming the file and line of an unreadable line
/// ("T.log: line 12: ...") or the file that cannot be opened ("T.log: cannot open the trace").
Status mergeCandumpFiles(const std::vector<std::string>& paths,
                         const std::function<void(const can::TraceRecord&)>& sink,
                         std::uint64_t* nonMonotonic = nullptr);

/// Error::what of rebuildSessionFromTraces' Error for a trace it cannot read (a malformed line, a
/// file that cannot be opened); Error::why is mergeCandumpFiles' message (file, line, reason).
inline constexpr const char* kUnreadableTrace = "unreadable trace";

/// TraceRebuilder::feed's refusal of a trace that contradicts the configuration (a CAN FD frame
/// on a classic bus); rebuildSessionFromTraces returns it (and a SYNC at another period) as its
/// Error: refused, no session written.
class TraceContradiction : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct TraceSessionOptions {
    std::string outPath;
    bool overwrite = false;
    std::string configText; ///< stored in the session's config table
    std::string rigName;
    std::string operatorNotes;                ///< appended to the note saying what the session was rebuilt from
    bool useDirectionMarks = true;            ///< see TraceRebuilder::setUseDirectionMarks
    std::vector<std::string> protectedInputs; ///< other inputs (the configuration) --out must not name
};

/// Reads the traces, rebuilds and writes the session with the Recorder; or the Error, nothing
/// written at --out: a trace unreadable (what: kUnreadableTrace), missing, not a regular file or
/// the same file as --out; a trace contradicting the configuration; the output file (what: its
/// path); a configuration the rebuilder cannot read (what: the field). When no cycle had the
/// drives enabled (report.started false) the output file is removed.
Result<TraceRebuildReport> rebuildSessionFromTraces(const std::vector<std::string>& tracePaths, const Json& config,
                                                    const TraceSessionOptions& options);

/// The channels the bus does not carry and what the rebuild stores there (for reports, README).
std::vector<std::string> channelsNotRebuilt();

} // namespace ns::rig
