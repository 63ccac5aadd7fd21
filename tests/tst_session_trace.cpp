// A session rebuilt offline from the console's CAN traces (hardware/rig/trace_session): a short
// teleoperated run of the simulated stack records its session and traces both buses; the rebuild
// through the console's decoders must give the same measurements and kinematics at the same
// times, the commands within one encoder count / one per-mille of torque, the events of injected
// faults, malformed frames counted and ignored, and a damaged trace refused naming file and line.
#include "core/session/recorder.hpp"
#include "core/session/ring_source.hpp"
#include "core/session/session_reader.hpp"
#include "hardware/rig/trace_session.hpp"
#include "hardware/sim/sim_stack.hpp"
#include "support/test_support.hpp"
#include "support/verify_ok.hpp"

#include <QTemporaryDir>
#include <QtTest>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace ns;

namespace {

struct Run {
    std::string trace, slaveTrace, session;
    std::uint64_t traceLost = 0;
    double simAtStart = -1; ///< simulated time of the loop's first cycle (session time 0)
};

Json defaultConfig()
{
    const std::string path = test::resourcePath("config/default-rig.json");
    return parseJsonText(test::readFile(path), path).value();
}

/// A short teleoperated run: tare, engage (align), the master tilts, then insert with the
/// handle; faults injected at their times. Records the session and traces both buses.
Run runStack(const std::string& dir, double seconds, std::vector<std::pair<std::string, double>> faults = {})
{
    Run r;
    r.trace = dir + "/T.log";
    r.session = dir + "/S.db";
    const Json config = defaultConfig();
    sim::SimStackOptions so;
    so.tracePath = r.trace;
    so.realTimeScheduling = false;
    const auto stackOwner = ns::test::valueOf(sim::SimStack::create(config, so));
    sim::SimStack& stack = *stackOwner;
    r.slaveTrace = sim::tracePathFor(r.trace, stack.simRig().layout().buses[1].name, 1);
    if (const ns::Status booted = stack.boot(); !booted.ok())
        qFatal("boot failed: %s", booted.error().message().c_str());
    const double handle0 = stack.simRig().groundTruth().handlePosition;
    int phase = 0;
    stack.setWorldHook([&](double t) {
        if (r.simAtStart < 0) r.simAtStart = t;
        for (auto& [spec, at] : faults) {
            if (at >= 0 && t >= at) {
                if (const ns::Status injected = stack.simRig().inject(spec); !injected.ok())
                    qWarning("inject %s: %s", spec.c_str(), injected.error().message().c_str());
                at = -1;
            }
        }
        auto& op = stack.simRig().virtualOperator();
        if (phase == 0 && t > 0.05) {
            stack.loop().sendCommand({OperatorAction::Tare, 0, {}});
            ++phase;
        } else if (phase == 1 && t > 0.35) {
            stack.loop().sendCommand({OperatorAction::Engage, 0, {}});
            ++phase;
        } else if (phase == 2 && t > 0.5) {
            const double u = t - 0.5;
            op.setTargetPose(Vec3(0.08 * std::sin(2.0 * u), 0.05 * std::sin(3.0 * u), 0.0), handle0);
            if (u > 0.8) {
                stack.loop().sendCommand({OperatorAction::SelectInsert, 0, {}});
                ++phase;
            }
        } else if (phase == 3) {
            op.setTargetPose(Vec3(0.08 * std::sin(1.6), 0.05 * std::sin(2.4), 0.0),
                             handle0 + 0.02 * std::min(1.0, t - 1.3));
        }
        if (t >= seconds) stack.loop().requestStop();
    });
    RingSampleSource<ControlLoop::SampleRing> samples(stack.loop().samples());
    RingEventSource<ControlLoop::EventRing> events(stack.loop().events());
    RecorderOptions ro;
    ro.path = r.session;
    ro.configJson = config.dump(2);
    ro.nominalRateHz = 1.0 / stack.period();
    Recorder recorder(ro, samples, &events);
    test::require(recorder.start());
    stack.start();
    stack.loop().join();
    recorder.stop();
    for (auto* t : stack.traces()) {
        t->close();
        r.traceLost += t->traceStats().overflow;
    }
    return r;
}

std::vector<ControlSample> allSamples(const std::string& path)
{
    SessionReader reader = test::valueOf(SessionReader::open(path));
    return test::valueOf(reader.samples(-1e9, 1e9));
}

Result<rig::TraceRebuildReport> tryRebuild(const std::vector<std::string>& traces, const std::string& out,
                                           bool marks = true)
{
    rig::TraceSessionOptions o;
    o.useDirectionMarks = marks;
    o.outPath = out;
    o.overwrite = true;
    o.configText = defaultConfig().dump(2);
    return rig::rebuildSessionFromTraces(traces, defaultConfig(), o);
}

/// A rebuild the test needs to go on (fails the test with the error otherwise).
rig::TraceRebuildReport rebuild(const std::vector<std::string>& traces, const std::string& out, bool marks = true)
{
    return test::valueOf(tryRebuild(traces, out, marks));
}

bool hasEvent(const std::vector<SessionEvent>& events, SessionEventKind kind, const std::string& text,
              double* time = nullptr)
{
    for (const auto& e : events) {
        if (e.kind == kind && std::string(e.reason).find(text) != std::string::npos) {
            if (time) *time = e.time;
            return true;
        }
    }
    return false;
}

void copyWithEdit(const std::string& from, const std::string& to,
                  const std::function<void(std::size_t, std::string&, std::ofstream&)>& edit)
{
    std::ifstream in(from);
    std::ofstream out(to);
    std::string line;
    for (std::size_t n = 1; std::getline(in, line); ++n) {
        edit(n, line, out);
        out << line << '\n';
    }
}

#ifdef NDEBUG
constexpr double kSeconds = 2.5;
#else
// Sanitizer builds: shorter, still through engage (with its encoder probe, ~0.12 s) and insert.
constexpr double kSeconds = 2.0;
#endif

} // namespace

