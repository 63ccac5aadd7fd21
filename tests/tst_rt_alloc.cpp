// Zero allocation on the loop thread: this executable replaces the global operator new/delete
// with versions that count per thread, then runs the real-time building blocks (the runner
// itself, SnapshotBuffer, SpscRing, LoopStats, master IK and FK, teleoperation with the slave IK,
// slave FK, master haptics (hold and wall), force
// path, safety supervisor with faults and re-arm, procedure, puncture detector, force-controlled
// insertion, master IK/FK and haptics) for thousands of cycles and checks that the loop thread allocated nothing.
#include "core/control/control_cycle.hpp"
#include "core/control/force_path.hpp"
#include "core/control/master_haptics.hpp"
#include "core/control/pose_measurement.hpp"
#include "core/control/teleoperation.hpp"
#include "core/kinematics/master_kinematics.hpp"
#include "core/kinematics/slave_kinematics.hpp"
#include "core/procedure/force_controlled_insertion.hpp"
#include "core/procedure/procedure.hpp"
#include "core/procedure/puncture_detector.hpp"
#include "core/rt/periodic_thread.hpp"
#include "core/rt/snapshot_buffer.hpp"
#include "core/rt/spsc_ring.hpp"
#include "core/safety/supervisor.hpp"
#include "support/counting_new.hpp"
#include "support/test_support.hpp"

#include <QtTest>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <thread>

using namespace ns;

namespace {

constexpr double kT = 1e-3;
#ifdef NDEBUG
constexpr std::uint64_t kSimCycles = 6000;
constexpr std::uint64_t kRtCycles = 2000;
#else
constexpr std::uint64_t kRtCycles = 500;
constexpr std::uint64_t kSimCycles = 3000; // unoptimised sanitizer builds: still thousands, still the fault episode
#endif

struct Sample {
    double time;
    double force;
    double depth;
    std::array<double, 4> legs;
    std::uint16_t clamps;
    std::uint8_t state;
};

/// What a GUI would read: plain data (Eigen types are not trivially copyable, so poses travel as arrays).
struct Snapshot {
    RigState rig;
    SafetyOutputs safety;
    std::array<double, 3> slaveMu{};
    std::array<double, 4> legTargets{};
    double needleDepthTarget = 0;
    std::uint16_t clamps = 0;
    LoopStatsSummary stats;
};

SlaveGeometry narrowCone()
{
    SlaveGeometry g = SlaveGeometry::defaults();
    g.tiltLimit = deg2rad(18);
    return g;
}

/// Everything one cycle touches, built before the loop starts.
struct Workbench {
    MasterGeometry master = MasterGeometry::defaults();
    MasterFkState masterFk{};
    MasterHaptics haptics{MasterHapticsConfig{}, master, kT};
    SlaveGeometry slave = narrowCone(); // so that the figure-eight reaches the wall
    Teleoperation teleop{TeleopConfig{}, slave, kT};
    ForcePath force{ForcePathConfig{}, kT};
    Supervisor supervisor{SafetyConfig{}};
    Procedure procedure{};
    PunctureDetector puncture{PunctureDetectorConfig{}, kT, PhantomLayout::defaults()};
    ForceControlledInsertion insertion{ForceControlledInsertionConfig{}, kT};
    SlaveFkState slaveFk{};
    SnapshotBuffer<Snapshot> snapshot;
    SpscRing<Sample, 1024> samples;
    SafetyInputs safety{};
    Snapshot scratch{};
    RigCommand command{};
    std::uint64_t firstCount = 0, lastCount = 0;
    std::uint64_t cycles = 0;
    bool allocateOnPurpose = false;
    bool sawFault = false;
    bool wallSeen = false;
    bool masterFkOk = true;

    Workbench()
    {
        for (auto& n : safety.rig.nodes) {
            n.drive = DriveState::OperationEnabled;
            n.nmt = NmtState::Operational;
            n.heartbeatOk = true;
        }
        safety.period = kT;
        supervisor.request(SafetyTrigger::PowerOn, 0);
        supervisor.request(SafetyTrigger::BootComplete, 0);
        SlavePose home;
        home.d = slave.plateDistanceNominal;
        TeleopInput in;
        teleop.engage(TeleopMode::Align, in, home, 0);
        supervisor.request(SafetyTrigger::Engage, 0);
        procedure.setTarget(Vec3(0, 0.005, -0.04));
        procedure.request(ProcedureTrigger::PlanConfirmed, 0);
        insertion.start(0);
    }

