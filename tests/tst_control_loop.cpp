// The integrated loop on the simulated rig: boot over CANopen, engage, insert, a fault, and the
// proof that the loop's own part of every cycle (rig read -> commands -> ControlCycle::step ->
// rig write -> snapshot and rings) allocates nothing on the loop thread. The simulated world
// (nodes and physics, stepped in the before-cycle hook) is the hardware stand-in and is not counted.
#include "core/planning/segment_geometry.hpp"
#include "hardware/sim/sim_stack.hpp"
#include "support/counting_new.hpp"
#include "support/test_support.hpp"
#include "support/verify_ok.hpp"

#include <QTemporaryDir>
#include <QtTest>
#include <atomic>
#include <chrono>
#include <thread>

using namespace ns;

namespace {

/// The console's rig with read/write failures injected on top (its CAN side stays healthy).
class FailingRig final : public RigInterface {
public:
    explicit FailingRig(RigInterface& inner) : inner_(inner) {}
    bool failRead = false, failWrite = false;

    RigResult configure() override { return inner_.configure(); }
    RigResult activate() override { return inner_.activate(); }
    RigResult read(RigState& state) override
    {
        const RigResult r = inner_.read(state);
        return failRead ? RigResult::Error : r;
    }
    RigResult write(const RigCommand& command) override
    {
        const RigResult r = inner_.write(command);
        return failWrite ? RigResult::Error : r;
    }
    RigResult deactivate() override { return inner_.deactivate(); }
    std::string lastError() const override
    {
        return failRead || failWrite ? "bus adapter unplugged (injected)" : inner_.lastError();
    }

private:
    RigInterface& inner_;
};

bool hasFault(const ControlSnapshot& s, FaultKind k)
{
    for (std::size_t i = 0; i < s.faultCount; ++i)
        if (s.faults[i].kind == k) return true;
    return false;
}

/// The reason of the first Fault event in the ring ("" when none), emptying the ring.
std::string firstFaultReason(ControlLoop& loop)
{
    std::string reason;
    SessionEvent e;
    while (loop.events().pop(e))
        if (e.kind == SessionEventKind::Fault && reason.empty()) reason = e.reason;
    return reason;
}

/// The console's loop run cycle by cycle by hand on the simulated rig (no thread, deterministic);
/// the loop's own part of each cycle (rig read -> commands -> step -> write -> snapshot) counted by
/// the allocation counter, the simulated world's step not.
struct HandLoop {
    sim::SimStack& stack;
    ControlLoop loop;
    CycleInfo info{};
    std::uint64_t allocations = 0;
    double handle = 0;

    static PeriodicThreadOptions options()
    {
        PeriodicThreadOptions o;
        o.timeMode = LoopTimeMode::Simulated;
        return o;
    }
    explicit HandLoop(sim::SimStack& s) : stack(s), loop(s.rig(), s.cycle(), options())
    {
        info.period = s.period();
        handle = s.simRig().groundTruth().handlePosition;
    }
    void cycle()
    {
        stack.advanceWorld();
        const std::uint64_t mark = tAllocations;
        loop.runCycle(info);
        allocations += tAllocations - mark;
        ++info.index;
        info.time += info.period;
    }
    /// n cycles with the handle moving at `speed` (m/s; the needle follows at half of it).
    void run(int n, double speed = 0)
    {
        for (int i = 0; i < n; ++i) {
            handle += speed * info.period;
            stack.simRig().virtualOperator().setTargetPose(Vec3::Zero(), handle);
            cycle();
        }
    }
    /// Boot done: engage (the needle out: align), then lock the orientation (insert).
    void engageAndInsert()
    {
        run(50);
        loop.sendCommand({OperatorAction::Engage});
        run(250);
        loop.sendCommand({OperatorAction::SelectInsert});
        run(10);
    }
    ControlSnapshot snapshot() const { return loop.snapshot(); }
};

Vec3 tipOf(const ControlSnapshot& s)
{
    return Vec3(s.sample.tipPosition[0], s.sample.tipPosition[1], s.sample.tipPosition[2]);
}

} // namespace

