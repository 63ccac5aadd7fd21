// The safety supervisor: the transition table, each detection and its reaction, latching,
// re-arm refused while the cause persists, drive fault reset, emergency stop, the event stream.
#include "core/safety/supervisor.hpp"
#include "core/safety/transition_table.hpp"

#include <QtTest>
#include <functional>

using namespace ns;

// ns::toString() returns a static name, which QTest would delete[] when printing a failed
// QCOMPARE of such an enum: compare the names instead (readable and safe).
#define QCOMPARE_E(actual, expected) QCOMPARE(QByteArray(toString(actual)), QByteArray(toString(expected)))

Q_DECLARE_METATYPE(std::function<void(SafetyInputs&)>)
Q_DECLARE_METATYPE(ns::FaultKind)
Q_DECLARE_METATYPE(ns::RigNode)

namespace {

constexpr double kT = 1e-3;

/// A healthy rig, one cycle at a time: every node operational, the sensor counter advancing.
struct Bench {
    Supervisor sup;
    SafetyInputs in;
    std::uint8_t counter = 0;
    std::vector<SupervisorEvent> events;

    explicit Bench(const SafetyConfig& c = {}) : sup(c)
    {
        in.period = kT;
        for (auto& n : in.rig.nodes) {
            n.nmt = NmtState::Operational;
            n.drive = DriveState::OperationEnabled;
            n.heartbeatOk = true;
        }
        in.rig.nodes[static_cast<std::size_t>(RigNode::ForceSensor)].drive = DriveState::Unknown;
        in.rig.legLength = {0.080, 0.081, 0.082, 0.083};
        in.rig.needleDepth = 0;
        in.rig.masterJoint = {0.1, 0.2, 0.3, 0.4};
        in.fkEvaluated = true;
    }
    const SafetyOutputs& step()
    {
        in.rig.time += kT;
        in.rig.forceCounter = ++counter;
        const SafetyOutputs& o = sup.update(in);
        for (std::size_t i = 0; i < o.eventCount; ++i)
            events.push_back(o.events[i]);
        return o;
    }
    RequestResult req(SafetyTrigger t) { return sup.request(t, in.rig.time); }
    void toInsert()
    {
        step();
        QVERIFY(req(SafetyTrigger::PowerOn).accepted);
        step();
        QVERIFY(req(SafetyTrigger::BootComplete).accepted);
        step();
        QVERIFY(req(SafetyTrigger::Engage).accepted);
        step();
        QVERIFY(req(SafetyTrigger::SelectInsert).accepted);
        in.slaveCommanded = true;
        in.rig.needleDepth = 0.020;
        for (int i = 0; i < 10; ++i)
            QVERIFY(step().faultCount == 0);
        QCOMPARE_E(sup.state(), SafetyState::Insert);
        events.clear();
    }
};

/// Brings a bench's supervisor into `target` (false: not reachable this way, e.g. the number 2,
/// Homing's, which is no state). Re-arm's own refusals are avoided: no cause is left present.
bool driveTo(Bench& b, SafetyState target, bool inserted)
{
    using S = SafetyState;
    using T = SafetyTrigger;
    b.in.rig.needleDepth = inserted ? 0.010 : 0.0;
    b.step();
    if (target == S::Off) return true;
    b.req(T::PowerOn);
    b.step();
    if (target == S::Booting) return true;
    b.req(T::BootComplete);
    b.step();
    if (target == S::Ready) return b.sup.state() == target;
    if (target == S::Fault || target == S::EmergencyStop) {
        b.req(target == S::Fault ? T::BootFailed : T::EmergencyStop);
        if (target == S::Fault) { // BootFailed only from Booting: use a short fault instead
            b.in.rig.busOff = true;
            b.step();
            b.in.rig.busOff = false;
        }
        b.step();
        b.step();
        return b.sup.state() == target;
    }
    b.req(T::Engage);
    b.step();
    if (target == S::Align || target == S::Insert) return b.sup.state() == target;
    b.req(inserted ? T::SelectSteer : T::SelectRetract);
    b.step();
    if (target == S::Retract && inserted) {
        b.req(T::SelectRetract);
        b.step();
    }
    return b.sup.state() == target;
}

} // namespace

