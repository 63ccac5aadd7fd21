// The rig over CANopen (CanopenRig) against the simulated rig, closed loop on virtual buses
// with the bit-rate model and a ManualClock: legs follow their CSP targets through the drives'
// lag and the slave pose from FK of what is read matches the truth; the force sensor reading
// rises as the needle enters the phantom; heartbeat loss of every node class is detected; the
// drives quick-stop when the console's heartbeat stops; a drive fault is latched and reset only
// on request; bus-off and recovery; frame loss and delay; a stale PDO is flagged; malformed
// frames are counted per kind and never taken as data.
#include "core/kinematics/slave_kinematics.hpp"
#include "support/rig_harness.hpp"
#include "support/state_compare.hpp"

#include <QtTest>
#include <atomic>
#include <cstdlib>
#include <new>

// Counts heap allocations, to check that read() and write() allocate nothing.
#include "support/counting_new.hpp"

using namespace ns;
using namespace ns::canopen;
using ns::test::RigHarness;

namespace {
constexpr std::array<RigNode, 9> kDrives = {RigNode::MasterJoint1, RigNode::MasterJoint2, RigNode::MasterJoint3,
                                            RigNode::MasterJoint4, RigNode::MasterHandle, RigNode::SlaveLeg1,
                                            RigNode::SlaveLeg2,    RigNode::SlaveLeg3,    RigNode::SlaveLeg4};
std::size_t ix(RigNode n)
{
    return static_cast<std::size_t>(n);
}
const sim::SimDrive& simDrive(RigHarness& h, RigNode n)
{
    return dynamic_cast<const sim::SimDrive&>(h.sim->node(n));
}
std::uint64_t malformed(const rig::RigStatistics& s, MalformedKind k)
{
    return s.malformedOf(k);
}
} // namespace

class TestCanopenRig : public QObject {
    Q_OBJECT
private slots:
    void legsFollowThroughTheLagAndTheSlavePoseMatches()
    {
        RigHarness h;
        QCOMPARE(h.bootAndActivate(), std::string());
        const SlaveGeometry& g = h.sim->slaveGeometry();
        const Vec4 start(h.state.legLength[0], h.state.legLength[1], h.state.legLength[2], h.state.legLength[3]);
        SlavePose target;
        target.mu = Vec3(deg2rad(10), deg2rad(-6), deg2rad(8));
        target.d = 0.083;
        const SlaveInverseResult ik = solveSlaveInverse(g, target);
        QCOMPARE(ik.status, SlaveStatus::Ok);
        // A smooth 1 s move (cosine ramp) to the target legs, then 0.3 s of hold.
        const int moveCycles = 1000;
        double worstLag = 0;
        int cycle = 0;
        h.run(moveCycles + 300, [&](const RigState& s) {
            RigCommand c = h.hold();
            const double w = cycle >= moveCycles ? 1.0 : 0.5 - 0.5 * std::cos(kPi * cycle / moveCycles);
            for (int i = 0; i < 4; ++i) {
                c.legTarget[static_cast<std::size_t>(i)] = start[i] + w * (ik.legs[i] - start[i]);
                if (cycle > 50 && cycle < moveCycles)
                    worstLag = std::max(worstLag, std::abs(c.legTarget[static_cast<std::size_t>(i)] -
                                                           s.legLength[static_cast<std::size_t>(i)]));
            }
            ++cycle;
            return c;
        });
        // Behind the command while moving (the drives lag), never by a following error.
        QVERIFY2(worstLag > 20e-6 && worstLag < 0.5e-3, std::to_string(worstLag).c_str());
        for (int i = 0; i < 4; ++i)
            QVERIFY2(std::abs(h.state.legLength[static_cast<std::size_t>(i)] - ik.legs[i]) <= 1.5e-6,
                     std::to_string(h.state.legLength[static_cast<std::size_t>(i)] - ik.legs[i]).c_str());
        // Slave FK of the leg lengths read over CAN gives the commanded pose, and the simulation's truth.
        SlaveFkState fk;
        const Vec4 read(h.state.legLength[0], h.state.legLength[1], h.state.legLength[2], h.state.legLength[3]);
        const SlaveForwardResult r = solveSlaveForward(g, read, fk);
        QCOMPARE(r.status, SlaveStatus::Ok);
        QVERIFY((r.pose.mu - target.mu).norm() < 1e-4);
        QVERIFY(std::abs(r.pose.d - target.d) < 2e-6);
        const auto truth = h.sim->groundTruth();
        QVERIFY((truth.slavePose.mu - r.pose.mu).norm() < 1e-4);
        QVERIFY((needleTip(truth.slavePose, 0.01) - needleTip(r.pose, 0.01)).norm() < 2e-6);
        for (auto n : kDrives)
            NS_COMPARE_STATE(h.health(n).drive, DriveState::OperationEnabled);
        QCOMPARE(h.rig->statistics().malformedTotal, 0u);
    }