class TestControlLoop : public QObject {
    Q_OBJECT
private:
    static Json config()
    {
        return parseJsonText(test::readFile(test::resourcePath("config/default-rig.json")), "default").value();
    }

private slots:
    void createReturnsErrorsWithoutThrowing()
    {
        const auto made = [](const Json& config, const sim::SimStackOptions& so) {
            try {
                return sim::SimStack::create(config, so);
            } catch (...) {
                return Result<std::unique_ptr<sim::SimStack>>(Error{"SimStack::create", "threw"});
            }
        };
        sim::SimStackOptions so;
        so.realTimeScheduling = false;
        // The simulated rig's Error (its own section), then the console stack's (the loop's).
        Json shortLegs = config();
        shortLegs["slave"]["leg_max_mm"] = 81;
        auto home = made(shortLegs, so);
        QVERIFY(!home.ok());
        QVERIFY2(home.error().what == "slave.leg_max_mm", home.error().message().c_str());
        QVERIFY2(home.error().why.find("at the nominal home pose") != std::string::npos &&
                     home.error().why.find("home is unreachable") != std::string::npos,
                 home.error().message().c_str());
        Json badLoop = config();
        badLoop["loop"]["rate_hz"] = 0;
        auto loop = made(badLoop, so);
        QVERIFY(!loop.ok());
        QCOMPARE(loop.error().what, std::string("loop.rate_hz"));
        QVERIFY2(!loop.error().why.empty(), loop.error().message().c_str());
        // Options outside what the loop's thread runs: named, not thrown by PeriodicThread.
        sim::SimStackOptions margin = so;
        margin.spinMargin = 1.5e-3;
        auto spin = made(config(), margin);
        QVERIFY(!spin.ok());
        QCOMPARE(spin.error().what, std::string("spin margin"));
        QCOMPARE(spin.error().why, std::string("1500 us is out of range [0, 1000) us (the loop's period)"));
        sim::SimStackOptions speed = so;
        speed.timeMode = LoopTimeMode::RealTime;
        speed.speed = 0;
        auto stopped = made(config(), speed);
        QVERIFY(!stopped.ok());
        QCOMPARE(stopped.error().what, std::string("speed"));
        QCOMPARE(stopped.error().why, std::string("the loop rate 0 Hz is out of range (0, 4000] Hz (speed 0)"));
        // A trace file that cannot be created: the trace's Error names the file.
        sim::SimStackOptions trace = so;
        trace.tracePath = "/nonexistent-dir-ns/trace.log";
        auto traced = made(config(), trace);
        QVERIFY(!traced.ok());
        QVERIFY2(traced.error().message().find("/nonexistent-dir-ns/trace.log") != std::string::npos,
                 traced.error().message().c_str());
        // And a good configuration builds and boots.
        auto good = made(config(), so);
        NS_VERIFY_OK(good);
        NS_VERIFY_OK((*good)->boot());
    }

    void bootsEngagesInsertsWithoutAllocating()
    {
        const auto stackOwner = ns::test::valueOf(sim::SimStack::create(config()));
        sim::SimStack& stack = *stackOwner;
        NS_VERIFY_OK(stack.boot());
        std::uint64_t counted = 0, mark = 0, cycles = 0;
        double handle0 = stack.simRig().groundTruth().handlePosition;
        double handle = handle0;
        int phase = 0;
        const double period = stack.period();
        stack.setWorldHook([&](double t) {
            ControlLoop& loop = stack.loop();
            if (phase == 0 && t > 0.05) {
                loop.sendCommand({OperatorAction::Engage});
                phase = 1;
            } else if (phase == 1 && t > 0.3) {
                loop.sendCommand({OperatorAction::SelectInsert});
                phase = 2;
            } else if (phase == 2) {
                handle += 0.010 * period; // needle 5 mm/s
                stack.simRig().virtualOperator().setTargetPose(Vec3::Zero(), handle);
                if (t > 2.5) phase = 3;
            } else if (phase == 3) {
                loop.sendCommand({OperatorAction::EmergencyStop});
                phase = 4;
            } else if (phase == 4 && t > 2.7) {
                loop.requestStop();
            }
            mark = tAllocations; // what the loop does from here until the after-cycle hook is counted
        });
        stack.loop().setAfterCycle([&](const CycleInfo&) {
            counted += tAllocations - mark;
            ++cycles;
        });
        stack.start();
        stack.loop().join();
        QVERIFY(cycles > 2500);
        QCOMPARE(counted, std::uint64_t{0});
        // It really did the procedure: depth reached, skin punctured, then the stop.
        const ControlSnapshot snap = stack.loop().snapshot();
        QVERIFY2(snap.sample.needleDepth > 0.008, std::to_string(snap.sample.needleDepth).c_str());
        QVERIFY(snap.punctures >= 1);
        QCOMPARE(static_cast<int>(snap.state), static_cast<int>(SafetyState::EmergencyStop));
        QCOMPARE(snap.samplesDropped, std::uint64_t{0});
        // Events reached the ring: engage, insert, the puncture and the stop.
        SessionEvent e;
        int transitions = 0, punctures = 0;
        while (stack.loop().events().pop(e)) {
            if (e.kind == SessionEventKind::StateTransition) ++transitions;
            if (e.kind == SessionEventKind::Puncture) ++punctures;
        }
        QVERIFY(transitions >= 3);
        QVERIFY(punctures >= 1);
    }