class TestSessionTrace : public QObject {
    Q_OBJECT
private:
    QTemporaryDir dir_;
    Run clean_;
    std::string rebuilt_;
    rig::TraceRebuildReport report_;

private slots:
    void initTestCase()
    {
        QVERIFY(dir_.isValid());
        clean_ = runStack(dir_.path().toStdString(), kSeconds);
        QCOMPARE(clean_.traceLost, std::uint64_t{0}); // simulated time: the trace waits for its writer
        rebuilt_ = dir_.path().toStdString() + "/R.db";
        report_ = rebuild({clean_.trace, clean_.slaveTrace}, rebuilt_);
    }

    void rebuiltSamplesMatchTheRecordedSession()
    {
        const auto rec = allSamples(clean_.session);
        const auto reb = allSamples(rebuilt_);
        QVERIFY(report_.started);
        QVERIFY(rec.size() > 1000);
        // Margin: one sample (the rebuild closes a cycle on the SYNC the loop sent; the recorded
        // session has one sample per loop cycle).
        QVERIFY2(std::llabs(static_cast<long long>(rec.size()) - static_cast<long long>(reb.size())) <= 1,
                 (std::to_string(rec.size()) + " recorded, " + std::to_string(reb.size()) + " rebuilt").c_str());
        QCOMPARE(report_.samples, static_cast<std::uint64_t>(reb.size()));
        const std::size_t n = std::min(rec.size(), reb.size());
        double dMaster = 0, dLeg = 0, dDepth = 0, dForce = 0, dTip = 0, dMu = 0, dTime = 0, dLegTarget = 0, dTorque = 0;
        for (std::size_t i = 0; i < n; ++i) {
            const ControlSample &a = rec[i], &b = reb[i];
            dTime = std::max(dTime, std::abs(a.time - b.time));
            for (int m = 0; m < 4; ++m) {
                dMaster = std::max(dMaster, std::abs(a.masterJoint[m] - b.masterJoint[m]));
                dLeg = std::max(dLeg, std::abs(a.legLength[m] - b.legLength[m]));
                dLegTarget = std::max(dLegTarget, std::abs(a.legTarget[m] - b.legTarget[m]));
                dTorque = std::max(dTorque, std::abs(a.masterTorqueCommand[m] - b.masterTorqueCommand[m]));
            }
            for (int k = 0; k < 3; ++k) {
                dTip = std::max(dTip, std::abs(a.tipPosition[k] - b.tipPosition[k]));
                dMu = std::max(dMu, std::abs(a.masterMu[k] - b.masterMu[k]));
            }
            dDepth = std::max(dDepth, std::abs(a.needleDepth - b.needleDepth));
            dForce = std::max(dForce, std::abs(a.forceRaw - b.forceRaw));
            QVERIFY(std::isnan(b.forceFiltered)); // not on the bus
            QCOMPARE(static_cast<int>(b.mode), static_cast<int>(SafetyState::Off));
        }
        char buf[320];
        std::snprintf(buf, sizeof buf,
                      "time %.3g s, master joints %.3g rad, master mu %.3g rad, legs %.3g m, depth %.3g m, "
                      "force %.3g N, tip %.3g m, leg targets %.3g m, joint torques %.3g N m",
                      dTime, dMaster, dMu, dLeg, dDepth, dForce, dTip, dLegTarget, dTorque);
        const std::string all = buf;
        qInfo("max |recorded - rebuilt|: %s", all.c_str());
        // Same counts through the same decoders: equal up to the session codec's quanta
        // (1e-7 rad, 0.1 um, 10 uN); times within the trace's 1 us resolution.
        QVERIFY2(dTime <= 1.5e-6, all.c_str());
        QVERIFY2(dMaster <= 2e-7, all.c_str());
        QVERIFY2(dMu <= 1e-6, all.c_str()); // the same FK from the same angles, warm-started alike
        QVERIFY2(dLeg <= 2e-7, all.c_str());
        QVERIFY2(dDepth <= 2e-7, all.c_str());
        QVERIFY2(dForce <= 2e-5, all.c_str());
        QVERIFY2(dTip <= 1e-6, all.c_str());
        // Commands come back from the RPDOs: one encoder count, one per-mille of rated torque.
        const auto layout = rig::RigLayout::fromJson(defaultConfig());
        const double count = 1.0 / layout.node(RigNode::SlaveLeg1).countsPerUnit;
        const double perMille = layout.node(RigNode::MasterJoint1).ratedTorque / 1000.0;
        QVERIFY2(dLegTarget <= 0.5 * count + 2e-7, all.c_str());
        QVERIFY2(dTorque <= 0.5 * perMille + 2e-6, all.c_str());
        // The run moved: engaged, the slave followed and the needle went in.
        QVERIFY(rec.back().needleDepth > 0.002);
        double legSpan = 0;
        for (const auto& s : rec)
            legSpan = std::max(legSpan, std::abs(s.legLength[0] - rec.front().legLength[0]));
        QVERIFY(legSpan > 1e-4);
    }