    void rampLagIsTheDriveLagPlusTheLoopDelay()
    {
        RigHarness h;
        QCOMPARE(h.bootAndActivate(), std::string());
        const double v = 0.010; // 10 mm/s on leg 1
        const double x0 = h.state.legLength[0];
        int k = 0;
        double lagRead = 0, lagDrive = 0;
        h.run(200, [&](const RigState& s) {
            RigCommand c = h.hold();
            c.legTarget = {x0 + v * k * h.period, s.legLength[1], s.legLength[2], s.legLength[3]};
            if (k == 199) lagRead = c.legTarget[0] - s.legLength[0];
            ++k;
            return c;
        });
        const auto& leg = h.sim->cspDrive(RigNode::SlaveLeg1);
        lagDrive = x0 + v * 199 * h.period - leg.position();
        // The drive's own lag behind its last target at the end of a cycle: v tau = 10 mm/s x 5 ms
        // = 50 um (the first-order lag; integration substeps of 0.25 ms take up to 2.5 um off).
        QVERIFY2(std::abs(lagDrive - v * 0.005) < 3e-6, std::to_string(lagDrive).c_str());
        // Read over CAN against the target sent in the same cycle: two cycles more (the TPDO is
        // sampled at SYNC, before this cycle's target moves the drive, and read the next cycle).
        QVERIFY2(std::abs(lagRead - (lagDrive + 2 * v * h.period)) < 1e-6,
                 (std::to_string(lagRead) + " vs " + std::to_string(lagDrive)).c_str());
    }

    void forceReadingRisesAsTheNeedleEntersThePhantom()
    {
        RigHarness h;
        QCOMPARE(h.bootAndActivate(), std::string());
        const double bias = 0.02;
        QVERIFY2(std::abs(h.state.needleForce - bias) < 0.03, std::to_string(h.state.needleForce).c_str());
        const double speed = 0.005; // 5 mm/s into the skin
        int k = 0;
        double maxBefore = 0, at2mm = 0, at4mm = 0;
        int punctureCycle = -1;
        double afterPuncture = 1e9;
        h.run(2700, [&](const RigState& s) {
            RigCommand c = h.hold();
            c.needleDepthTarget = std::min(0.012, speed * k * h.period);
            const auto truth = h.sim->groundTruth();
            if (punctureCycle < 0 && truth.tissue.punctureCount > 0) punctureCycle = k;
            if (punctureCycle < 0) maxBefore = std::max(maxBefore, s.needleForce);
            if (punctureCycle >= 0 && k == punctureCycle + 20) afterPuncture = s.needleForce;
            if (at2mm == 0 && s.needleDepth >= 0.002) at2mm = s.needleForce;
            if (at4mm == 0 && s.needleDepth >= 0.004) at4mm = s.needleForce;
            ++k;
            return c;
        });
        QVERIFY2(at2mm > 0.2 && at4mm > at2mm + 0.2, (std::to_string(at2mm) + " " + std::to_string(at4mm)).c_str());
        QVERIFY2(punctureCycle > 0, "the skin was not punctured");
        QVERIFY2(maxBefore > 1.4, std::to_string(maxBefore).c_str()); // the skin's puncture force is 1.6 N
        QVERIFY2(afterPuncture < maxBefore - 0.5, std::to_string(afterPuncture).c_str());
        // What the console reads is the sensor's truth plus bias and noise (5 mN rms).
        const auto truth = h.sim->groundTruth();
        QVERIFY2(std::abs(h.state.needleForce - (truth.needleForce + bias)) < 0.03,
                 (std::to_string(h.state.needleForce) + " vs " + std::to_string(truth.needleForce)).c_str());
        QVERIFY(std::abs(h.state.needleDepth - 0.012) < 2e-6);
        QVERIFY(!h.state.forceOverload && !h.state.forceSensorFault);
    }