    void cycle(const CycleInfo& info, CycleResult& result)
    {
        if (info.index == 0) firstCount = tAllocations;
        const double t = info.time;
        const std::uint64_t k = info.index;
        // Master and handle: a slow figure-eight (its encoders from the IK, its pose from the FK,
        // as the loop sees it) and an insertion stroke; the slave follows.
        const Vec3 hand(0.7 * std::sin(0.7 * t), 0.25 * std::sin(1.4 * t), 0.2 * std::sin(0.3 * t));
        const MasterInverseResult encoders = solveMasterInverse(master, hand);
        const MasterForwardResult mfk = solveMasterForward(master, encoders.phi, masterFk);
        TeleopInput in;
        in.masterMu = mfk.mu;
        in.masterValid = mfk.status == MasterFkStatus::Converged;
        in.handlePosition = 0.02 * (1 - std::cos(0.5 * t));
        in.clutch = (k / 700) % 5 == 4;
        if (k % 1500 == 0) teleop.setMode(k % 3000 == 0 ? TeleopMode::Align : TeleopMode::Insert, in);
        const TeleopOutput out = teleop.update(in);

        // The rig "reads back" what was commanded, plus a force.
        RigState& rig = safety.rig;
        rig.time = t;
        for (int i = 0; i < 4; ++i)
            rig.legLength[i] = out.legTargets[i];
        rig.needleDepth = out.needleDepthTarget;
        rig.handlePosition = in.handlePosition;
        rig.needleForce = 0.15e3 * std::max(0.0, rig.needleDepth - 0.001) + 0.02 * std::sin(90 * t);
        rig.forceCounter = static_cast<std::uint8_t>(k);
        for (int i = 0; i < 4; ++i)
            rig.masterJoint[i] = encoders.phi[i];
        safety.fkEvaluated = true;
        safety.fkStatus = mfk.status;
        safety.fkResidual = mfk.residual;

        // The master's haptics: hold while inserting, the workspace wall while orienting.
        MasterHapticsInput hin;
        hin.mode = out.mode == TeleopMode::Insert || out.mode == TeleopMode::Retract ? HapticsMode::Hold
                   : out.mode == TeleopMode::Clutch                                  ? HapticsMode::Free
                                                                                     : HapticsMode::Wall;
        hin.phi = encoders.phi;
        hin.mu = mfk.mu;
        hin.fkValid = in.masterValid;
        hin.tiltExcess = out.tiltExcess;
        hin.tiltRestoreAxis = out.tiltRestoreAxis;
        hin.rollExcess = out.rollExcess;
        hin.rollAxis = out.rollAxis;
        const MasterHapticsOutput torque = haptics.update(hin);
        wallSeen |= torque.wallActive;
        const SlaveForwardResult fk = solveSlaveForward(slave, out.legTargets, slaveFk);

        const ForcePathOutput f = force.update({rig.needleForce, rig.handlePosition, true, false});
        if (k == 100) force.requestTare();
        puncture.update(f.needleForceFiltered, rig.needleDepth, t);
        insertion.update(f.needleForceFiltered);
        procedure.update(measureProcedure(fk.pose, rig.needleDepth, procedure.plan().targetFromRcm()), t);
        procedure.clearEvents();

        // Safety, with a force fault and its re-arm in the middle of the run.
        safety.needleForce = (k >= 2000 && k < 2010) ? 9.0 : f.needleForceTared;
        safety.slaveCommanded = true;
        safety.lastHandleForce = command.handleForce;
        const SafetyOutputs& s = supervisor.update(safety);
        sawFault |= s.state == SafetyState::Fault;
        if (k == 2500) {
            supervisor.request(SafetyTrigger::Rearm, t);
            supervisor.request(SafetyTrigger::Engage, t);
        }
        command.handleForce = f.handleForce;
        for (int i = 0; i < 4; ++i)
            command.masterJointTorque[i] = torque.torque[i];
        for (int i = 0; i < 4; ++i)
            command.legTarget[i] = out.legTargets[i];
        command.needleDepthTarget = out.needleDepthTarget;
        applySafetyReactions(s, command);

        // Hand-offs: the latest snapshot for the GUI, a sample for the recorder.
        scratch.rig = rig;
        scratch.safety = s;
        for (int i = 0; i < 3; ++i)
            scratch.slaveMu[i] = out.slaveTarget.mu[i];
        for (int i = 0; i < 4; ++i)
            scratch.legTargets[i] = out.legTargets[i];
        scratch.needleDepthTarget = out.needleDepthTarget;
        scratch.clamps = out.clamps;
        snapshot.write(scratch);
        samples.push(
            {t, rig.needleForce, rig.needleDepth, command.legTarget, out.clamps, static_cast<std::uint8_t>(s.state)});
        result.fkIterations = mfk.iterations;
        masterFkOk &= mfk.status == MasterFkStatus::Converged;
        if (allocateOnPurpose && k == 10) ::operator delete(::operator new(8)); // the positive control
        ++cycles;
        lastCount = tAllocations;
    }
};

std::uint64_t runOnLoopThread(Workbench& w, LoopTimeMode mode, double rateHz, std::uint64_t cycles)
{
    PeriodicThreadOptions o;
    o.timeMode = mode;
    o.rateHz = rateHz;
    o.maxCycles = cycles;
    o.realTime.schedFifo = false;
    o.realTime.lockMemory = false;
    o.statsPublishEvery = 50; // the summary snapshot is part of what must not allocate
    std::atomic<bool> done{false};
    std::thread recorder([&] {
        Sample s;
        while (!done.load()) {
            while (w.samples.pop(s)) {
            }
            std::this_thread::sleep_for(std::chrono::microseconds(200)); // a recorder drains in batches
        }
    });
    PeriodicThread loop([&](const CycleInfo& i, CycleResult& r) { w.cycle(i, r); }, o);
    loop.start();
    loop.join();
    done = true;
    recorder.join();
    return loop.stats().cycles();
}

} // namespace

