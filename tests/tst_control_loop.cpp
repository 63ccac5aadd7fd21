// The integrated loop on the simulated rig: boot over CANopen, engage, insert, a fault, and the
// proof that the loop's own part of every cycle (rig read -> commands -> ControlCycle::step ->
// rig write -> snapshot and rings) allocates nothing on the loop thread. The simulated world
// (nodes and physics, stepped in the before-cycle hook) is the hardware stand-in and is not counted.
#include "hardware/sim/sim_stack.hpp"
#include "support/counting_new.hpp"
#include "support/test_support.hpp"

#include <QtTest>

using namespace ns;

class TestControlLoop : public QObject {
    Q_OBJECT
private:
    static Json config()
    {
        return parseJsonText(test::readFile(test::resourcePath("config/default-rig.json")), "default");
    }

private slots:
    void bootsEngagesInsertsWithoutAllocating()
    {
        sim::SimStack stack(config());
        QVERIFY2(stack.boot(), stack.error().c_str());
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

    void positiveControlCountsAnAllocation()
    {
        sim::SimStack stack(config());
        QVERIFY(stack.boot());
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

    void refusesToEngageWhenMisaligned()
    {
        sim::SimStack stack(config());
        QVERIFY(stack.boot());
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