    void heartbeatLossOfEveryNodeClassIsDetected()
    {
        RigHarness h;
        QCOMPARE(h.bootAndActivate(), std::string());
        for (RigNode lost : {RigNode::MasterJoint2, RigNode::MasterHandle, RigNode::SlaveLeg4, RigNode::NeedleDrive,
                             RigNode::ForceSensor}) {
            QVERIFY(h.inject(std::string("heartbeat-loss:") + toString(lost)));
            // The last heartbeat left up to one period (20 ms) before: lost 40..60 ms from now.
            h.run(35, [&](const RigState&) { return h.hold(); });
            QVERIFY2(h.health(lost).heartbeatOk, toString(lost));
            h.run(30, [&](const RigState&) { return h.hold(); });
            QVERIFY2(!h.health(lost).heartbeatOk, toString(lost));
            QVERIFY(h.health(lost).heartbeatAge > 0.060);
            for (std::size_t i = 0; i < kRigNodeCount; ++i)
                if (i != ix(lost)) QVERIFY2(h.state.nodes[i].heartbeatOk, toString(static_cast<RigNode>(i)));
            // Only the heartbeat is gone: its PDOs still flow.
            QVERIFY(!h.health(lost).pdoStale);
            h.sim->clearFaults();
            h.run(25, [&](const RigState&) { return h.hold(); });
            QVERIFY2(h.health(lost).heartbeatOk, toString(lost));
        }
        QCOMPARE(h.rig->statistics().heartbeatLosses, 5u);
    }

    void drivesQuickStopWhenTheConsoleHeartbeatStops()
    {
        RigHarness h;
        QCOMPARE(h.bootAndActivate(), std::string());
        // The console sends the needle and a leg 1.5 mm further (within the following-error
        // window), then dies (no more read/write) while they travel there.
        RigCommand c0 = h.hold();
        c0.legTarget[2] += 0.0015;
        c0.needleDepthTarget += 0.0015;
        const double target = c0.legTarget[2];
        h.cycle(c0);
        // The console's last heartbeat left up to 10 ms before: the drives time out 20..30 ms from now.
        for (int i = 0; i < 15; ++i)
            h.advance();
        QVERIFY(h.sim->cspDrive(RigNode::SlaveLeg3).velocity() > 0.008);
        NS_COMPARE_STATE(simDrive(h, RigNode::SlaveLeg3).device().state(), Cia402State::OperationEnabled);
        bool sawQuickStop = false;
        for (int i = 0; i < 85; ++i) {
            h.advance();
            sawQuickStop =
                sawQuickStop || simDrive(h, RigNode::SlaveLeg3).device().state() == Cia402State::QuickStopActive;
        }
        QVERIFY(sawQuickStop); // the moving leg ramped down in Quick-stop-active...
        for (auto n : kDrives) {
            // ...and every drive ended switched off (0x605A = 2, written at boot).
            NS_COMPARE_STATE(simDrive(h, n).device().state(), Cia402State::SwitchOnDisabled);
            QVERIFY(simDrive(h, n).consoleHeartbeatLost());
            QCOMPARE(simDrive(h, n).lastEmcyCode(), 0x8130);
        }
        NS_COMPARE_STATE(simDrive(h, RigNode::NeedleDrive).device().state(), Cia402State::SwitchOnDisabled);
        // The legs stopped (decelerated) instead of going on to their last target.
        QCOMPARE(h.sim->cspDrive(RigNode::SlaveLeg3).velocity(), 0.0);
        QCOMPARE(h.sim->cspDrive(RigNode::NeedleDrive).velocity(), 0.0);
        const double stopped = h.sim->cspDrive(RigNode::SlaveLeg3).position();
        QVERIFY2(target - stopped > 0.2e-3, std::to_string(target - stopped).c_str()); // short of the target
        // The console comes back with its old view (operation enabled): holding must not resume
        // the drives; it sees them switched off with the EMCY, and only Enable brings them up.
        for (int i = 0; i < 20; ++i)
            h.cycle(h.hold());
        h.rig->read(h.state);
        for (auto n : kDrives) {
            NS_COMPARE_STATE(h.health(n).drive, DriveState::SwitchOnDisabled);
            QCOMPARE(h.health(n).lastEmcyCode, 0x8130);
        }
        QCOMPARE(h.sim->cspDrive(RigNode::SlaveLeg3).position(), stopped);
        RigCommand c = h.hold();
        c.driveRequest.fill(DriveRequest::Enable);
        h.run(10, [&](const RigState&) { return c; });
        for (auto n : kDrives)
            NS_COMPARE_STATE(h.health(n).drive, DriveState::OperationEnabled);
        // Held where it stopped (to the encoder's resolution: the hold target is in counts).
        QVERIFY(std::abs(h.sim->cspDrive(RigNode::SlaveLeg3).position() - stopped) <= 1e-6);
    }