    void monitorTraceAndBusStatsAllocateNothing()
    {
        // The diagnostics path on the loop thread: every frame through the monitor (counters, wire
        // time, a record into the frame monitor ring) and the armable trace, the bus counters
        // copied into the snapshot each cycle; meanwhile the "GUI" (this thread) drains the ring
        // and arms, then disarms, a trace. Nothing of that may allocate on the loop thread.
        const auto stackOwner = ns::test::valueOf(sim::SimStack::create(config()));
        sim::SimStack& stack = *stackOwner;
        NS_VERIFY_OK(stack.boot());
        QTemporaryDir dir;
        const std::string tracePath = dir.filePath("run.log").toStdString();
        std::uint64_t counted = 0, mark = 0;
        std::atomic<std::uint64_t> cycles{0};
        std::atomic<int> phase{0}; // 0 before the trace, 1 armed, 2 disarmed
        stack.setWorldHook([&](double) { mark = tAllocations; });
        stack.loop().setAfterCycle([&](const CycleInfo&) {
            counted += tAllocations - mark;
            const std::uint64_t n = cycles.fetch_add(1) + 1;
            if (n >= 3000 && phase.load() == 2) stack.loop().requestStop();
        });
        rig::RigStack& console = stack.consoleStack();
        can::FrameMonitorRing& ring = console.frameMonitor();
        std::vector<can::MonitorRecord> buffer(4096);
        std::uint64_t drained = 0, syncs = 0, tpdosIn = 0;
        const auto drain = [&] {
            while (const std::size_t n = ring.popBatch(buffer.data(), buffer.size())) {
                drained += n;
                for (std::size_t i = 0; i < n; ++i) {
                    syncs += buffer[i].tx() && buffer[i].id == 0x080;
                    tpdosIn += !buffer[i].tx() && (buffer[i].id & 0x780) == 0x180;
                }
            }
        };
        drain(); // the boot's frames
        stack.start();
        std::uint64_t armedAt = 0;
        while (stack.loop().running()) {
            drain();
            if (phase == 0 && cycles > 500) {
                NS_VERIFY_OK(console.startTrace(tracePath));
                armedAt = cycles;
                phase = 1;
            } else if (phase == 1 && cycles > armedAt + 1000) { // this thread may be descheduled
                console.stopTrace();
                phase = 2;
            }
            std::this_thread::sleep_for(std::chrono::microseconds(200));
        }
        stack.loop().join();
        drain();
        QCOMPARE(counted, std::uint64_t{0});
        QVERIFY(cycles >= 3000);

        // Every frame the monitors counted reached the ring's consumer or was counted as lost.
        const ControlSnapshot snap = stack.loop().snapshot();
        QCOMPARE(int(snap.rig.busCount), 2);
        std::uint64_t frames = 0;
        for (std::size_t i = 0; i < snap.rig.busCount; ++i) {
            const BusDiagnostics& b = snap.rig.buses[i];
            QVERIFY(b.framesIn > 3000 && b.framesOut > 3000);
            QVERIFY2(b.load > 0.05 && b.load < 1.0, std::to_string(b.load).c_str());
            QCOMPARE(b.sendFailures, std::uint64_t{0});
            frames += b.framesIn + b.framesOut + b.errorFrames;
        }
        QCOMPARE(drained + ring.overflowCount(), frames);
        QVERIFY(syncs >= 2 * 3000 - 2 * ring.overflowCount()); // one SYNC per bus and cycle
        QVERIFY(tpdosIn > 0);
        QCOMPARE(std::string(snap.rig.buses[0].name), std::string("master"));

        // The trace holds the armed stretch only (at least 1000 cycles of both buses, never the
        // boot nor the first 500 cycles) and reads back.
        const auto master = ns::test::readTrace(tracePath);
        const auto slave = ns::test::readTrace(sim::tracePathFor(tracePath, "slave", 1));
        QVERIFY2(master.size() > 1000 * 10, std::to_string(master.size()).c_str());
        QVERIFY(slave.size() > 1000 * 11);
        QVERIFY(master.size() < snap.rig.buses[0].framesIn + snap.rig.buses[0].framesOut - 500 * 11);
        const rig::TraceStatus ts = console.traceStatus();
        QVERIFY(!ts.armed);
        QCOMPARE(ts.written, std::uint64_t(master.size() + slave.size()));
    }