    void bootEventsAndCountsAreReported()
    {
        SessionReader reader = test::valueOf(SessionReader::open(rebuilt_));
        const auto& ev = reader.events();
        QVERIFY(hasEvent(ev, SessionEventKind::Note, "boot-up of node 0x11 (slave-leg-1)"));
        QVERIFY(hasEvent(ev, SessionEventKind::Note, "(slave-leg-1): NMT pre-operational -> operational"));
        QVERIFY(hasEvent(ev, SessionEventKind::Note, "(needle-drive): CiA 402 switched-on -> operation-enabled"));
        QVERIFY(hasEvent(ev, SessionEventKind::Note, "0 malformed frames"));
        QCOMPARE(report_.malformedTotal, std::uint64_t{0});
        QCOMPARE(report_.badOutputs, std::uint64_t{0});
        QCOMPARE(report_.syncMismatch, std::uint64_t{0});
        QCOMPARE(report_.missingCommands, std::uint64_t{0});
        QVERIFY(report_.bootUps >= 11); // the simulated nodes announce themselves twice at reset
        for (const char* node :
             {"0x01 (master-joint-1)", "0x05 (master-handle)", "0x15 (needle-drive)", "0x16 (force-sensor)"})
            QVERIFY2(hasEvent(ev, SessionEventKind::Note, std::string("boot-up of node ") + node), node);
        QVERIFY(report_.activationCycles >= 1);
        QVERIFY(report_.buses.size() == 2 && report_.buses[0].syncs == report_.buses[1].syncs);
        QCOMPARE(report_.buses[0].syncs, report_.samples + report_.activationCycles);
        QVERIFY(reader.info().operatorNotes.find("not on the bus") != std::string::npos);
    }