class TestRtAlloc : public QObject {
    Q_OBJECT
private slots:
    void theCounterCounts()
    {
        // Direct calls of the allocation functions: unlike new-expressions they cannot be elided.
        const std::uint64_t before = tAllocations;
        void* p = ::operator new(64);
        ::operator delete(p);
        void* q = ::operator new[](64, std::align_val_t{64});
        ::operator delete[](q, std::align_val_t{64});
        QCOMPARE(tAllocations - before, std::uint64_t{2});
        Workbench w;
        w.allocateOnPurpose = true;
        runOnLoopThread(w, LoopTimeMode::Simulated, 1000, 50);
        QCOMPARE(w.lastCount - w.firstCount, std::uint64_t{1}); // exactly the one on purpose
    }
    void simulatedTimeCyclesAllocateNothing()
    {
        Workbench w;
        const std::uint64_t n = runOnLoopThread(w, LoopTimeMode::Simulated, 1000, kSimCycles);
        QCOMPARE(n, kSimCycles);
        QCOMPARE(w.cycles, kSimCycles);
        QCOMPARE(w.lastCount - w.firstCount, std::uint64_t{0});
        // The run did what it says: a fault was latched and re-armed, samples were handed over.
        QCOMPARE(w.samples.pushedCount() + w.samples.overflowCount(), kSimCycles);
        QVERIFY(w.sawFault);
        QVERIFY(w.masterFkOk); // the master FK tracked the whole figure-eight
        QVERIFY(w.wallSeen);   // and the haptic wall was rendered
        QVERIFY2(isEngaged(w.supervisor.state()), toString(w.supervisor.state())); // re-armed and engaged again
        QVERIFY(w.snapshot.version() > kSimCycles);
    }
    void realTimeCyclesAllocateNothing()
    {
        Workbench w;
        const std::uint64_t n = runOnLoopThread(w, LoopTimeMode::RealTime, 4000, kRtCycles); // 0.5 s optimised
        QCOMPARE(n, kRtCycles);
        QCOMPARE(w.lastCount - w.firstCount, std::uint64_t{0});
    }
    // The one pose measurement of the control cycle and the trace decoder: the pose of a known
    // rig state, without allocating, and what ControlCycle::step records is exactly that; parts
    // not measured read NaN and the last valid slave pose is held.
    void poseMeasurementIsTheCyclesAndAllocatesNothing()
    {
        const ControlCycleConfig cc = controlCycleConfigFromJson(
            parseJsonText(test::readFile(test::resourcePath("config/default-rig.json")), "default").value());
        const Vec3 mu(0.05, -0.08, 0.1);
        const MasterInverseResult mik = solveMasterInverse(cc.master, mu);
        QCOMPARE(mik.status, MasterIkStatus::Ok);
        SlavePose pose;
        pose.mu = Vec3(0.04, 0.02, -0.03);
        pose.d = cc.slave.plateDistanceNominal;
        const SlaveInverseResult sik = solveSlaveInverse(cc.slave, pose);
        QCOMPARE(sik.status, SlaveStatus::Ok);
        RigState st{};
        for (int m = 0; m < 4; ++m) {
            st.masterJoint[static_cast<std::size_t>(m)] = cc.master.encoderFromJoint(m, mik.phi[m]);
            st.legLength[static_cast<std::size_t>(m)] = sik.legs[m];
        }
        st.needleDepth = 0.012;

        PoseTracker tracker;
        tracker.masterOptions.residualFaultThreshold = cc.control.safety.residualLimit;
        const PoseTracker fresh = tracker;
        const std::uint64_t before = tAllocations;
        const MeasuredPose p = measurePose(cc.master, cc.slave, st, tracker);
        QCOMPARE(tAllocations - before, std::uint64_t{0});
        QCOMPARE(p.master.status, MasterFkStatus::Converged);
        QVERIFY((p.master.mu - mu).norm() < 1e-9);
        QVERIFY((p.slave.mu - pose.mu).norm() < 1e-9);
        QVERIFY(std::abs(p.slave.d - pose.d) < 1e-12);
        QVERIFY(p.slaveMeasured && p.tipMeasured);
        QVERIFY((p.tip - needleTip(pose, st.needleDepth)).norm() < 1e-9);

        // The cycle's sample is the same function's output, to the bit.
        ControlCycle cycle(cc);
        RigCommand cmd{};
        cycle.step(0.0, st, cmd);
        PoseTracker again = fresh;
        ControlSample s{};
        writePose(measurePose(cc.master, cc.slave, st, again), s);
        QCOMPARE(cycle.sample().masterJoint, s.masterJoint);
        QCOMPARE(cycle.sample().masterMu, s.masterMu);
        QCOMPARE(cycle.sample().masterResidual, s.masterResidual);
        QCOMPARE(cycle.sample().fkStatus, s.fkStatus);
        QCOMPARE(cycle.sample().slaveMu, s.slaveMu);
        QCOMPARE(cycle.sample().slavePlateDistance, s.slavePlateDistance);
        QCOMPARE(cycle.sample().tipPosition, s.tipPosition);

        // Not measured: a master joint (its bus absent) and the slave legs.
        MeasuredParts parts;
        parts.masterJoint[1] = false;
        parts.slaveLegs = false;
        RigState moved = st;
        moved.legLength.fill(0.5); // not measured: no effect
        const MeasuredPose q = measurePose(cc.master, cc.slave, moved, tracker, parts);
        QVERIFY(std::isnan(q.phi[1]) && !std::isnan(q.phi[0]));
        QVERIFY(q.master.status != MasterFkStatus::Converged);
        QVERIFY(!q.slaveMeasured && !q.tipMeasured);
        QVERIFY((q.slave.mu - pose.mu).norm() < 1e-9); // the last valid pose, held
        ControlSample n{};
        writePose(q, n);
        QVERIFY(std::isnan(n.masterJoint[1]) && std::isnan(n.slaveMu[0]) && std::isnan(n.slavePlateDistance));
        QVERIFY(std::isnan(n.tipPosition[0]) && std::isnan(n.tipPosition[2]));
    }
    void loopStatsAndHistogramsAllocateNothing()
    {
        LoopStats s;
        const std::uint64_t before = tAllocations;
        std::int64_t t = 0;
        for (int i = 0; i < 20000; ++i) {
            s.recordCycle({t, t + 1000 * (i % 97), t + 50000, 1000000, i % 4});
            t += 1000000;
            if (i % 1000 == 0) (void)s.summary();
        }
        QCOMPARE(tAllocations - before, std::uint64_t{0});
        QCOMPARE(s.cycles(), std::uint64_t{20000});
    }
};

QTEST_GUILESS_MAIN(TestRtAlloc)
#include "tst_rt_alloc.moc"