    void positiveControlCountsAnAllocation()
    {
        const auto stackOwner = ns::test::valueOf(sim::SimStack::create(config()));
        sim::SimStack& stack = *stackOwner;
        NS_VERIFY_OK(stack.boot());
        std::uint64_t counted = 0, mark = 0;
        int n = 0;
        stack.setWorldHook([&](double) { mark = tAllocations; });
        stack.loop().setAfterCycle([&](const CycleInfo&) {
            counted += tAllocations - mark;
            if (++n == 10) stack.loop().requestStop();
        });
        // A command whose handling allocates nothing, then one cycle where we allocate on purpose
        // inside the counted window (from the after hook, before it reads the counter).
        stack.loop().setAfterCycle([&](const CycleInfo&) {
            if (n == 5) ::operator delete(::operator new(16));
            counted += tAllocations - mark;
            if (++n == 10) stack.loop().requestStop();
        });
        stack.start();
        stack.loop().join();
        QCOMPARE(counted, std::uint64_t{1});
    }

    void rigReadOrWriteErrorIsASupervisorFault()
    {
        const auto stackOwner = ns::test::valueOf(sim::SimStack::create(config()));
        sim::SimStack& stack = *stackOwner;
        NS_VERIFY_OK(stack.boot());
        FailingRig rig(stack.rig());
        PeriodicThreadOptions options;
        options.timeMode = LoopTimeMode::Simulated;
        ControlLoop loop(rig, stack.cycle(), options); // cycles run by hand, no thread
        CycleInfo info;
        info.period = stack.period();
        const auto cycle = [&] {
            stack.advanceWorld(); // what the stack's own loop does before each cycle
            loop.runCycle(info);
            ++info.index;
            info.time += info.period;
        };
        const auto state = [&] { return static_cast<int>(loop.snapshot().state); };
        for (int i = 0; i < 3; ++i)
            cycle();
        QCOMPARE(state(), static_cast<int>(SafetyState::Ready));
        QCOMPARE(firstFaultReason(loop), std::string());

        // A failed read: a fault in that very cycle, everything stopped, the rig's words in the event.
        rig.failRead = true;
        cycle();
        QCOMPARE(state(), static_cast<int>(SafetyState::Fault));
        QVERIFY(hasFault(loop.snapshot(), FaultKind::RigIo));
        QVERIFY(loop.snapshot().reactions & kReactSlaveQuickStop);
        QVERIFY(loop.snapshot().reactions & kReactNeedleQuickStop);
        std::string reason = firstFaultReason(loop);
        QVERIFY2(reason.find("rig-io-error, read failed: bus adapter unplugged (injected)") != std::string::npos,
                 reason.c_str());
        QCOMPARE(loop.rigErrors(), std::uint64_t{1});

        // Re-arm is refused while the reads fail, accepted once they succeed again.
        loop.sendCommand({OperatorAction::Rearm});
        cycle();
        QCOMPARE(state(), static_cast<int>(SafetyState::Fault));
        rig.failRead = false;
        cycle();
        loop.sendCommand({OperatorAction::Rearm});
        cycle();
        QCOMPARE(state(), static_cast<int>(SafetyState::Ready));
        firstFaultReason(loop);

        // A failed write: the fault comes with the next cycle (the command did not go out).
        rig.failWrite = true;
        cycle();
        rig.failWrite = false;
        QCOMPARE(state(), static_cast<int>(SafetyState::Ready));
        cycle();
        QCOMPARE(state(), static_cast<int>(SafetyState::Fault));
        reason = firstFaultReason(loop);
        QVERIFY2(reason.find("rig-io-error, write failed") != std::string::npos, reason.c_str());
        QCOMPARE(loop.rigErrors(), std::uint64_t{3});
    }