    void aDriveFaultIsLatchedAndResetOnlyOnRequest()
    {
        RigHarness h;
        QCOMPARE(h.bootAndActivate(), std::string());
        QVERIFY(h.inject("drive-fault:slave-leg-2"));
        RigCommand c = h.hold();
        c.driveRequest.fill(DriveRequest::Enable); // the loop keeps asking to enable
        h.run(200, [&](const RigState&) { return c; });
        const auto& leg2 = h.health(RigNode::SlaveLeg2);
        NS_COMPARE_STATE(leg2.drive, DriveState::Fault);
        QCOMPARE(leg2.lastEmcyCode, 0x2310);
        QCOMPARE(leg2.emcyCount, 1u);
        QVERIFY(h.rig->manager().node(ix(RigNode::SlaveLeg2)).drive.faultLatched());
        NS_COMPARE_STATE(simDrive(h, RigNode::SlaveLeg2).device().state(), Cia402State::Fault);
        QCOMPARE(h.rig->emcyHistory().latest()->nodeId, 0x12);
        QCOMPARE(std::string(h.rig->emcyHistory().latest()->describe()), std::string("continuous over-current"));
        for (auto n : kDrives)
            if (n != RigNode::SlaveLeg2) NS_COMPARE_STATE(h.health(n).drive, DriveState::OperationEnabled);
        // The operator re-arms: one cycle of FaultReset, then Enable again.
        c.driveRequest[ix(RigNode::SlaveLeg2)] = DriveRequest::FaultReset;
        h.cycle(c);
        c.driveRequest[ix(RigNode::SlaveLeg2)] = DriveRequest::Enable;
        h.run(10, [&](const RigState&) { return c; });
        NS_COMPARE_STATE(h.health(RigNode::SlaveLeg2).drive, DriveState::OperationEnabled);
        QCOMPARE(h.health(RigNode::SlaveLeg2).lastEmcyCode, 0); // the drive's "error reset" EMCY
        QVERIFY(!h.rig->manager().node(ix(RigNode::SlaveLeg2)).drive.faultLatched());
        // A following error: the target jumps 5 mm (the window is 2 mm).
        RigCommand jump = h.hold();
        jump.legTarget[0] += 0.005;
        h.run(5, [&](const RigState&) { return jump; });
        NS_COMPARE_STATE(h.health(RigNode::SlaveLeg1).drive, DriveState::Fault);
        QCOMPARE(h.health(RigNode::SlaveLeg1).lastEmcyCode, 0x8611);
        QVERIFY(simDrive(h, RigNode::SlaveLeg1).device().statusword() & 0x2000);
        // activate() refuses a rig with a latched fault, naming the drive and the EMCY.
        NS_COMPARE_STATE(h.rig->activate(), RigResult::Error);
        QVERIFY2(h.rig->lastError().find("node 0x11 (slave-leg-1) is in fault (last EMCY 0x8611: following error)") !=
                     std::string::npos,
                 h.rig->lastError().c_str());
    }