class TestSafety : public QObject {
    Q_OBJECT
private slots:
    void normalLifecycleThroughTheTable()
    {
        Bench b;
        b.step();
        using T = SafetyTrigger;
        const std::vector<std::pair<T, SafetyState>> path = {
            {T::PowerOn, SafetyState::Booting},       {T::BootComplete, SafetyState::Ready},
            {T::Engage, SafetyState::Align},          {T::SelectInsert, SafetyState::Insert},
            {T::SelectSteer, SafetyState::Steer},     {T::SelectInsert, SafetyState::Insert},
            {T::SelectRetract, SafetyState::Retract}, {T::RetractComplete, SafetyState::Align},
            {T::Disengage, SafetyState::Ready},       {T::PowerOff, SafetyState::Off}};
        SafetyState prev = SafetyState::Off;
        for (const auto& [trigger, expected] : path) {
            const RequestResult r = b.req(trigger);
            QVERIFY2(r.accepted, toString(trigger));
            QCOMPARE_E(r.state, expected);
            const SafetyOutputs& o = b.step();
            QCOMPARE_E(o.state, expected);
            QCOMPARE(o.faultCount, std::uint8_t{0});
            QCOMPARE(o.eventCount, std::uint8_t{1});
            QCOMPARE_E(o.events[0].from, prev);
            QCOMPARE_E(o.events[0].to, expected);
            QCOMPARE_E(o.events[0].trigger, trigger);
            prev = expected;
        }
        // Drives: disabled when off, enabled when ready.
        QCOMPARE(b.sup.outputs().driveRequests[0], DriveRequest::Disable);
        b.req(T::PowerOn);
        b.step();
        b.req(T::BootComplete); // absolute encoders: straight to Ready
        QCOMPARE_E(b.step().state, SafetyState::Ready);
        QCOMPARE(b.sup.outputs().driveRequests[static_cast<std::size_t>(RigNode::SlaveLeg2)], DriveRequest::Enable);
    }
    void isAllowedIsTheTableRequestUses()
    {
        // For every state, trigger and guard fact: the public isAllowed()/transitionTarget() and the
        // allowedTriggers() mask (what the GUI's buttons follow) say exactly what request() does on
        // a supervisor in that state.
        using S = SafetyState;
        using T = SafetyTrigger;
        int allowedCount = 0;
        for (int depthCase = 0; depthCase < 2; ++depthCase) {
            for (int si = 0; si < static_cast<int>(S::Count); ++si) {
                for (int ti = 0; ti < static_cast<int>(T::Count); ++ti) {
                    const auto from = static_cast<S>(si);
                    const auto trig = static_cast<T>(ti);
                    if (trig == T::ResetDriveFaults || trig == T::FaultDetected || trig == T::EmergencyStop ||
                        trig == T::NeedleHold)
                        continue; // detections only
                    Bench b;
                    if (!driveTo(b, from, depthCase == 1)) continue;
                    TransitionFacts facts;
                    facts.needleRetracted = depthCase == 0;
                    facts.booted = from != S::Off && from != S::Booting;
                    const S expected = transitionTarget(from, trig, facts);
                    const RequestResult r = b.req(trig);
                    QVERIFY2(r.accepted == isAllowed(from, trig, facts),
                             qPrintable(QString("%1 on %2").arg(toString(from), toString(trig))));
                    QVERIFY2(r.accepted == ((allowedTriggers(from, facts) & triggerBit(trig)) != 0),
                             qPrintable(QString("mask: %1 on %2").arg(toString(from), toString(trig))));
                    if (r.accepted) {
                        QCOMPARE_E(r.state, expected);
                        ++allowedCount;
                    }
                }
            }
        }
        QVERIFY(allowedCount > 20);
        // The guards: Engage goes to Align with the needle out and to Insert with it in.
        QCOMPARE_E(transitionTarget(S::Ready, T::Engage, {true, true}), S::Align);
        QCOMPARE_E(transitionTarget(S::Ready, T::Engage, {false, true}), S::Insert);
        QCOMPARE_E(transitionTarget(S::Insert, T::SelectAlign, {false, true}), S::Count);
        // Lock orientation from Align is a table row (the action the GUI once left disabled).
        QVERIFY(isAllowed(S::Align, T::SelectInsert, {}));
        QVERIFY(isAllowed(S::EmergencyStop, T::Rearm, {}));
    }