    void retractingOutReturnsToAlignWithoutARefusal()
    {
        // Engage, insert 4 mm, Retract, the hand back until the needle is out: the supervisor goes
        // Retract -> Align by itself, and nothing on the way is refused (before the fix its
        // automatic retract-complete was refused once, and the operator read "Refused").
        const auto stackOwner = ns::test::valueOf(sim::SimStack::create(config()));
        sim::SimStack& stack = *stackOwner;
        NS_VERIFY_OK(stack.boot());
        HandLoop h(stack);
        const double handle0 = h.handle;
        h.engageAndInsert();
        for (int i = 0; i < 4000 && h.snapshot().sample.needleDepth < 0.004; ++i)
            h.run(1, 0.010); // needle 5 mm/s
        QVERIFY2(h.snapshot().sample.needleDepth >= 0.004, std::to_string(h.snapshot().sample.needleDepth).c_str());
        h.loop.sendCommand({OperatorAction::SelectRetract});
        for (int i = 0; i < 6000 && h.snapshot().state != SafetyState::Align; ++i)
            h.run(1, h.handle > handle0 - 0.002 ? -0.010 : 0);
        QCOMPARE(static_cast<int>(h.snapshot().state), static_cast<int>(SafetyState::Align));
        SessionEvent e;
        bool retractToAlign = false;
        while (h.loop.events().pop(e)) {
            const std::string reason = e.reason;
            QVERIFY2(reason.find("refused") == std::string::npos, reason.c_str());
            if (e.kind == SessionEventKind::StateTransition && e.from == static_cast<int>(SafetyState::Retract) &&
                e.to == static_cast<int>(SafetyState::Align))
                retractToAlign = true;
        }
        QVERIFY(retractToAlign);
    }

    void slowCyclesInSimulatedTimeAreNoOverrunFault()
    {
        // A loaded machine or a sanitizer build: every cycle takes longer than a period of wall
        // clock. In simulated time the world waits for the controller, so that is no overrun;
        // before the fix this run latched loop-overrun-streak after five such cycles.
        const auto stackOwner = ns::test::valueOf(sim::SimStack::create(config()));
        sim::SimStack& stack = *stackOwner;
        NS_VERIFY_OK(stack.boot());
        PeriodicThreadOptions options;
        options.timeMode = LoopTimeMode::Simulated;
        options.maxCycles = 40;
        options.statsPublishEvery = 1;
        ControlLoop loop(stack.rig(), stack.cycle(), options);
        const auto slow = std::chrono::duration<double>(2.5 * stack.period());
        loop.setBeforeCycle([&](const CycleInfo&) {
            stack.advanceWorld();
            std::this_thread::sleep_for(slow);
        });
        loop.start();
        loop.join();
        const ControlSnapshot s = loop.snapshot();
        QVERIFY2(s.loop.deadlineMisses >= 30, std::to_string(s.loop.deadlineMisses).c_str()); // measured...
        QVERIFY(!hasFault(s, FaultKind::LoopOverrun));                                        // ...not a fault
        QCOMPARE(static_cast<int>(s.state), static_cast<int>(SafetyState::Ready));
        QCOMPARE(firstFaultReason(loop), std::string());
    }