    void busOffAndRecovery()
    {
        RigHarness h;
        QCOMPARE(h.bootAndActivate(), std::string());
        QVERIFY(h.inject("bus-off:slave"));
        RigResult last = RigResult::Ok;
        for (int i = 0; i < 100; ++i)
            last = h.cycle(h.hold());
        h.rig->read(h.state);
        QVERIFY(h.state.busOff);
        NS_COMPARE_STATE(last, RigResult::Error);
        QVERIFY(h.rig->statistics().sendFailures > 0);
        QCOMPARE(h.rig->statistics().busOffEvents, 1u);
        for (RigNode n : {RigNode::SlaveLeg1, RigNode::NeedleDrive, RigNode::ForceSensor}) {
            QVERIFY(h.health(n).pdoStale);
            QVERIFY(!h.health(n).heartbeatOk);
        }
        for (RigNode n : {RigNode::MasterJoint1, RigNode::MasterHandle}) {
            QVERIFY(!h.health(n).pdoStale); // the master bus is fine
            QVERIFY(h.health(n).heartbeatOk);
        }
        // The slave drives lost the console's heartbeat: quick stop, then switched off. The master
        // drives did not. Recover the bus and re-enable.
        NS_COMPARE_STATE(simDrive(h, RigNode::SlaveLeg1).device().state(), Cia402State::SwitchOnDisabled);
        QVERIFY(simDrive(h, RigNode::SlaveLeg1).consoleHeartbeatLost());
        NS_COMPARE_STATE(simDrive(h, RigNode::MasterJoint1).device().state(), Cia402State::OperationEnabled);
        QVERIFY(h.inject("bus-recover:slave"));
        RigCommand c = h.hold();
        c.driveRequest.fill(DriveRequest::Enable);
        h.run(60, [&](const RigState&) { return c; });
        QVERIFY(!h.state.busOff);
        for (std::size_t i = 0; i < kRigNodeCount; ++i) {
            QVERIFY2(!h.state.nodes[i].pdoStale, toString(static_cast<RigNode>(i)));
            QVERIFY2(h.state.nodes[i].heartbeatOk, toString(static_cast<RigNode>(i)));
            NS_COMPARE_STATE(h.state.nodes[i].drive, DriveState::OperationEnabled);
        }
        NS_COMPARE_STATE(h.cycle(h.hold()), RigResult::Ok);
    }

    void frameLossAndDelay()
    {
        RigHarness h;
        QCOMPARE(h.bootAndActivate(), std::string());
        QVERIFY(h.inject("frame-loss:2"));
        const double x0 = h.state.legLength[0];
        int k = 0;
        h.run(1500, [&](const RigState&) {
            RigCommand c = h.hold();
            c.legTarget[0] = x0 + 0.01 * std::min(k, 1000) * h.period;
            ++k;
            return c;
        });
        QVERIFY(h.sim->virtualBus(1)->framesDropped() > 50);
        QVERIFY(std::abs(h.state.legLength[0] - (x0 + 0.010)) < 2e-6); // still tracks
        for (std::size_t i = 0; i < kRigNodeCount; ++i) {
            NS_COMPARE_STATE(h.state.nodes[i].drive, DriveState::OperationEnabled);
            QVERIFY(!h.state.nodes[i].pdoStale);
        }
        QCOMPARE(h.rig->statistics().malformedTotal, 0u);
        // A 3 ms delay on both buses: the data arrive later (a ramp lags 3 ms more), nothing fails.
        h.sim->clearFaults();
        QVERIFY(h.inject("frame-delay:3"));
        k = 0;
        const double x1 = h.state.legLength[0];
        double lag = 0;
        h.run(300, [&](const RigState& s) {
            RigCommand c = h.hold();
            c.legTarget[0] = x1 + 0.01 * k * h.period;
            if (k == 299) lag = c.legTarget[0] - s.legLength[0];
            ++k;
            return c;
        });
        // 10 mm/s x (5 ms drive lag + 2 periods + 3 ms each way): about 130 um.
        QVERIFY2(lag > 110e-6 && lag < 150e-6, std::to_string(lag).c_str());
        NS_COMPARE_STATE(h.health(RigNode::SlaveLeg1).drive, DriveState::OperationEnabled);
    }

    void aStalePdoIsFlagged()
    {
        RigHarness h;
        QCOMPARE(h.bootAndActivate(), std::string());
        QVERIFY(h.inject("pdo-silent:slave-leg-1"));
        h.run(4, [&](const RigState&) { return h.hold(); });
        QVERIFY(!h.health(RigNode::SlaveLeg1).pdoStale); // within pdo_stale_cycles = 5
        h.run(4, [&](const RigState&) { return h.hold(); });
        QVERIFY(h.health(RigNode::SlaveLeg1).pdoStale);
        QVERIFY(h.health(RigNode::SlaveLeg1).pdoAge > 0.005);
        QVERIFY(h.health(RigNode::SlaveLeg1).heartbeatOk); // alive, but its data are old
        for (std::size_t i = 0; i < kRigNodeCount; ++i)
            if (i != ix(RigNode::SlaveLeg1)) QVERIFY(!h.state.nodes[i].pdoStale);
        QVERIFY(h.inject("force-silent"));
        h.run(8, [&](const RigState&) { return h.hold(); });
        QVERIFY(h.health(RigNode::ForceSensor).pdoStale);
        h.sim->clearFaults();
        h.run(3, [&](const RigState&) { return h.hold(); });
        QVERIFY(!h.health(RigNode::SlaveLeg1).pdoStale);
        QVERIFY(!h.health(RigNode::ForceSensor).pdoStale);
        QVERIFY(h.health(RigNode::SlaveLeg1).pdoAge < 0.003);
    }