    void needleHoldLatchesLetsTheNeedleOnlyComeOutAndRearmsOnceClear()
    {
        using S = SafetyState;
        using T = SafetyTrigger;
        Bench b;
        b.toInsert(); // needle at 20 mm
        // No structure (NaN): never a hold.
        for (int i = 0; i < 20; ++i)
            QVERIFY(!b.step().needleHold.latched);
        b.in.breachDistance = 0.004;
        QVERIFY(!b.step().needleHold.latched);
        b.in.breachDistance = 0.0016;
        QVERIFY(!b.step().needleHold.latched);
        QCOMPARE(b.sup.outputs().reactions, std::uint16_t{0});
        b.in.breachDistance = 0.0015; // at the hold distance (SafetyConfig::breachHold 1.5 mm)
        const SafetyOutputs& o = b.step();
        QVERIFY(o.needleHold.latched);
        QCOMPARE(o.needleHold.depth, 0.020);
        QCOMPARE_E(o.state, S::Insert); // not a Fault: the rig keeps working, the needle only comes out
        QCOMPARE(o.faultCount, std::uint8_t{0});
        QCOMPARE(o.reactions, std::uint16_t{kReactNeedleNoAdvance});
        QCOMPARE(o.eventCount, std::uint8_t{1});
        QCOMPARE_E(o.events[0].fault, FaultKind::NeedleHold);
        char text[160];
        formatEvent(o.events[0], text, sizeof text);
        QCOMPARE(std::string(text),
                 std::string("needle-hold, needle 1.50 mm from the critical structure, hold at 1.50 mm"));
        // Deeper is clamped to the depth at the hold, shallower passes.
        RigCommand c;
        c.needleDepthTarget = 0.025;
        applySafetyReactions(o, c);
        QCOMPARE(c.needleDepthTarget, 0.020);
        c.needleDepthTarget = 0.015;
        applySafetyReactions(o, c);
        QCOMPARE(c.needleDepthTarget, 0.015);
        // No steering while held (the table's guard and the request's reason).
        QVERIFY(!isAllowed(S::Insert, T::SelectSteer, {false, true, true}));
        QVERIFY(isAllowed(S::Insert, T::SelectSteer, {false, true, false}));
        RequestResult r = b.req(T::SelectSteer);
        QVERIFY(!r.accepted);
        QCOMPARE_E(r.refusal, Refusal::NeedleHeld);
        // Re-arm refused while the shaft is still within the hold distance; latched once it is not.
        b.in.breachDistance = 0.001;
        b.step();
        QVERIFY(isAllowed(S::Insert, T::Rearm, {false, true, true}));
        r = b.req(T::Rearm);
        QVERIFY(!r.accepted);
        QCOMPARE_E(r.refusal, Refusal::CauseStillPresent);
        QCOMPARE_E(r.blockingFault, FaultKind::NeedleHold);
        b.in.breachDistance = 0.0025;
        QVERIFY(b.step().needleHold.latched);
        QCOMPARE(b.sup.outputs().reactions, std::uint16_t{kReactNeedleNoAdvance});
        // Retracting is allowed while held.
        QVERIFY(b.req(T::SelectRetract).accepted);
        QCOMPARE_E(b.step().state, S::Retract);
        QVERIFY(b.sup.outputs().needleHold.latched);
        QVERIFY(b.req(T::Rearm).accepted); // the shaft is clear: the operator re-arms, the state stays
        QCOMPARE_E(b.step().state, S::Retract);
        QVERIFY(!b.sup.outputs().needleHold.latched);
        QCOMPARE(b.sup.outputs().reactions, std::uint16_t{0});
        QVERIFY(!b.req(T::Rearm).accepted); // nothing latched: no re-arm row in retract
        // Steering into it: the hold locks the orientation (steer -> insert).
        QVERIFY(b.req(T::SelectInsert).accepted);
        b.step();
        QVERIFY(b.req(T::SelectSteer).accepted);
        QCOMPARE_E(b.step().state, S::Steer);
        b.events.clear();
        b.in.breachDistance = 0.0012;
        QCOMPARE_E(b.step().state, S::Insert);
        QCOMPARE(b.events.size(), std::size_t{1});
        formatEvent(b.events[0], text, sizeof text);
        QCOMPARE(
            std::string(text),
            std::string("steer -> insert: needle-hold, needle 1.20 mm from the critical structure, hold at 1.50 mm"));
        QCOMPARE_E(b.events[0].trigger, T::NeedleHold);
    }