    void shaftDistanceToTheStructureIsInTheSnapshot()
    {
        const auto stackOwner = ns::test::valueOf(sim::SimStack::create(config()));
        sim::SimStack& stack = *stackOwner;
        NS_VERIFY_OK(stack.boot());
        HandLoop h(stack);
        h.run(3);
        QVERIFY(std::isnan(h.snapshot().breachDistance)); // no structure: NaN
        // A vessel across the needle's path, 6 mm deep, its axis 8 mm beside the needle's axis.
        const Vec3 from(-0.02, 0.008, -0.006), to(0.02, 0.008, -0.006);
        const double radius = 0.0015;
        QVERIFY(h.loop.sendCommand(setStructureCommand(from, to, radius)));
        h.engageAndInsert();
        const double before = h.snapshot().breachDistance;
        // The needle out: its shaft is the RCM, 10 mm from the vessel's axis.
        QVERIFY2(std::abs(before - 0.0085) < 2e-4, std::to_string(before).c_str());
        double tipOnly = 0;
        for (int i = 0; i < 2600; ++i) {
            h.run(1, 0.010);
            const ControlSnapshot s = h.snapshot();
            const Vec3 tip = tipOf(s);
            const double expected = planning::segmentDistance(Vec3::Zero(), tip, from, to) - radius;
            QVERIFY2(std::abs(s.breachDistance - expected) < 1e-12, std::to_string(s.breachDistance).c_str());
            tipOnly = planning::distanceToSegment(tip, from, to) - radius;
        }
        const ControlSnapshot s = h.snapshot();
        QVERIFY2(s.sample.needleDepth > 0.010, std::to_string(s.sample.needleDepth).c_str());
        // The tip went 4+ mm past the vessel's depth: the tip alone is farther, the shaft is not.
        QVERIFY2(std::abs(s.breachDistance - 0.0065) < 2e-4, std::to_string(s.breachDistance).c_str());
        QVERIFY2(tipOnly > s.breachDistance + 5e-4, std::to_string(tipOnly).c_str());
        QVERIFY(std::abs(s.breachMinDistance - s.breachDistance) < 2e-4);
        QCOMPARE(static_cast<int>(s.breachLevel), static_cast<int>(planning::BreachLevel::Clear));
        QCOMPARE(h.allocations, std::uint64_t{0}); // the command, the distance, the snapshot: nothing allocated
        h.loop.sendCommand({OperatorAction::ClearStructure});
        h.run(2);
        QVERIFY(std::isnan(h.snapshot().breachDistance));
        bool noted = false;
        SessionEvent e;
        while (h.loop.events().pop(e))
            noted |= std::string(e.reason).find("critical structure set: (-20.0, 8.0, -6.0) -> (20.0, 8.0, -6.0) mm, "
                                                "radius 1.50 mm") != std::string::npos;
        QVERIFY(noted);
    }