    void injectedFaultsShowTheirEmcyAndHeartbeatEvents()
    {
        QTemporaryDir d;
        const Run r = runStack(d.path().toStdString(), 1.4,
                               {{"drive-fault:slave-leg-2", 0.8}, {"heartbeat-loss:needle-drive", 1.0}});
        const std::string out = d.path().toStdString() + "/R.db";
        const auto rep = rebuild({r.trace, r.slaveTrace}, out);
        QVERIFY(rep.emcyFrames >= 1);
        QVERIFY(rep.heartbeatLosses >= 1);
        SessionReader reb = test::valueOf(SessionReader::open(out));
        double tEmcy = -1, tHb = -1, tState = -1;
        QVERIFY(hasEvent(reb.events(), SessionEventKind::Fault, "EMCY from node 0x12 (slave-leg-2): 0x", &tEmcy));
        QVERIFY(hasEvent(reb.events(), SessionEventKind::Note, "(slave-leg-2): CiA 402 operation-enabled -> fault",
                         &tState));
        QVERIFY(hasEvent(reb.events(), SessionEventKind::Fault, "heartbeat lost: node 0x15 (needle-drive)", &tHb));
        qInfo("rebuilt: EMCY at %.4f s, CiA 402 fault at %.4f s, heartbeat lost at %.4f s", tEmcy, tState, tHb);
        // Injections happen at simulated times; the session starts simAtStart later.
        const double tFault = 0.8 - r.simAtStart, tSilent = 1.0 - r.simAtStart;
        QVERIFY2(tEmcy >= tFault - 0.002 && tEmcy <= tFault + 0.003, std::to_string(tEmcy).c_str());
        QVERIFY(tState >= tEmcy && tState <= tEmcy + 0.003);
        // The consumer timeout: factor x producer period after the last heartbeat before tSilent.
        const auto layout = rig::RigLayout::fromJson(defaultConfig());
        const double timeout = layout.heartbeatTimeoutFactor * layout.nodeHeartbeatPeriod;
        QVERIFY2(tHb >= tSilent + timeout - layout.nodeHeartbeatPeriod - 0.002 && tHb <= tSilent + timeout + 0.002,
                 std::to_string(tHb).c_str());
        // The recorded session saw the same: its samples enter Fault with the EMCY, and its
        // supervisor's heartbeat fault (stamped on the session clock, like the samples) agrees.
        const auto rec = allSamples(r.session);
        double tRecFault = -1;
        for (const auto& s : rec) {
            if (s.mode == SafetyState::Fault) {
                tRecFault = s.time;
                break;
            }
        }
        QVERIFY2(std::abs(tRecFault - tEmcy) <= 0.003,
                 (std::to_string(tRecFault) + " vs " + std::to_string(tEmcy)).c_str());
        SessionReader recReader = test::valueOf(SessionReader::open(r.session));
        double tRecHb = -1;
        for (const auto& e : recReader.events()) {
            const std::string s = e.reason;
            if (e.kind == SessionEventKind::Fault && s.find("heartbeat") != std::string::npos &&
                s.find("needle-drive") != std::string::npos && tRecHb < 0)
                tRecHb = e.time;
        }
        QVERIFY2(tRecHb > 0, "the recorded session has no heartbeat fault of the needle drive");
        QVERIFY2(std::abs(tRecHb - tHb) <= 0.003, (std::to_string(tRecHb) + " vs " + std::to_string(tHb)).c_str());
    }