    void malformedFramesAreCountedPerKindAndNotTaken()
    {
        RigHarness h;
        QCOMPARE(h.bootAndActivate(), std::string());
        const double leg2 = h.state.legLength[1];
        // The leg-2 drive's TPDOs arrive with a broken DLC (a corrupted transceiver).
        h.sim->virtualBus(1)->setCorruptor([](can::CanFrame& f) {
            f.len = 5;
            f.data[2] ^= 0x55;
        });
        h.sim->virtualBus(1)->setFaultHook([](const can::CanFrame& f) {
            can::FaultDecision d;
            d.corrupt = f.id == 0x192;
            return d;
        });
        // A foreign device on the slave bus and an SDO answer nobody asked for.
        auto intruder = h.sim->virtualBus(1)->connect("intruder");
        intruder->send(can::CanFrame::make(0x123, {1, 2, 3}));
        intruder->send(encodeSdoResponse(0x14, Sdo{SdoKind::UploadResponse, 0x1000, 0, 1, 4}));
        const auto before = h.rig->statistics();
        h.run(20, [&](const RigState&) { return h.hold(); });
        const auto after = h.rig->statistics();
        QCOMPARE(malformed(after, MalformedKind::WrongDlc) - malformed(before, MalformedKind::WrongDlc), 20u);
        QCOMPARE(malformed(after, MalformedKind::UnknownCobId) - malformed(before, MalformedKind::UnknownCobId), 1u);
        QCOMPARE(malformed(after, MalformedKind::SdoNotForUs) - malformed(before, MalformedKind::SdoNotForUs), 1u);
        QCOMPARE(h.state.malformedFrames, 22u);
        QCOMPARE(h.state.legLength[1], leg2); // the last good value, not the corrupted one
        QVERIFY(h.health(RigNode::SlaveLeg2).pdoStale);
    }

    void nonFiniteCommandsHoldAndAreCounted()
    {
        RigHarness h;
        QCOMPARE(h.bootAndActivate(), std::string());
        const double x = h.state.legLength[3];
        RigCommand c = h.hold();
        c.legTarget[3] = std::numeric_limits<double>::quiet_NaN();
        c.handleForce = std::numeric_limits<double>::infinity();
        h.run(20, [&](const RigState&) { return c; });
        QVERIFY(std::abs(h.state.legLength[3] - x) < 2e-6);
        NS_COMPARE_STATE(h.health(RigNode::SlaveLeg4).drive, DriveState::OperationEnabled);
        QCOMPARE(h.rig->statistics().invalidCommands, 40u);
        QCOMPARE(h.sim->cstDrive(RigNode::MasterHandle).appliedTorque(), 0.0);
    }

    void readAndWriteDoNotAllocate()
    {
        const long atStart = static_cast<long>(tAllocations);
        RigHarness h;
        QVERIFY(static_cast<long>(tAllocations) > atStart); // the counter sees allocations (building the rig makes many)
        QCOMPARE(h.bootAndActivate(), std::string());
        const RigCommand c = h.hold();
        long inRig = 0;
        for (int i = 0; i < 500; ++i) {
            const long before = static_cast<long>(tAllocations);
            h.rig->read(h.state);
            h.rig->write(c);
            inRig += static_cast<long>(tAllocations) - before;
            h.advance(); // the simulation may allocate; it is not the real-time path
        }
        QCOMPARE(inRig, 0L);
        QVERIFY(h.rig->statistics().framesIn > 500 * 11);
    }

    void deactivateSwitchesTheDrivesOff()
    {
        RigHarness h;
        QCOMPARE(h.bootAndActivate(), std::string());
        NS_COMPARE_STATE(h.rig->deactivate(), RigResult::Ok);
        h.advance(); // the nodes take the NMT command
        for (auto n : kDrives)
            NS_COMPARE_STATE(simDrive(h, n).device().state(), Cia402State::SwitchOnDisabled);
        QCOMPARE(h.sim->node(RigNode::SlaveLeg1).nmtState(), NmtWireState::PreOperational);
        NS_COMPARE_STATE(h.rig->write(h.hold()), RigResult::Error); // not active any more
    }
};

QTEST_GUILESS_MAIN(TestCanopenRig)
#include "tst_canopen_rig.moc"