    void insertionTowardAVesselWarnsThenHoldsAndRetractsThenRearms()
    {
        const auto stackOwner = ns::test::valueOf(sim::SimStack::create(config()));
        sim::SimStack& stack = *stackOwner;
        NS_VERIFY_OK(stack.boot());
        HandLoop h(stack);
        h.run(3);
        // A vessel across the path 10 mm deep, its axis 2.5 mm beside the needle's: the shaft's
        // distance to its wall falls to 3 mm (the warning) at about 6.2 mm depth, to 1.5 mm (the
        // hold) at about 8.3 mm, and would reach 1.0 mm at 10 mm.
        const Vec3 from(-0.02, 0.0025, -0.010), to(0.02, 0.0025, -0.010);
        h.loop.sendCommand(setStructureCommand(from, to, 0.0015));
        h.engageAndInsert();
        double warnedAt = -1, heldAt = -1, heldDepth = -1, previous = 1;
        for (int i = 0; i < 3000 && heldAt < 0; ++i) {
            h.run(1, 0.010); // needle 5 mm/s: 5 um per cycle
            const ControlSnapshot s = h.snapshot();
            if (warnedAt < 0 && s.breachLevel == planning::BreachLevel::Warning) {
                warnedAt = s.breachDistance;
                QVERIFY2(previous > 0.003, std::to_string(previous).c_str()); // the cycle before: not yet
            }
            if (s.needleHold.latched) {
                heldAt = s.breachDistance;
                heldDepth = s.needleHold.depth;
                QVERIFY2(previous > 0.0015, std::to_string(previous).c_str());
            }
            previous = s.breachDistance;
        }
        QVERIFY2(warnedAt <= 0.003 && warnedAt > 0.00299, std::to_string(warnedAt).c_str());
        QVERIFY2(heldAt <= 0.0015 && heldAt > 0.00149, std::to_string(heldAt).c_str());
        QVERIFY2(std::abs(heldDepth - 0.0083) < 3e-4, std::to_string(heldDepth).c_str());
        // The hand keeps pushing for 0.5 s: the needle goes no deeper, the state is still insert.
        h.loop.sendCommand({OperatorAction::Rearm}); // refused: the shaft is still within 1.5 mm
        double deepest = 0;
        for (int i = 0; i < 500; ++i) {
            h.run(1, 0.010);
            deepest = std::max(deepest, h.snapshot().sample.needleDepth);
        }
        qInfo("needle hold at %.4f mm depth; deepest after it %.4f mm; at the end %.4f mm", heldDepth * 1e3,
              deepest * 1e3, h.snapshot().sample.needleDepth * 1e3);
        // The drive's lag behind its target at 5 mm/s carries it ~0.13 mm on before it comes back
        // to the depth held (measured at detection); then it stays there.
        QVERIFY2(deepest <= heldDepth + 2e-4, std::to_string(deepest).c_str());
        QVERIFY(std::abs(h.snapshot().sample.needleDepth - heldDepth) < 2e-5);
        ControlSnapshot s = h.snapshot();
        QCOMPARE(static_cast<int>(s.state), static_cast<int>(SafetyState::Insert));
        QCOMPARE(int(s.faultCount), 0);
        QVERIFY(s.needleHold.latched);
        QVERIFY(s.breachDistance > 0.0013);
        // Pulling the handle back takes the needle out; clear of the structure, the re-arm is accepted.
        h.run(1500, -0.010);
        s = h.snapshot();
        QVERIFY2(s.sample.needleDepth < heldDepth - 0.002, std::to_string(s.sample.needleDepth).c_str());
        QVERIFY(s.needleHold.latched);
        h.loop.sendCommand({OperatorAction::Rearm});
        h.run(2);
        s = h.snapshot();
        QVERIFY(!s.needleHold.latched);
        QCOMPARE(static_cast<int>(s.breachLevel), static_cast<int>(planning::BreachLevel::Clear));
        // The least distance, in the overshoot after the hold (1.43 mm): still 1.4 mm from the wall.
        QVERIFY2(s.breachMinDistance <= heldAt && s.breachMinDistance > 0.0013,
                 std::to_string(s.breachMinDistance).c_str());
        QCOMPARE(h.allocations, std::uint64_t{0});
        // The session's words: the warning, the hold with its reason, the refused re-arm, the re-arm.
        bool warning = false, hold = false, refused = false, rearmed = false;
        SessionEvent e;
        while (h.loop.events().pop(e)) {
            const std::string r = e.reason;
            warning |= e.kind == SessionEventKind::Note &&
                       r.find("breach warning: needle 2.99 mm from the critical structure (warning at 3.00 mm)") == 0;
            hold |= e.kind == SessionEventKind::Fault &&
                    r == "needle-hold, needle 1.50 mm from the critical structure, hold at 1.50 mm";
            refused |= r == "re-arm refused in insert: the cause is still present, needle-hold";
            rearmed |= r == "insert -> insert: re-arm";
        }
        QVERIFY(warning);
        QVERIFY(hold);
        QVERIFY(refused);
        QVERIFY(rearmed);
    }

    void stuckEncoderAtRestIsFoundByTheEngageProbe_data()
    {
        QTest::addColumn<int>("chain");
        for (int c = 0; c < 4; ++c)
            QTest::addRow("chain %d", c + 1) << c;
    }
    void stuckEncoderAtRestIsFoundByTheEngageProbe()
    {
        // Issue 14.13: stuck with the master at rest, before the operator engages. The frozen-reading
        // check needs the hand to turn that joint; the engage probe's torque pulse finds it at once.
        QFETCH(int, chain);
        const auto stackOwner = ns::test::valueOf(sim::SimStack::create(config()));
        sim::SimStack& stack = *stackOwner;
        NS_VERIFY_OK(stack.boot());
        HandLoop h(stack);
        h.run(50);
        stack.simRig().master().setEncoderStuck(chain, true);
        h.run(50);
        const double engagedAt = h.info.time;
        h.loop.sendCommand({OperatorAction::Engage});
        double foundAt = -1;
        for (int i = 0; i < 300 && foundAt < 0; ++i) {
            h.run(1);
            SessionEvent e;
            while (h.loop.events().pop(e)) {
                if (e.kind == SessionEventKind::Fault &&
                    std::string(e.reason).find("encoder-stuck") != std::string::npos) {
                    foundAt = e.time;
                    const std::string node = "master-joint-" + std::to_string(chain + 1);
                    QVERIFY2(std::string(e.reason).find(node) != std::string::npos, e.reason);
                    // The whole reason fits the event's 120 bytes: the others' motion is not cut off.
                    QVERIFY2(std::string(e.reason).find("others moved") != std::string::npos &&
                                 std::string(e.reason).find(" deg") != std::string::npos,
                             e.reason);
                }
            }
        }
        QVERIFY2(foundAt >= 0, "the stuck encoder was not found within 300 ms of engaging");
        QCOMPARE(static_cast<int>(h.snapshot().state), static_cast<int>(SafetyState::Fault));
        QVERIFY(hasFault(h.snapshot(), FaultKind::EncoderStuck));
        // Four windows of 30 ms at most: chain N is judged at the end of the N-th.
        const double latency = foundAt - engagedAt;
        QVERIFY2(latency <= 0.030 * (chain + 1) + 0.005, std::to_string(latency).c_str());
        qInfo("chain %d stuck at rest: found %.0f ms after engage", chain + 1, latency * 1e3);
    }