    void malformedFramesAreCountedAndNotTrusted()
    {
        // Bogus frames inserted into the slave trace: a leg TPDO of the wrong length claiming a
        // far position, an unknown COB-ID, an RTR and an SDO answer of the wrong length.
        const std::string bad = dir_.path().toStdString() + "/T.bad.slave.log";
        std::size_t inserted = 0;
        copyWithEdit(clean_.slaveTrace, bad, [&](std::size_t n, std::string& line, std::ofstream& out) {
            if (n % 1000 != 500) return;
            const std::string stamp = line.substr(0, line.find(')') + 1);
            out << stamp << " vcan-slave 191#FF0FFFFF7F R\n"; // leg 1, 5 bytes instead of 6
            out << stamp << " vcan-slave 123#00 R\n";
            out << stamp << " vcan-slave 192#R R\n";
            out << stamp << " vcan-slave 591#43 R\n";
            inserted += 4;
        });
        const std::string out = dir_.path().toStdString() + "/R.bad.db";
        const auto rep = rebuild({clean_.trace, bad}, out);
        using K = canopen::MalformedKind;
        const auto count = [&](K k) { return rep.malformed[static_cast<std::size_t>(k)]; };
        QCOMPARE(count(K::WrongDlc), static_cast<std::uint64_t>(inserted / 2)); // the TPDO and the SDO answer
        QCOMPARE(count(K::UnknownCobId), static_cast<std::uint64_t>(inserted / 4));
        QCOMPARE(count(K::Unsupported), static_cast<std::uint64_t>(inserted / 4));
        QCOMPARE(rep.malformedTotal, static_cast<std::uint64_t>(inserted));
        // Nothing of them reached the samples.
        const auto a = allSamples(rebuilt_), b = allSamples(out);
        QCOMPARE(a.size(), b.size());
        for (std::size_t i = 0; i < a.size(); ++i)
            QVERIFY(a[i].legLength == b[i].legLength && a[i].legLength[1] == b[i].legLength[1]);
        SessionReader reader = test::valueOf(SessionReader::open(out));
        QVERIFY(hasEvent(reader.events(), SessionEventKind::Note,
                         std::to_string(inserted) + " malformed frames (wrong-dlc"));
    }

    void withoutDirectionMarksTheCobIdTellsTheConsolesFrames()
    {
        // A plain candump (no T/R marks), and the nodes' side of the bus (marks inverted) read
        // with --ignore-direction: the same session.
        const std::string d = dir_.path().toStdString();
        std::size_t lines = 0;
        const auto strip = [&](std::size_t, std::string& line, std::ofstream&) {
            if (line.size() > 2 && line[line.size() - 2] == ' ') line.resize(line.size() - 2);
            ++lines;
        };
        const auto invert = [](std::size_t, std::string& line, std::ofstream&) {
            char& c = line.back();
            c = c == 'T' ? 'R' : 'T';
        };
        copyWithEdit(clean_.trace, d + "/P.log", strip);
        copyWithEdit(clean_.slaveTrace, d + "/P.slave.log", strip);
        copyWithEdit(clean_.trace, d + "/N.log", invert);
        copyWithEdit(clean_.slaveTrace, d + "/N.slave.log", invert);
        const auto plain = rebuild({d + "/P.log", d + "/P.slave.log"}, d + "/R.plain.db");
        const auto nodes = rebuild({d + "/N.log", d + "/N.slave.log"}, d + "/R.nodes.db", false);
        QCOMPARE(plain.records, static_cast<std::uint64_t>(lines));
        const auto a = allSamples(rebuilt_), b = allSamples(d + "/R.plain.db"), c = allSamples(d + "/R.nodes.db");
        QCOMPARE(b.size(), a.size());
        QCOMPARE(c.size(), a.size());
        for (std::size_t i = 0; i < a.size(); ++i) {
            QVERIFY(a[i].time == b[i].time && a[i].legLength == b[i].legLength && a[i].legTarget == b[i].legTarget);
            QVERIFY(a[i].masterJoint == c[i].masterJoint && a[i].masterTorqueCommand == c[i].masterTorqueCommand);
        }
        QCOMPARE(plain.framesOut, report_.framesOut);
        QCOMPARE(nodes.framesOut, report_.framesOut);
        QCOMPARE(plain.malformedTotal + nodes.malformedTotal + plain.badOutputs + nodes.badOutputs, std::uint64_t{0});
        // Read by their (inverted) marks, the nodes' traces make no session: their "outputs"
        // are TPDOs, which do not decode as the console's commands.
        const auto wrong = rebuild({d + "/N.log", d + "/N.slave.log"}, d + "/R.wrong.db");
        QVERIFY(!wrong.started);
        QVERIFY(wrong.badOutputs > 0);
    }