    void allowedTriggersIsTheTableAsAMask()
    {
        // The mask the operator's buttons are read from (checked against request() in every
        // reachable state by isAllowedIsTheTableRequestUses).
        using S = SafetyState;
        using T = SafetyTrigger;
        const std::uint32_t ready = allowedTriggers(S::Ready);
        QVERIFY(ready & triggerBit(T::Engage));
        QVERIFY(!(ready & triggerBit(T::Rearm)));
        QVERIFY(!(ready & triggerBit(T::SelectInsert)));
        const std::uint32_t stopped = allowedTriggers(S::EmergencyStop);
        QVERIFY(stopped & triggerBit(T::Rearm));
        QVERIFY(!(stopped & triggerBit(T::Engage)));
        QVERIFY(allowedTriggers(S::Align) & triggerBit(T::SelectInsert));
    }
    void undefinedTransitionsAreRefusedWithAnEvent()
    {
        Bench b;
        b.step();
        RequestResult r = b.req(SafetyTrigger::Engage);
        QVERIFY(!r.accepted);
        QCOMPARE_E(r.refusal, Refusal::NotAllowedInState);
        const SafetyOutputs& o = b.step();
        QCOMPARE(o.eventCount, std::uint8_t{1});
        QCOMPARE_E(o.events[0].refusal, Refusal::NotAllowedInState);
        QCOMPARE_E(o.events[0].from, SafetyState::Off);
        QCOMPARE_E(o.events[0].to, SafetyState::Off);
        QVERIFY(describe(o.events[0]).find("refused") != std::string::npos);

        b.req(SafetyTrigger::PowerOn);
        b.step();
        b.req(SafetyTrigger::BootComplete);
        b.step();
        b.req(SafetyTrigger::Engage);
        b.step();
        QVERIFY(!b.req(SafetyTrigger::SelectSteer).accepted);   // Align -> Steer skips Insert
        QVERIFY(!b.req(SafetyTrigger::FaultDetected).accepted); // faults come from detections only
        QVERIFY(!b.req(SafetyTrigger::Rearm).accepted);
        QCOMPARE_E(b.sup.state(), SafetyState::Align);
    }
    void engagingWithTheNeedleInsertedGoesToInsert()
    {
        Bench b;
        b.step();
        b.req(SafetyTrigger::PowerOn);
        b.step();
        b.req(SafetyTrigger::BootComplete);
        b.in.rig.needleDepth = 0.015;
        b.step();
        QCOMPARE_E(b.req(SafetyTrigger::Engage).state, SafetyState::Insert);
        b.step();
        QVERIFY(!b.req(SafetyTrigger::SelectAlign).accepted); // needle in the body: no Align
        b.req(SafetyTrigger::SelectRetract);
        b.step();
        QVERIFY(!b.req(SafetyTrigger::RetractComplete).accepted); // not yet out
        b.in.rig.needleDepth = 0.0002;
        b.step();
        QCOMPARE_E(b.req(SafetyTrigger::RetractComplete).state, SafetyState::Align);
    }
    void eachDetectionAndItsReaction_data()
    {
        QTest::addColumn<std::function<void(SafetyInputs&)>>("inject");
        QTest::addColumn<FaultKind>("kind");
        QTest::addColumn<RigNode>("node");
        QTest::addColumn<int>("mustHave");
        QTest::addColumn<int>("mustNotHave");
        auto nodeOf = [](SafetyInputs& in, RigNode n) -> NodeHealth& {
            return in.rig.nodes[static_cast<std::size_t>(n)];
        };
        const int base = kReactNeedleHold | kReactSlaveHold | kReactHandleRampToZero;
        QTest::newRow("heartbeat needle drive") << std::function<void(SafetyInputs&)>([=](SafetyInputs& in) {
            nodeOf(in, RigNode::NeedleDrive).heartbeatOk = false;
            nodeOf(in, RigNode::NeedleDrive).heartbeatAge = 0.07;
        }) << FaultKind::HeartbeatLost << RigNode::NeedleDrive
                                                << (base | kReactNeedleQuickStop | kReactMasterHold)
                                                << int(kReactMasterTorqueOff);
        QTest::newRow("heartbeat master joint") << std::function<void(SafetyInputs&)>([=](SafetyInputs& in) {
            nodeOf(in, RigNode::MasterJoint3).heartbeatOk = false;
        }) << FaultKind::HeartbeatLost << RigNode::MasterJoint3
                                                << (base | kReactMasterTorqueOff) << int(kReactMasterHold);
        QTest::newRow("pdo stale leg") << std::function<void(SafetyInputs&)>([=](SafetyInputs& in) {
            nodeOf(in, RigNode::SlaveLeg2).pdoStale = true;
        }) << FaultKind::PdoStale << RigNode::SlaveLeg2
                                       << (base | kReactSlaveQuickStop) << 0;
        QTest::newRow("drive fault leg") << std::function<void(SafetyInputs&)>([=](SafetyInputs& in) {
            nodeOf(in, RigNode::SlaveLeg4).drive = DriveState::Fault;
        }) << FaultKind::DriveFault << RigNode::SlaveLeg4
                                         << (base | kReactSlaveQuickStop) << 0;
        QTest::newRow("emcy needle") << std::function<void(SafetyInputs&)>([=](SafetyInputs& in) {
            nodeOf(in, RigNode::NeedleDrive).emcyCount += 1;
            nodeOf(in, RigNode::NeedleDrive).lastEmcyCode = 0x2310;
        }) << FaultKind::Emcy << RigNode::NeedleDrive
                                     << (base | kReactNeedleQuickStop) << 0;
        QTest::newRow("bus off") << std::function<void(SafetyInputs&)>([](SafetyInputs& in) { in.rig.busOff = true; })
                                 << FaultKind::BusOff << RigNode::Count
                                 << (base | kReactSlaveQuickStop | kReactNeedleQuickStop | kReactMasterTorqueOff) << 0;
        QTest::newRow("fk not converged")
            << std::function<void(SafetyInputs&)>([](SafetyInputs& in) { in.fkStatus = MasterFkStatus::NotConverged; })
            << FaultKind::FkNotConverged << RigNode::Count << (base | kReactMasterTorqueOff) << int(kReactMasterHold);
        QTest::newRow("fk branch mismatch") << std::function<void(SafetyInputs&)>([](SafetyInputs& in) {
            in.fkStatus = MasterFkStatus::BranchMismatch;
        }) << FaultKind::FkBranchMismatch << RigNode::Count
                                            << (base | kReactMasterTorqueOff) << 0;
        QTest::newRow("encoder inconsistency")
            << std::function<void(SafetyInputs&)>([](SafetyInputs& in) { in.fkResidual = deg2rad(0.6); })
            << FaultKind::EncoderInconsistency << RigNode::Count << (base | kReactMasterTorqueOff) << 0;
        QTest::newRow("leg tracking") << std::function<void(SafetyInputs&)>([](SafetyInputs& in) {
            in.legTrackingError[0] = 0.0025;
        }) << FaultKind::SlaveTrackingError
                                      << RigNode::SlaveLeg1 << (base | kReactSlaveQuickStop) << 0;
        QTest::newRow("needle tracking") << std::function<void(SafetyInputs&)>([](SafetyInputs& in) {
            in.needleTrackingError = 0.003;
        }) << FaultKind::SlaveTrackingError
                                         << RigNode::NeedleDrive << (base | kReactNeedleQuickStop) << 0;
        QTest::newRow("force limit") << std::function<void(SafetyInputs&)>([](SafetyInputs& in) {
            in.needleForce = 8.5;
        }) << FaultKind::ForceLimit << RigNode::ForceSensor
                                     << (base | kReactMasterHold) << int(kReactNeedleQuickStop | kReactSlaveQuickStop);
        QTest::newRow("sensor overload") << std::function<void(SafetyInputs&)>([](SafetyInputs& in) {
            in.rig.forceOverload = true;
        }) << FaultKind::ForceSensorOverload
                                         << RigNode::ForceSensor << (base | kReactMasterHold) << 0;
        QTest::newRow("sensor fault") << std::function<void(SafetyInputs&)>(
                                             [](SafetyInputs& in) { in.rig.forceSensorFault = true; })
                                      << FaultKind::ForceSensorFault << RigNode::ForceSensor << base << 0;
        QTest::newRow("nan in a leg") << std::function<void(SafetyInputs&)>([](SafetyInputs& in) {
            in.rig.legLength[2] = std::nan("");
        }) << FaultKind::NonFinite << RigNode::Count
                                      << (base | kReactSlaveQuickStop | kReactNeedleQuickStop | kReactMasterTorqueOff)
                                      << 0;
        QTest::newRow("nan in the force")
            << std::function<void(SafetyInputs&)>([](SafetyInputs& in) { in.needleForce = std::nan(""); })
            << FaultKind::NonFinite << RigNode::Count
            << (base | kReactSlaveQuickStop | kReactNeedleQuickStop | kReactMasterTorqueOff) << 0;
        QTest::newRow("overrun streak") << std::function<void(SafetyInputs&)>(
                                               [](SafetyInputs& in) { in.overrunStreak = 5; })
                                        << FaultKind::LoopOverrun << RigNode::Count << (base | kReactMasterHold) << 0;
        // Issue 14.12: one cycle 31 ms late (the watchdog: 30 ms) is a fault in that cycle.
        QTest::newRow("watchdog") << std::function<void(SafetyInputs&)>(
                                         [](SafetyInputs& in) { in.cycleLateness = 0.031; })
                                  << FaultKind::LoopWatchdog << RigNode::Count << (base | kReactMasterHold) << 0;
        // Issue 14.13: a frozen reading names its chain; the master's measurement is untrustworthy.
        QTest::newRow("frozen encoder") << std::function<void(SafetyInputs&)>([](SafetyInputs& in) {
            in.frozenEncoder = {1, deg2rad(0.2)};
        }) << FaultKind::EncoderInconsistency
                                        << RigNode::MasterJoint2 << (base | kReactMasterTorqueOff)
                                        << int(kReactMasterHold);
        QTest::newRow("emergency stop") << std::function<void(SafetyInputs&)>([](SafetyInputs& in) {
            in.emergencyStopPressed = true;
        }) << FaultKind::EmergencyStop << RigNode::Count
                                        << (base | kReactSlaveQuickStop | kReactNeedleQuickStop | kReactMasterTorqueOff)
                                        << 0;
    }
    void eachDetectionAndItsReaction()
    {
        QFETCH(std::function<void(SafetyInputs&)>, inject);
        QFETCH(FaultKind, kind);
        QFETCH(RigNode, node);
        QFETCH(int, mustHave);
        QFETCH(int, mustNotHave);
        Bench b;
        b.toInsert();
        b.in.lastHandleForce = 1.2;
        b.in.rig.legLength = {0.0801, 0.0812, 0.0823, 0.0834}; // where the slave is at detection
        b.in.rig.needleDepth = 0.0215;
        inject(b.in);
        const SafetyOutputs& o = b.step(); // the detection cycle
        const bool estop = kind == FaultKind::EmergencyStop;
        QCOMPARE_E(o.state, estop ? SafetyState::EmergencyStop : SafetyState::Fault);
        QVERIFY(o.hasFault(kind));
        QCOMPARE_E(o.faults[0].kind, kind);
        QCOMPARE_E(o.faults[0].node, node);
        QVERIFY(o.faults[0].causePresent);
        QCOMPARE(o.detectedAt, b.in.rig.time);
        QVERIFY2((o.reactions & mustHave) == mustHave, qPrintable(QString::number(o.reactions, 16)));
        QVERIFY((o.reactions & mustNotHave) == 0);
        QVERIFY(o.reactionLatencyCycles >= 1 && o.reactionLatencyCycles <= 2);

        // The reaction is in this very cycle's command: teleoperation wanted to move on.
        RigCommand cmd;
        cmd.legTarget = {0.09, 0.09, 0.09, 0.09};
        cmd.needleDepthTarget = 0.030;
        cmd.handleForce = 1.2;
        cmd.masterJointTorque = {0.1, -0.1, 0.1, -0.1};
        applySafetyReactions(o, cmd);
        // Held where the slave is; a non-finite channel holds its last finite measurement.
        const std::array<double, 4> heldLegs = {0.0801, 0.0812, std::isfinite(b.in.rig.legLength[2]) ? 0.0823 : 0.082,
                                                0.0834};
        QCOMPARE(cmd.legTarget, heldLegs);
        QCOMPARE(cmd.needleDepthTarget, 0.0215);
        QVERIFY(std::abs(cmd.handleForce) < 1.2); // ramping down already
        if (mustHave & kReactMasterTorqueOff) QCOMPARE(cmd.masterJointTorque[0], 0.0);
        if (mustHave & kReactNeedleQuickStop)
            QCOMPARE(cmd.driveRequest[static_cast<std::size_t>(RigNode::NeedleDrive)], DriveRequest::QuickStop);
        if (mustHave & kReactSlaveQuickStop)
            QCOMPARE(cmd.driveRequest[static_cast<std::size_t>(RigNode::SlaveLeg1)], DriveRequest::QuickStop);
        if (!(mustHave & kReactSlaveQuickStop))
            QCOMPARE(cmd.driveRequest[static_cast<std::size_t>(RigNode::SlaveLeg1)], DriveRequest::Enable);

        // One event: Insert -> Fault with the fault named.
        QCOMPARE(b.events.size(), std::size_t{1});
        QCOMPARE_E(b.events[0].from, SafetyState::Insert);
        QCOMPARE(b.events[0].fault, kind);
        QVERIFY(describe(b.events[0]).find(toString(kind)) != std::string::npos);
    }
    void handleForceRampsToZeroAtTheConfiguredRate()
    {
        SafetyConfig c;
        c.handleRampRate = 100; // 0.1 N per cycle
        Bench b(c);
        b.toInsert();
        b.in.lastHandleForce = 2.0;
        b.in.needleForce = 9;
        const SafetyOutputs& o = b.step();
        QCOMPARE(o.cyclesToSafeState, 20u);
        double last = 2.0;
        int cycles = 1;
        while (b.sup.outputs().handleForceCeiling > 0 && cycles < 100) {
            const double ceil = b.sup.outputs().handleForceCeiling;
            QVERIFY(std::abs((last - ceil) - 0.1) < 1e-9);
            last = ceil;
            b.step();
            ++cycles;
        }
        QVERIFY(cycles >= 20 && cycles <= 21);
    }
    void faultsLatchAndRearmIsRefusedWhileTheCausePersists()
    {
        Bench b;
        b.toInsert();
        b.in.needleForce = 8.6;
        b.step();
        QCOMPARE_E(b.sup.state(), SafetyState::Fault);
        // Still too high: re-arm refused, naming the fault.
        RequestResult r = b.req(SafetyTrigger::Rearm);
        QVERIFY(!r.accepted);
        QCOMPARE_E(r.refusal, Refusal::CauseStillPresent);
        QCOMPARE_E(r.blockingFault, FaultKind::ForceLimit);
        b.step();
        QCOMPARE_E(b.events.back().refusal, Refusal::CauseStillPresent);
        QVERIFY(describe(b.events.back()).find("force-limit") != std::string::npos);
        // Cause gone: the fault stays latched (state and list) until the operator re-arms.
        b.in.needleForce = 1.0;
        for (int i = 0; i < 50; ++i)
            b.step();
        QCOMPARE_E(b.sup.state(), SafetyState::Fault);
        QCOMPARE(b.sup.outputs().faultCount, std::uint8_t{1});
        QVERIFY(!b.sup.outputs().faults[0].causePresent);
        QVERIFY(b.sup.outputs().reactions & kReactSlaveHold);
        r = b.req(SafetyTrigger::Rearm);
        QVERIFY(r.accepted);
        QCOMPARE_E(r.state, SafetyState::Ready); // booted: back to Ready, not straight to Insert
        const SafetyOutputs& o = b.step();
        QCOMPARE(o.faultCount, std::uint8_t{0});
        QCOMPARE(o.reactions, std::uint16_t{0});
        QCOMPARE_E(b.events.back().from, SafetyState::Fault);
        QCOMPARE_E(b.events.back().to, SafetyState::Ready);
        QCOMPARE_E(b.events.back().trigger, SafetyTrigger::Rearm);
    }
    void driveFaultNeedsAnExplicitResetBeforeRearm()
    {
        Bench b;
        b.toInsert();
        NodeHealth& leg = b.in.rig.nodes[static_cast<std::size_t>(RigNode::SlaveLeg3)];
        leg.drive = DriveState::Fault;
        leg.emcyCount = 1;
        leg.lastEmcyCode = 0x7500;
        const SafetyOutputs& o = b.step();
        QVERIFY(o.hasFault(FaultKind::DriveFault) && o.hasFault(FaultKind::Emcy));
        QCOMPARE(o.driveRequests[static_cast<std::size_t>(RigNode::SlaveLeg3)], DriveRequest::QuickStop);
        QVERIFY(!b.req(SafetyTrigger::Rearm).accepted); // the drive is still in Fault
        // Never reset automatically.
        for (int i = 0; i < 20; ++i)
            QVERIFY(b.step().driveRequests[static_cast<std::size_t>(RigNode::SlaveLeg3)] != DriveRequest::FaultReset);
        QVERIFY(b.req(SafetyTrigger::ResetDriveFaults).accepted);
        int resets = 0;
        for (int i = 0; i < 10; ++i)
            if (b.step().driveRequests[static_cast<std::size_t>(RigNode::SlaveLeg3)] == DriveRequest::FaultReset)
                ++resets;
        QCOMPARE(resets, 3);
        QCOMPARE(b.sup.outputs().driveRequests[static_cast<std::size_t>(RigNode::SlaveLeg2)], DriveRequest::QuickStop);
        leg.drive = DriveState::SwitchOnDisabled; // the drive cleared its fault
        b.step();
        QVERIFY(b.req(SafetyTrigger::Rearm).accepted);
        QCOMPARE_E(b.step().state, SafetyState::Ready);
    }
    void emergencyStopLatchesUntilReleasedAndRearmed()
    {
        Bench b;
        b.toInsert();
        b.in.emergencyStopPressed = true;
        QCOMPARE_E(b.step().state, SafetyState::EmergencyStop);
        for (std::size_t i = 0; i < kRigNodeCount - 1; ++i) // every drive quick-stopped (not the sensor)
            QCOMPARE(b.sup.outputs().driveRequests[i], DriveRequest::QuickStop);
        RequestResult r = b.req(SafetyTrigger::Rearm);
        QCOMPARE_E(r.refusal, Refusal::EmergencyStopPressed);
        // A fault on top while stopped is reported but does not leave EmergencyStop.
        b.in.needleForce = 9;
        b.step();
        QCOMPARE_E(b.sup.state(), SafetyState::EmergencyStop);
        QCOMPARE_E(b.events.back().fault, FaultKind::ForceLimit);
        QCOMPARE_E(b.events.back().from, SafetyState::EmergencyStop);
        b.in.needleForce = 0;
        b.in.emergencyStopPressed = false;
        b.step();
        QVERIFY(b.req(SafetyTrigger::Rearm).accepted);
        QCOMPARE_E(b.step().state, SafetyState::Ready);

        // The GUI's soft stop: latched, its cause ends with the click.
        b.req(SafetyTrigger::Engage);
        b.step();
        QVERIFY(b.req(SafetyTrigger::EmergencyStop).accepted);
        const SafetyOutputs& o = b.step();
        QCOMPARE_E(o.state, SafetyState::EmergencyStop);
        QVERIFY(o.hasFault(FaultKind::EmergencyStop));
        QVERIFY(o.reactions & kReactMasterTorqueOff);
        QVERIFY(b.req(SafetyTrigger::Rearm).accepted);
    }
    void forceSensorStaleAfterTheConfiguredCycles()
    {
        Bench b;
        b.toInsert();
        const std::uint8_t frozen = b.counter;
        for (int i = 0; i < 4; ++i) {
            b.in.rig.time += kT;
            b.in.rig.forceCounter = frozen;
            QCOMPARE(b.sup.update(b.in).faultCount, std::uint8_t{0});
        }
        b.in.rig.time += kT;
        const SafetyOutputs& o = b.sup.update(b.in);
        QVERIFY(o.hasFault(FaultKind::ForceSensorStale));
        QVERIFY(o.reactions & kReactHandleRampToZero);
    }
    void thresholdsAreNotTrippedBelowTheLimit()
    {
        Bench b;
        b.toInsert();
        b.in.needleForce = 7.9;
        b.in.fkResidual = deg2rad(0.45);
        b.in.legTrackingError = {0.0019, 0.0019, 0.0019, 0.0019};
        b.in.needleTrackingError = 0.0019;
        b.in.overrunStreak = 4;
        b.in.cycleLateness = 0.0299; // just below the 30 ms watchdog
        for (int i = 0; i < 5000; ++i)
            QCOMPARE(b.step().faultCount, std::uint8_t{0});
        QVERIFY(b.events.empty());
        QCOMPARE_E(b.sup.state(), SafetyState::Insert);
    }
    void encoderInconsistencyDoesNotBlameAChain()
    {
        Bench b;
        b.toInsert();
        b.in.fkResidual = deg2rad(0.8);
        b.step();
        const std::string text = describe(b.events.at(0));
        QVERIFY2(text.find("encoder-inconsistency") != std::string::npos, text.c_str());
        QVERIFY2(text.find("0.800 deg > 0.500 deg") != std::string::npos, text.c_str());
        QVERIFY(text.find("chain") == std::string::npos);
        QCOMPARE_E(b.events.at(0).node, RigNode::Count);
    }
    void encoderFaultOnAnyChainIsCaughtThroughTheRealFk()
    {
        // With one redundant chain a fault shows in the residual scaled by that chain's share of
        // the left null vector: a 6 deg offset gives 0.7-1.9 deg RMS here, above the 0.5 deg limit.
        const MasterGeometry g = MasterGeometry::defaults();
        for (double tilt : {0.0, 20.0, 40.0}) {
            for (int chain = 0; chain < 4; ++chain) {
                Bench b;
                b.toInsert();
                const Vec3 mu(deg2rad(tilt), 0, 0);
                Vec4 phi = solveMasterInverse(g, mu).phi;
                MasterFkState st;
                MasterForwardResult fk = solveMasterForward(g, phi, st);
                b.in.fkStatus = fk.status;
                b.in.fkResidual = fk.residual;
                QCOMPARE(b.step().faultCount, std::uint8_t{0});
                phi[chain] += deg2rad(6);
                fk = solveMasterForward(g, phi, st);
                b.in.fkStatus = fk.status;
                b.in.fkResidual = fk.residual;
                const SafetyOutputs& o = b.step();
                QVERIFY2(
                    o.hasFault(FaultKind::EncoderInconsistency) || o.hasFault(FaultKind::FkNotConverged),
                    qPrintable(
                        QString("tilt %1 chain %2 residual %3 deg").arg(tilt).arg(chain).arg(rad2deg(fk.residual))));
                QVERIFY(o.reactions & kReactMasterTorqueOff);
            }
        }
    }
    void unmonitoredNodesAndUnpoweredStatesAreIgnored()
    {
        SafetyConfig c;
        c.monitored[static_cast<std::size_t>(RigNode::MasterHandle)] = false;
        Bench b(c);
        b.in.rig.legLength[0] = std::nan(""); // off: nothing is checked
        b.step();
        QCOMPARE(b.sup.outputs().faultCount, std::uint8_t{0});
        b.in.rig.legLength[0] = 0.08;
        b.toInsert();
        b.in.rig.nodes[static_cast<std::size_t>(RigNode::MasterHandle)].heartbeatOk = false;
        QCOMPARE(b.step().faultCount, std::uint8_t{0});
    }
    void manyFaultsAtOnceAreCountedNotLost()
    {
        Bench b;
        b.toInsert();
        for (auto& n : b.in.rig.nodes)
            n.heartbeatOk = false; // 11 nodes
        const SafetyOutputs& o = b.step();
        QCOMPARE(o.faultCount, std::uint8_t{11});
        QCOMPARE(static_cast<std::uint32_t>(o.eventCount) + o.eventsDropped, 11u);
        QCOMPARE(o.eventsDropped, 3u);
    }
};

QTEST_GUILESS_MAIN(TestSafety)
#include "tst_safety.moc"