    void healthyEncodersPassTheEngageProbeEvenUnderAFirmGrip_data()
    {
        QTest::addColumn<double>("gripScale");
        QTest::newRow("default hand") << 1.0;
        QTest::newRow("grip 20x stiffer") << 20.0;
    }
    void healthyEncodersPassTheEngageProbeEvenUnderAFirmGrip()
    {
        QFETCH(double, gripScale);
        const auto stackOwner = ns::test::valueOf(sim::SimStack::create(config()));
        sim::SimStack& stack = *stackOwner;
        NS_VERIFY_OK(stack.boot());
        sim::HandModel hand;
        hand.rotStiffness *= gripScale;
        hand.rotDamping *= gripScale;
        stack.simRig().virtualOperator().setHand(hand);
        HandLoop h(stack);
        h.run(50);
        const ControlSnapshot before = h.snapshot();
        h.loop.sendCommand({OperatorAction::Engage});
        double excursion = 0; // rad, the largest joint motion the probe caused (the hand holds still)
        for (int i = 0; i < 300; ++i) {
            h.run(1);
            for (std::size_t m = 0; m < 4; ++m)
                excursion =
                    std::max(excursion, std::abs(h.snapshot().sample.masterJoint[m] - before.sample.masterJoint[m]));
        }
        QCOMPARE(static_cast<int>(h.snapshot().state), static_cast<int>(SafetyState::Align));
        // Felt as a tick at most: well under a degree (measured: see the qInfo).
        QVERIFY2(excursion < deg2rad(0.5), std::to_string(rad2deg(excursion)).c_str());
        qInfo("grip x%g: the probe moved the master joints by %.3f deg at most", gripScale, rad2deg(excursion));
        QCOMPARE(h.snapshot().faultCount, std::uint8_t{0});
        const EncoderProbe& probe = stack.cycle().encoderProbe();
        QCOMPARE(probe.completed(), 1u);
        // Judged, not skipped: every chain's pulse moved the platform (else it would be inconclusive).
        QCOMPARE(probe.inconclusive(), 0u);
    }

    void refusesToEngageWhenMisaligned()
    {
        const auto stackOwner = ns::test::valueOf(sim::SimStack::create(config()));
        sim::SimStack& stack = *stackOwner;
        NS_VERIFY_OK(stack.boot());
        bool sent = false;
        stack.simRig().virtualOperator().setTargetPose(Vec3(deg2rad(15), 0, 0),
                                                       stack.simRig().groundTruth().handlePosition);
        stack.setWorldHook([&](double t) {
            if (!sent && t > 1.0) {
                stack.loop().sendCommand({OperatorAction::Engage});
                sent = true;
            }
            if (t > 1.2) stack.loop().requestStop();
        });
        stack.start();
        stack.loop().join();
        const ControlSnapshot snap = stack.loop().snapshot();
        QCOMPARE(static_cast<int>(snap.state), static_cast<int>(SafetyState::Ready));
        QVERIFY(snap.alignmentError > deg2rad(5));
        SessionEvent e;
        bool refused = false;
        while (stack.loop().events().pop(e))
            if (std::string(e.reason).find("engage refused: master not aligned with the slave") != std::string::npos)
                refused = true;
        QVERIFY(refused);
    }
};

QTEST_GUILESS_MAIN(TestControlLoop)
#include "tst_control_loop.moc"