    void oneBusAloneRebuildsItsChannels()
    {
        const std::string out = dir_.path().toStdString() + "/R.master.db";
        const auto rep = rebuild({clean_.trace}, out);
        QVERIFY(rep.started);
        const auto rec = allSamples(clean_.session), reb = allSamples(out);
        QVERIFY(std::llabs(static_cast<long long>(rec.size()) - static_cast<long long>(reb.size())) <= 1);
        for (std::size_t i = 0; i < std::min(rec.size(), reb.size()); i += 97) {
            QVERIFY(std::abs(rec[i].masterJoint[2] - reb[i].masterJoint[2]) <= 2e-7);
            QVERIFY(std::abs(rec[i].handlePosition - reb[i].handlePosition) <= 2e-7);
            QVERIFY(std::isnan(reb[i].legLength[0]) && std::isnan(reb[i].needleDepth) && std::isnan(reb[i].forceRaw));
            QVERIFY(std::isnan(reb[i].legTarget[0]));
        }
    }

    void damagedTraceLineIsRefusedNamingFileAndLine()
    {
        const std::string damaged = dir_.path().toStdString() + "/T.damaged.log";
        copyWithEdit(clean_.trace, damaged, [](std::size_t n, std::string& line, std::ofstream&) {
            if (n == 1234) line = "(1797109296.645040) vcan-master 7G1#00 R";
        });
        const std::string out = dir_.path().toStdString() + "/R.damaged.db";
        const Result<rig::TraceRebuildReport> unreadable = tryRebuild({damaged, clean_.slaveTrace}, out);
        QVERIFY(!unreadable);
        QCOMPARE(unreadable.error().what, std::string(rig::kUnreadableTrace));
        const std::string& what = unreadable.error().why;
        QVERIFY2(what.find(damaged + ": line 1234: ") == 0, what.c_str());
        QVERIFY2(what.find("7G1") != std::string::npos, what.c_str());
        QVERIFY(!std::filesystem::exists(out)); // no half-written session left behind
        // A missing file is refused before anything is created.
        const std::string missing = test::errorText(tryRebuild({dir_.path().toStdString() + "/nothing.log"}, out));
        QVERIFY2(missing.find("nothing.log: cannot open the trace") != std::string::npos, missing.c_str());
        QVERIFY(!std::filesystem::exists(out));
    }

    // A configuration the rebuilder cannot read is an Error naming the field (it was a
    // ConfigError thrown through rebuildSessionFromTraces), and nothing is written.
    void unreadableConfigurationIsAnErrorNamingTheField()
    {
        Json config = defaultConfig();
        config["can"]["period_us"] = -5;
        const auto made = rig::TraceRebuilder::create(
            config, [](const ControlSample&) {}, [](const SessionEvent&) {});
        QVERIFY(!made);
        QCOMPARE(made.error().what, std::string("can.period_us"));
        QVERIFY2(!made.error().why.empty(), made.error().message().c_str());
        rig::TraceSessionOptions o;
        o.outPath = dir_.path().toStdString() + "/R.badconfig.db";
        const Result<rig::TraceRebuildReport> r = rig::rebuildSessionFromTraces({clean_.trace}, config, o);
        QVERIFY(!r);
        QCOMPARE(r.error().message(), made.error().message());
        QVERIFY(!std::filesystem::exists(o.outPath));
    }

    // Found by fuzz_trace_session: a trace whose SYNC times go back (fed in file order, as the
    // fuzzer does) gave samples out of time order. Such a cycle is now dropped and counted.
    void cyclesBackInTimeAreNotStored()
    {
        const std::string input =
            std::string(NEEDLESTEER_SOURCE_DIR) + "/tests/fuzz/corpus/fuzz_trace_session/regression-sync-back-in-time";
        const std::string bytes = test::readFile(input);
        QVERIFY(bytes.size() > 1);
        std::uint64_t samples = 0;
        double last = -1;
        bool ordered = true;
        auto made = rig::TraceRebuilder::create(
            defaultConfig(),
            [&](const ControlSample& s) {
                ++samples;
                ordered = ordered && s.time >= last;
                last = s.time;
            },
            [](const SessionEvent&) {});
        QVERIFY(made.ok());
        rig::TraceRebuilder& rebuilder = **made;
        rebuilder.setUseDirectionMarks(bytes[0] & 1);
        std::istringstream in(bytes.substr(1));
        rebuilder.feedCandump(in);
        rebuilder.finish();
        QVERIFY(samples > 0);
        QVERIFY(ordered);
        QVERIFY(rebuilder.report().reversedCycles >= 1);
        QCOMPARE(rebuilder.report().samples, samples);
    }
};

QTEST_GUILESS_MAIN(TestSessionTrace)
#include "tst_session_trace.moc"
