// The simulated rig's devices: CSP drive dynamics (rate and acceleration limits, first-order
// lag, position limits, following-error fault), the node's NMT / heartbeat / SDO behaviour, the
// virtual operator's hand against the motors (force reflection is felt), master encoders from
// IK with their fault hooks, the force sensor (seeded noise, bias, overload, fault, counter),
// ground truth, and the fault-injection names.
#include "hardware/sim/operator_script.hpp"
#include "support/rig_harness.hpp"
#include "support/state_compare.hpp"
#include "support/verify_ok.hpp"

#include <QtTest>
#include <atomic>
#include <thread>

using namespace ns;
using namespace ns::canopen;
using ns::can::CanFrame;

namespace {

constexpr std::int64_t kMs = 1'000'000;

/// One node on a bus of its own, driven frame by frame as the console would.
struct NodeBench {
    std::shared_ptr<can::ManualClock> clock = std::make_shared<can::ManualClock>();
    std::shared_ptr<can::VirtualBus> bus = can::VirtualBus::create("bench", {}, clock);
    std::unique_ptr<can::VirtualEndpoint> console = bus->connect("console");
    std::unique_ptr<can::VirtualEndpoint> nodeSide = bus->connect("node");
    std::vector<CanFrame> seen; ///< what the node sent

    void attach(sim::SimNode& n)
    {
        n.attach(nodeSide.get(), false);
        n.powerOn(clock->nowNs());
    }
    /// Delivers the console's frames to the node, runs its timers and dt of physics, collects its answers.
    void step(sim::SimNode& n, double dt = 1e-3)
    {
        CanFrame f;
        while (nodeSide->receive(f))
            n.handleFrame(f, clock->nowNs());
        n.poll(clock->nowNs());
        n.step(dt);
        clock->advance(static_cast<std::int64_t>(dt * 1e9));
        while (console->receive(f))
            seen.push_back(f);
    }
    /// RPDO + SYNC, then one step: a control cycle.
    void cycle(sim::SimNode& n, const CanFrame& rpdo)
    {
        console->send(rpdo);
        console->send(encodeSync());
        step(n);
    }
    std::vector<CanFrame> take(std::uint32_t idFrom, std::uint32_t idTo)
    {
        std::vector<CanFrame> out;
        for (const auto& f : seen)
            if (f.id >= idFrom && f.id <= idTo) out.push_back(f);
        return out;
    }
    void enableCsp(sim::SimCspDrive& d, std::uint8_t id, std::int32_t target)
    {
        d.od().set(od::kModesOfOperation, 0, static_cast<std::uint32_t>(kModeCsp));
        console->send(encodeNmt(NmtCommand::Start, id));
        for (std::uint16_t c : {cw::kShutdown, cw::kSwitchOn, cw::kEnableOperation})
            cycle(d, encodeCspRpdo(id, {c, target}));
    }
};

sim::CspDriveParams legParams()
{
    sim::CspDriveParams p;
    p.countsPerUnit = 1e6;
    p.maxVelocity = 0.040;
    p.maxAcceleration = 0.8;
    p.lagTimeConstant = 0.005;
    p.followingError = 0.002;
    p.positionMin = 0.040;
    p.positionMax = 0.130;
    p.initialPosition = 0.080;
    return p;
}

} // namespace

class TestSimRig : public QObject {
    Q_OBJECT
private slots:
    void cspDriveLimitsRateAndAcceleration()
    {
        NodeBench b;
        sim::SimCspDrive d("leg", 0x11, legParams());
        b.attach(d);
        b.enableCsp(d, 0x11, 80000);
        NS_COMPARE_STATE(d.device().state(), Cia402State::OperationEnabled);
        d.od().set(od::kFollowingErrorWindow, 0, 0xFFFFFFFFu); // off, to see the limits alone
        double vMax = 0, aMax = 0, vPrev = 0, xMax = 0;
        for (int k = 0; k < 1000; ++k) {
            b.cycle(d, encodeCspRpdo(0x11, {cw::kEnableOperation, 100000})); // +20 mm
            vMax = std::max(vMax, d.velocity());
            aMax = std::max(aMax, std::abs(d.velocity() - vPrev) / 1e-3);
            vPrev = d.velocity();
            xMax = std::max(xMax, d.position());
        }
        QVERIFY2(std::abs(vMax - 0.040) < 1e-9, std::to_string(vMax).c_str());
        QVERIFY2(aMax <= 0.8 + 1e-9, std::to_string(aMax).c_str());
        QVERIFY2(xMax <= 0.100 + 1e-7, std::to_string(xMax).c_str()); // no overshoot
        QVERIFY(std::abs(d.position() - 0.100) < 1e-7);
        // Beyond the software limit (0x607D max 130 mm): it stops at the limit.
        for (int k = 0; k < 2000; ++k)
            b.cycle(d, encodeCspRpdo(0x11, {cw::kEnableOperation, 200000}));
        QVERIFY(std::abs(d.position() - 0.130) < 1e-7);
    }

    void cspDriveIsAFirstOrderLagForSmallMoves()
    {
        NodeBench b;
        sim::CspDriveParams p = legParams();
        p.maxAcceleration = 1e4; // take the limits out of the way
        p.maxVelocity = 10;
        sim::SimCspDrive d("leg", 0x11, p);
        b.attach(d);
        b.enableCsp(d, 0x11, 80000);
        // A 0.1 mm step target, interpolated over one cycle P = 1 ms, through a first-order lag
        // tau = 5 ms: x(t) / step = 1 - (tau / P)(e^(P / tau) - 1) e^(-t / tau) for t >= P.
        const double tau = 0.005, period = 0.001;
        auto expected = [&](double t) { return 1 - tau / period * (std::exp(period / tau) - 1) * std::exp(-t / tau); };
        for (int k = 0; k < 5; ++k)
            b.cycle(d, encodeCspRpdo(0x11, {cw::kEnableOperation, 80100}));
        const double f1 = (d.position() - 0.080) / 1e-4;
        QVERIFY2(std::abs(f1 - expected(0.005)) < 0.02, std::to_string(f1).c_str());
        for (int k = 0; k < 20; ++k)
            b.cycle(d, encodeCspRpdo(0x11, {cw::kEnableOperation, 80100}));
        const double f5 = (d.position() - 0.080) / 1e-4;
        QVERIFY2(std::abs(f5 - expected(0.025)) < 0.005, std::to_string(f5).c_str());
        // Tracking a ramp it lags v tau behind the target at the end of each cycle (the
        // interpolation has reached it by then); 0.25 ms integration substeps take v h off that.
        const double v = 0.01;
        for (int k = 1; k <= 100; ++k)
            b.cycle(d, encodeCspRpdo(0x11, {cw::kEnableOperation,
                                            80100 + static_cast<std::int32_t>(v * k * 1e3 * 1e3 * period)}));
        const double lag = (0.0801 + v * 100 * period) - d.position();
        QVERIFY2(std::abs(lag - v * tau) < 3e-6, std::to_string(lag).c_str());
    }

    void followingErrorFaultsWithEmcy()
    {
        NodeBench b;
        sim::SimCspDrive d("leg", 0x12, legParams());
        b.attach(d);
        b.enableCsp(d, 0x12, 80000);
        b.seen.clear();
        b.cycle(d, encodeCspRpdo(0x12, {cw::kEnableOperation, 83000})); // 3 mm jump, window 2 mm
        NS_COMPARE_STATE(d.device().state(), Cia402State::FaultReactionActive);
        for (int k = 0; k < 30; ++k)
            b.cycle(d, encodeCspRpdo(0x12, {cw::kEnableOperation, 83000}));
        NS_COMPARE_STATE(d.device().state(), Cia402State::Fault);
        QCOMPARE(d.velocity(), 0.0);
        const auto emcy = b.take(0x092, 0x092);
        QCOMPARE(emcy.size(), std::size_t{1});
        Emcy e;
        std::uint8_t id = 0;
        QVERIFY(decodeEmcy(emcy[0], id, e));
        QCOMPARE(e.errorCode, 0x8611);
        QCOMPARE(e.errorRegister, 0x21);
        QCOMPARE(d.od().get(0x603F), 0x8611u);
        const auto tpdo = b.take(0x192, 0x192);
        DriveFeedback fb;
        QVERIFY(decodeDriveTpdo(tpdo.back(), fb));
        NS_COMPARE_STATE(decodeStatusword(fb.statusword), Cia402State::Fault);
        QVERIFY(fb.statusword & 0x2000);
        // Fault reset (rising edge of bit 7): switch-on disabled and an "error reset" EMCY.
        b.cycle(d, encodeCspRpdo(0x12, {cw::kFaultResetBit, fb.positionActual}));
        NS_COMPARE_STATE(d.device().state(), Cia402State::SwitchOnDisabled);
        const auto reset = b.take(0x092, 0x092);
        QCOMPARE(reset.size(), std::size_t{2});
        QVERIFY(decodeEmcy(reset[1], id, e));
        QCOMPARE(e.errorCode, 0x0000);
    }

    void drivesRefuseToEnableWithoutTheirModeAndModeChangesWhileEnabled()
    {
        NodeBench b;
        sim::SimCspDrive d("leg", 0x13, legParams());
        b.attach(d);
        b.console->send(encodeNmt(NmtCommand::Start, 0x13));
        for (int k = 0; k < 5; ++k)
            for (std::uint16_t c : {cw::kShutdown, cw::kSwitchOn, cw::kEnableOperation})
                b.cycle(d, encodeCspRpdo(0x13, {c, 80000}));
        NS_COMPARE_STATE(d.device().state(), Cia402State::SwitchedOn); // 0x6060 never set
        d.od().set(od::kModesOfOperation, 0, static_cast<std::uint32_t>(kModeCsp));
        b.cycle(d, encodeCspRpdo(0x13, {cw::kEnableOperation, 80000}));
        NS_COMPARE_STATE(d.device().state(), Cia402State::OperationEnabled);
        b.seen.clear();
        b.console->send(encodeSdoRequest(0x13, Sdo{SdoKind::InitiateDownload, od::kModesOfOperation, 0, 8, 1}));
        b.step(d);
        Sdo a;
        QVERIFY(decodeSdo(b.take(0x593, 0x593).at(0), a));
        QCOMPARE(a.kind, SdoKind::Abort);
        QCOMPARE(a.data, 0x08000022u); // not in the present device state
    }

    void quickStopOptionDecidesWhetherEnableResumes()
    {
        // Factory default 6: stays in Quick-stop-active, where 0x0F resumes (transition 16).
        // That is why the console's boot writes 2: the stop ends in Switch-on-disabled.
        for (std::uint32_t option : {6u, 2u}) {
            NodeBench b;
            sim::SimCspDrive d("leg", 0x14, legParams());
            b.attach(d);
            b.enableCsp(d, 0x14, 80000);
            d.od().set(od::kQuickStopOption, 0, option);
            b.cycle(d, encodeCspRpdo(0x14, {cw::kQuickStop, 80000}));
            b.cycle(d, encodeCspRpdo(0x14, {cw::kQuickStop, 80000}));
            b.cycle(d, encodeCspRpdo(0x14, {cw::kEnableOperation, 80000}));
            NS_COMPARE_STATE(d.device().state(),
                             option == 6 ? Cia402State::OperationEnabled : Cia402State::SwitchOnDisabled);
        }
    }

    void nodeNmtHeartbeatAndSdoServer()
    {
        NodeBench b;
        sim::SimCspDrive d("leg", 0x11, legParams());
        b.attach(d);
        QVERIFY(b.seen.empty());
        b.step(d);
        QCOMPARE(b.take(0x711, 0x711).size(), std::size_t{1}); // boot-up at power-on
        QCOMPARE(b.take(0x711, 0x711)[0].data[0], 0x00);
        // No heartbeat until 0x1017 is set (its default is 0).
        for (int k = 0; k < 50; ++k)
            b.step(d);
        QCOMPARE(b.take(0x711, 0x711).size(), std::size_t{1});
        b.console->send(encodeSdoRequest(0x11, Sdo{SdoKind::InitiateDownload, od::kProducerHeartbeat, 0, 20, 2}));
        b.seen.clear();
        for (int k = 0; k < 100; ++k)
            b.step(d);
        auto hb = b.take(0x711, 0x711);
        QCOMPARE(hb.size(), std::size_t{5}); // every 20 ms over 100 ms
        QCOMPARE(hb[0].data[0], 0x7F);       // pre-operational
        QCOMPARE(hb[1].timestampNs - hb[0].timestampNs, 20 * kMs);
        // Stopped: heartbeat says 0x04, no SDO answers, no PDOs on SYNC.
        b.console->send(encodeNmt(NmtCommand::Stop, 0x11));
        b.console->send(encodeSdoRequest(0x11, Sdo{SdoKind::InitiateUpload, 0x1000, 0, 0, 4}));
        b.console->send(encodeSync());
        b.seen.clear();
        for (int k = 0; k < 40; ++k)
            b.step(d);
        QCOMPARE(b.take(0x591, 0x591).size(), std::size_t{0});
        QCOMPARE(b.take(0x191, 0x191).size(), std::size_t{0});
        QCOMPARE(b.take(0x711, 0x711).back().data[0], 0x04);
        // Operational: a TPDO on every SYNC; a SYNC for another COB-ID or with data is ignored.
        b.console->send(encodeNmt(NmtCommand::Start, 0));
        b.seen.clear();
        b.console->send(encodeSync());
        b.console->send(CanFrame::make(0x080, {0x01}));
        b.step(d);
        QCOMPARE(b.take(0x191, 0x191).size(), std::size_t{1});
        // Reset communication: boot-up again, 0x1017 back to 0; application objects kept.
        d.od().set(od::kModesOfOperation, 0, 8);
        b.console->send(encodeNmt(NmtCommand::ResetCommunication, 0));
        b.seen.clear();
        for (int k = 0; k < 60; ++k)
            b.step(d);
        QCOMPARE(b.take(0x711, 0x711).size(), std::size_t{1});
        QCOMPARE(d.od().get(od::kProducerHeartbeat), 0u);
        QCOMPARE(d.od().getSigned(od::kModesOfOperation), 8);
        // Reset node: the application objects too.
        b.console->send(encodeNmt(NmtCommand::ResetNode, 0x11));
        b.step(d);
        QCOMPARE(d.od().getSigned(od::kModesOfOperation), 0);
        NS_COMPARE_STATE(d.nmtState(), NmtWireState::PreOperational);
        // A command for another node is not ours.
        b.console->send(encodeNmt(NmtCommand::Start, 0x12));
        b.step(d);
        NS_COMPARE_STATE(d.nmtState(), NmtWireState::PreOperational);
        // An SDO request the server does not understand (ccs 4 is an abort, ccs 5 block upload).
        b.seen.clear();
        b.console->send(CanFrame::make(0x611, {0xA0, 0x00, 0x10, 0x00, 0, 0, 0, 0}));
        b.step(d);
        Sdo a;
        QVERIFY(decodeSdo(b.take(0x591, 0x591).at(0), a));
        QCOMPARE(a.data, 0x05040001u);
    }

    void virtualOperatorPullsAndTheMotorsPushBack()
    {
        const Json config = ns::test::defaultRigConfig();
        const MasterGeometry g = MasterGeometry::fromJson(JsonReader(config, "").object("master"));
        sim::SimMasterParams p;
        sim::SimMaster m(g, p);
        const Vec3 target(deg2rad(12), deg2rad(-8), deg2rad(20));
        m.op().setTargetPose(target, 0.060);
        for (int k = 0; k < 3000; ++k)
            m.step(1e-3);
        QVERIFY2((m.mu() - target).norm() < 1e-6, std::to_string((m.mu() - target).norm()).c_str());
        QVERIFY(std::abs(m.handle() - 0.060) < 1e-7);
        // Force reflection on the handle: -3 N against a 300 N/m hand holds it 10 mm short.
        m.setHandleForce(-3.0);
        for (int k = 0; k < 3000; ++k)
            m.step(1e-3);
        QVERIFY2(std::abs(m.handle() - 0.050) < 1e-6, std::to_string(m.handle()).c_str());
        // A joint torque pushes the platform off the operator's target until the hand balances
        // it: K dmu = E^T J^T tau.
        m.setHandleForce(0);
        m.setMotorTorque(0, 0.05);
        for (int k = 0; k < 4000; ++k)
            m.step(1e-3);
        Mat43 j;
        QVERIFY(masterJacobian(g, m.mu(), m.jointAngles(), j));
        Vec4 tau(0.05, 0, 0, 0);
        const Vec3 expected =
            eulerXyzRateMatrix(m.mu()).transpose() * (j.transpose() * tau) / sim::HandModel{}.rotStiffness;
        const Vec3 offset = m.mu() - target;
        QVERIFY2((offset - expected).norm() < 1e-3 * expected.norm() + 1e-7,
                 (std::to_string(offset.norm()) + " vs " + std::to_string(expected.norm())).c_str());
        QVERIFY(offset.norm() > deg2rad(0.1));
        // Hand off: nothing holds the device any more, the torque keeps turning it.
        m.op().release();
        const Vec3 before = m.mu();
        for (int k = 0; k < 200; ++k)
            m.step(1e-3);
        QVERIFY((m.mu() - before).norm() > deg2rad(1));
    }

    void virtualOperatorIsReadWholeWithoutWaitingForItsWriter()
    {
        // The GUI thread writes the operator while the loop's cycle reads it: the reader only tries
        // (no lock the GUI holds; tryRead never waits) and gets either a whole state or nothing.
        sim::VirtualOperator op;
        sim::HandModel zero;
        zero.stiffness = zero.damping = zero.rotStiffness = zero.rotDamping = 0;
        op.setHand(zero); // a whole state before the writer starts (the pose is all zero)
        std::atomic<bool> stop{false};
        std::thread writer([&] {
            for (int k = 1; !stop.load(std::memory_order_relaxed); ++k) {
                const double a = 1e-3 * (k % 997);
                op.setTargetPose(Vec3(a, 2 * a, 3 * a), 4 * a);
                sim::HandModel h;
                h.stiffness = h.damping = h.rotStiffness = h.rotDamping = a;
                h.holding = k % 2 == 0;
                op.setHand(h);
            }
        });
        int whole = 0, torn = 0, overlapped = 0, changes = 0;
        double last = 0;
        sim::VirtualOperator::State s;
        QElapsedTimer clock;
        clock.start();
        while ((whole < 20000 || changes < 100) && clock.elapsed() < 20000) { // reads that span writes
            if (!op.tryRead(s)) {
                ++overlapped;
                continue;
            }
            const double a = s.mu[0];
            changes += a != last ? 1 : 0;
            last = a;
            const sim::HandModel& h = s.hand;
            const bool poseWhole = s.mu[1] == 2 * a && s.mu[2] == 3 * a && s.handle == 4 * a;
            const bool handWhole =
                h.damping == h.stiffness && h.rotStiffness == h.stiffness && h.rotDamping == h.stiffness;
            torn += poseWhole && handWhole ? 0 : 1;
            ++whole;
        }
        stop = true;
        writer.join();
        QCOMPARE(torn, 0);
        QVERIFY2(changes >= 100, std::to_string(changes).c_str()); // the reads did overlap the writes
        qInfo("%d whole reads (%d new states), %d overlapped a write (kept the previous state)", whole, changes,
              overlapped);
        // The simulated master steps on what it last read; release() reaches it at the next step.
        sim::SimMaster m(MasterGeometry::fromJson(JsonReader(ns::test::defaultRigConfig(), "").object("master")),
                         sim::SimMasterParams{});
        m.op().setTargetPose(Vec3(0.1, 0, 0), 0.05);
        m.op().release();
        QVERIFY(!m.op().read().hand.holding);
        for (int k = 0; k < 200; ++k)
            m.step(1e-3);
        QVERIFY2(m.mu().norm() < 1e-9, "a released hand pulls nothing"); // no spring: the device stays
        m.op().grasp();
        for (int k = 0; k < 200; ++k)
            m.step(1e-3);
        QVERIFY(m.mu()[0] > 0.01);
    }

    void masterEncodersReadIkOfThePoseAndFaultHooks()
    {
        const Json config = ns::test::defaultRigConfig();
        MasterGeometry g = MasterGeometry::fromJson(JsonReader(config, "").object("master"));
        g.chains[1].encoderOffset = deg2rad(30); // the encoder frame differs from the joint's
        g.chains[1].encoderDirection = -1;
        sim::SimMasterParams p;
        sim::SimMaster m(g, p);
        const Vec3 mu(deg2rad(-10), deg2rad(15), deg2rad(5));
        m.setPose(mu, 0.02);
        const MasterInverseResult ik = solveMasterInverse(g, mu);
        NS_COMPARE_STATE(ik.status, MasterIkStatus::Ok);
        for (int c = 0; c < 4; ++c) {
            const double enc = wrapAngle(g.encoderFromJoint(c, ik.phi[c]));
            QCOMPARE(m.encoderCounts(c), static_cast<std::int32_t>(std::lround(enc * p.countsPerRad[0])));
            // And back through the geometry: the joint angle to one count.
            const double back = g.jointFromEncoder(c, m.encoderCounts(c) / p.countsPerRad[0]);
            QVERIFY(std::abs(wrapAngle(back - ik.phi[c])) < 1.0 / p.countsPerRad[0]);
        }
        QCOMPARE(m.encoderCounts(sim::SimMaster::kHandleChannel), 4000); // 20 mm at 200 counts/mm
        // Stuck: frozen while the device moves. Jump: an offset of exactly that angle.
        m.setEncoderStuck(2, true);
        m.setEncoderJump(3, deg2rad(5));
        const std::int32_t stuck = m.encoderCounts(2);
        const std::int32_t before3 = m.encoderCounts(3);
        QCOMPARE(before3 - static_cast<std::int32_t>(
                               std::lround(wrapAngle(g.encoderFromJoint(3, ik.phi[3])) * p.countsPerRad[3])),
                 static_cast<std::int32_t>(std::lround(deg2rad(5) * p.countsPerRad[3])));
        m.setPose(Vec3(deg2rad(5), 0, 0), 0.02);
        QCOMPARE(m.encoderCounts(2), stuck);
        QVERIFY(m.encoderCounts(1) != 0);
        m.clearEncoderFaults();
        QVERIFY(m.encoderCounts(2) != stuck);
    }

    void forceSensorNoiseBiasOverloadFaultAndCounter()
    {
        NodeBench b;
        sim::ForceSensorParams p;
        p.range = 20;
        p.noiseRms = 0.005;
        p.bias = 0.02;
        p.seed = 42;
        sim::SimForceSensor s("force-sensor", 0x16, p);
        b.attach(s);
        b.console->send(encodeNmt(NmtCommand::Start, 0x16));
        s.setTrueForce(1.0);
        std::vector<double> values;
        std::vector<std::uint8_t> counters;
        for (int k = 0; k < 2000; ++k) {
            b.console->send(encodeSync());
            b.step(s);
        }
        for (const auto& f : b.take(0x196, 0x196)) {
            ForceSample fs;
            QVERIFY(decodeForceTpdo(f, fs));
            values.push_back(fs.forceMilliNewton * 1e-3);
            counters.push_back(forceCounter(fs.status));
            QCOMPARE(fs.status & 0x00FF, 0);
        }
        QCOMPARE(values.size(), std::size_t{2000});
        double mean = 0, var = 0;
        for (double v : values)
            mean += v / values.size();
        for (double v : values)
            var += (v - mean) * (v - mean) / (values.size() - 1);
        QVERIFY2(std::abs(mean - 1.02) < 0.001, std::to_string(mean).c_str());
        QVERIFY2(std::abs(std::sqrt(var) - 0.005) < 0.0006, std::to_string(std::sqrt(var)).c_str());
        for (std::size_t k = 1; k < counters.size(); ++k)
            QCOMPARE(counters[k], static_cast<std::uint8_t>(counters[k - 1] + 1)); // rolls over at 256
        // Overload: saturated at the range, flagged, one EMCY in, one out.
        b.seen.clear();
        s.setTrueForce(25.0);
        for (int k = 0; k < 5; ++k) {
            b.console->send(encodeSync());
            b.step(s);
        }
        s.setTrueForce(1.0);
        b.console->send(encodeSync());
        b.step(s);
        auto tp = b.take(0x196, 0x196);
        ForceSample fs;
        QVERIFY(decodeForceTpdo(tp[0], fs));
        QCOMPARE(fs.forceMilliNewton, 20000);
        QVERIFY(fs.status & kForceOverloadBit);
        QVERIFY(decodeForceTpdo(tp.back(), fs));
        QVERIFY(!(fs.status & kForceOverloadBit));
        auto em = b.take(0x096, 0x096);
        QCOMPARE(em.size(), std::size_t{2});
        QCOMPARE(em[0].data[0] | (em[0].data[1] << 8), 0xFF01);
        QCOMPARE(em[1].data[0] | (em[1].data[1] << 8), 0x0000);
        // Sensor fault: an invalid value with the fault bit; frozen counter: stale data.
        b.seen.clear();
        s.setSensorFault(true);
        s.setCounterFrozen(true);
        for (int k = 0; k < 3; ++k) {
            b.console->send(encodeSync());
            b.step(s);
        }
        tp = b.take(0x196, 0x196);
        QVERIFY(decodeForceTpdo(tp[2], fs));
        QCOMPARE(fs.forceMilliNewton, sim::SimForceSensor::kInvalidValue);
        QVERIFY(fs.status & kForceFaultBit);
        ForceSample first;
        QVERIFY(decodeForceTpdo(tp[0], first));
        QCOMPARE(forceCounter(first.status), forceCounter(fs.status));
        QCOMPARE(b.take(0x096, 0x096).size(), std::size_t{1}); // 0xFF02
        // Deterministic: the same seed gives the same readings.
        NodeBench b2;
        sim::SimForceSensor s2("force-sensor", 0x16, p);
        b2.attach(s2);
        b2.console->send(encodeNmt(NmtCommand::Start, 0x16));
        s2.setTrueForce(1.0);
        b2.console->send(encodeSync());
        b2.step(s2);
        QVERIFY(decodeForceTpdo(b2.take(0x196, 0x196).at(0), fs));
        QCOMPARE(fs.forceMilliNewton * 1e-3, values[0]);
    }

    void groundTruthAtHomeAndAfterMovingTheLegs()
    {
        auto clock = std::make_shared<can::ManualClock>();
        sim::SimRigOptions o;
        o.clock = clock;
        const auto rigOwner = ns::test::valueOf(sim::SimRig::create(ns::test::defaultRigConfig(), o));
        sim::SimRig& rig = *rigOwner;
        auto truth = rig.groundTruth();
        NS_COMPARE_STATE(truth.slaveFkStatus, SlaveStatus::Ok);
        QVERIFY(truth.slavePose.mu.norm() < 1e-9);
        QVERIFY(std::abs(truth.slavePose.d - 0.080) < 1e-9);
        QCOMPARE(truth.needleDepth, 0.0);
        QVERIFY(truth.tip.norm() < 1e-12);
        QCOMPARE(truth.needleForce, 0.0);
        // Move the legs to another pose by hand: the truth follows through FK.
        SlavePose pose;
        pose.mu = Vec3(deg2rad(-7), deg2rad(9), deg2rad(-12));
        pose.d = 0.078;
        const auto ik = solveSlaveInverse(rig.slaveGeometry(), pose);
        for (int i = 0; i < 4; ++i)
            rig.cspDrive(static_cast<RigNode>(static_cast<int>(RigNode::SlaveLeg1) + i)).setPosition(ik.legs[i]);
        rig.cspDrive(RigNode::NeedleDrive).setPosition(0.03);
        rig.step(1e-3);
        truth = rig.groundTruth();
        QVERIFY((truth.slavePose.mu - pose.mu).norm() < 1e-9);
        QVERIFY((truth.tip - needleTip(pose, 0.03)).norm() < 1e-9);
        QVERIFY(truth.tip.z() < -0.029); // into the body
        QVERIFY(truth.tissue.region != sim::TissueRegion::Outside);
    }

    // Every kind parsed once into its value (kind, target, parameters), and the error's parts.
    void faultSpecsParseIntoValues()
    {
        auto clock = std::make_shared<can::ManualClock>();
        sim::SimRigOptions o;
        o.clock = clock;
        const auto rigOwner = ns::test::valueOf(sim::SimRig::create(ns::test::defaultRigConfig(), o));
        const sim::SimRig& rig = *rigOwner;
        using T = sim::SimFaultType;
        struct Want {
            const char* spec;
            T type;
            int target;
            double value;
            std::int32_t index;
        };
        const int leg3 = static_cast<int>(RigNode::SlaveLeg3), handle = static_cast<int>(RigNode::MasterHandle);
        for (const Want w :
             {Want{"heartbeat-loss:slave-leg-3", T::HeartbeatLoss, leg3, 0, -1},
              Want{"heartbeat-loss:0x13", T::HeartbeatLoss, leg3, 0, -1},
              Want{"heartbeat-loss:19", T::HeartbeatLoss, leg3, 0, -1},
              Want{"drive-fault:master-handle", T::DriveFault, handle, 0, -1},
              Want{"sdo-silent:0x05", T::SdoSilent, handle, 0, -1},
              Want{"sdo-ignore:0x01:0x1017", T::SdoIgnore, 0, 0, 0x1017},
              Want{"sdo-ignore:slave-leg-3:4119", T::SdoIgnore, leg3, 0, 4119},
              Want{"power-off:needle-drive", T::PowerOff, static_cast<int>(RigNode::NeedleDrive), 0, -1},
              Want{"pdo-silent:force-sensor", T::PdoSilent, static_cast<int>(RigNode::ForceSensor), 0, -1},
              Want{"bus-off:slave", T::BusOff, 1, 0, -1},
              Want{"bus-recover:master", T::BusRecover, 0, 0, -1},
              Want{"frame-loss:12.5", T::FrameLoss, -1, 12.5, -1},
              Want{"frame-loss:100", T::FrameLoss, -1, 100, -1},
              Want{"frame-delay:0", T::FrameDelay, -1, 0, -1},
              Want{"frame-delay:1000", T::FrameDelay, -1, 1000, -1},
              Want{"encoder-stuck:1", T::EncoderStuck, 0, 0, -1},
              Want{"encoder-stuck:4", T::EncoderStuck, 3, 0, -1},
              Want{"encoder-jump:2:-360", T::EncoderJump, 1, -360, -1},
              Want{"encoder-jump:3:5.5", T::EncoderJump, 2, 5.5, -1},
              Want{"force-overload", T::ForceOverload, -1, 0, -1},
              Want{"force-nan", T::ForceNan, -1, 0, -1},
              Want{"force-stale", T::ForceStale, -1, 0, -1},
              Want{"force-silent", T::ForceSilent, -1, 0, -1}}) {
            const Result<sim::SimFault> f = rig.parseFault(w.spec);
            QVERIFY2(f.ok(), (std::string(w.spec) + ": " + (f.ok() ? "" : f.error().message())).c_str());
            QVERIFY2(f->type == w.type, w.spec);
            QCOMPARE(f->target, w.target);
            QCOMPARE(f->value, w.value);
            QCOMPARE(f->index, w.index);
            QCOMPARE(f->text, std::string(w.spec));
        }
        // The error names the spec (what) and the token and why (why); its message says both.
        const Result<sim::SimFault> bad = rig.parseFault("frame-delay:1000.5");
        QVERIFY(!bad.ok());
        QCOMPARE(bad.error().what, std::string("fault 'frame-delay:1000.5'"));
        QVERIFY2(bad.error().why.rfind("delay (ms) '1000.5' ", 0) == 0, bad.error().why.c_str());
        QCOMPARE(bad.error().message(), "fault 'frame-delay:1000.5': " + bad.error().why);
        for (const char* hostile :
             {"", ":", "frame-loss:", "frame-loss:1:2", "frame-loss: 5", "frame-loss:5 ", "frame-loss:0x10",
              "frame-loss:-0.1", "frame-loss:nan", "encoder-stuck:0", "encoder-jump:1:360.1", "sdo-ignore:0x01:0x10000",
              "heartbeat-loss:0x80", "heartbeat-loss:010", "bus-off:", "FORCE-NAN"}) {
            const Result<sim::SimFault> r = rig.parseFault(hostile);
            QVERIFY2(!r.ok(), hostile);
            QVERIFY2(!r.error().message().empty(), hostile);
        }
    }

    void faultNamesAreCheckedAndExplained()
    {
        auto clock = std::make_shared<can::ManualClock>();
        sim::SimRigOptions o;
        o.clock = clock;
        const auto rigOwner = ns::test::valueOf(sim::SimRig::create(ns::test::defaultRigConfig(), o));
        sim::SimRig& rig = *rigOwner;
        for (const char* good : {"heartbeat-loss:slave-leg-3", "heartbeat-loss:0x13", "drive-fault:master-handle",
                                 "bus-off:slave", "bus-recover:slave", "frame-loss:10", "frame-delay:2.5",
                                 "encoder-stuck:4", "encoder-jump:1:-5", "force-overload", "force-nan", "force-stale",
                                 "force-silent", "sdo-ignore:0x01:0x1017", "power-off:needle-drive", "pdo-silent:0x05"})
            QVERIFY2(rig.inject(good).ok(), good);
        QVERIFY(rig.node(RigNode::SlaveLeg3).faults().heartbeatSilent);
        QCOMPARE(rig.node(RigNode::MasterJoint1).faults().sdoIgnoreIndex, 0x1017);
        struct Bad {
            const char* spec;
            const char* why;
        };
        for (Bad bad : {Bad{"heartbeat-loss:slave-leg-9", "node 'slave-leg-9' is not a node of the configuration"},
                        Bad{"drive-fault:force-sensor", "'force-sensor' is not a drive"},
                        Bad{"bus-off:can7", "bus 'can7' is not a bus"}, Bad{"frame-loss:150", "out of range [0, 100]"},
                        Bad{"encoder-stuck:5", "chain '5' is out of range [1, 4]"},
                        Bad{"encoder-jump:2:abc", "'abc' is not a number"}, Bad{"encoder-jump:2", "takes CHAIN:DEG"},
                        Bad{"force-nan:1", "takes no argument"}, Bad{"explode", "unknown fault 'explode'"}}) {
            const Status injected = rig.inject(bad.spec);
            QVERIFY(!injected.ok());
            const std::string e = injected.error().message();
            QVERIFY2(e.find(bad.why) != std::string::npos, (std::string(bad.spec) + " -> " + e).c_str());
        }
        rig.clearFaults();
        QVERIFY(!rig.node(RigNode::SlaveLeg3).faults().heartbeatSilent);
        QVERIFY(!rig.virtualBus(1)->busOff());
        // Bus faults need the virtual bus: on external transports they are refused.
        auto bus = can::VirtualBus::create("x", {}, clock);
        auto m = bus->connect("m"), s = bus->connect("s");
        const auto externalOwner =
            ns::test::valueOf(sim::SimRig::create(ns::test::defaultRigConfig(), {m.get(), s.get()}, o));
        sim::SimRig& external = *externalOwner;
        const Status offline = external.inject("bus-off:master");
        QVERIFY(!offline.ok());
        QVERIFY2(offline.error().message().find("need the in-process virtual bus") != std::string::npos,
                 offline.error().message().c_str());
        QVERIFY(external.virtualBus(0) == nullptr);
    }

    void createReturnsTheConfigurationsErrorWithoutThrowing()
    {
        auto clock = std::make_shared<can::ManualClock>();
        sim::SimRigOptions o;
        o.clock = clock;
        // Three transports for the configuration's two buses: named by the field, nothing thrown.
        auto bus = can::VirtualBus::create("x", {}, clock);
        auto a = bus->connect("a"), b = bus->connect("b"), c = bus->connect("c");
        Result<std::unique_ptr<sim::SimRig>> wrongCount = Error{"not", "run"};
        try {
            wrongCount = sim::SimRig::create(ns::test::defaultRigConfig(), {a.get(), b.get(), c.get()}, o);
        } catch (...) {
            QFAIL("SimRig::create threw");
        }
        QVERIFY(!wrongCount.ok());
        QCOMPARE(wrongCount.error().what, std::string("can.buses"));
        QCOMPARE(wrongCount.error().why, std::string("the simulated rig got 3 transports for 2 buses"));
        // The right number of transports builds the rig.
        NS_VERIFY_OK(sim::SimRig::create(ns::test::defaultRigConfig(), {a.get(), b.get()}, o));

        // Legs too short for the home pose (d = plate_distance_nominal_mm, no tilt): the slave section's
        // reader refuses it before the rig's own home check ("slave", defensive) is reached.
        Json shortLegs = ns::test::defaultRigConfig();
        shortLegs["slave"]["leg_max_mm"] = 81;
        for (bool external : {false, true}) {
            Result<std::unique_ptr<sim::SimRig>> home = Error{"not", "run"};
            try {
                home = external ? sim::SimRig::create(shortLegs, {a.get(), b.get()}, o)
                                : sim::SimRig::create(shortLegs, o);
            } catch (...) {
                QFAIL("SimRig::create threw");
            }
            QVERIFY(!home.ok());
            QVERIFY2(home.error().what == "slave.leg_max_mm", home.error().message().c_str());
            QVERIFY2(home.error().why.find("at the nominal home pose") != std::string::npos &&
                         home.error().why.find("home is unreachable") != std::string::npos,
                     home.error().message().c_str());
        }

        // A section reader's ConfigError (an unknown node kind) ends as the Error, field and reason.
        Json badNode = ns::test::defaultRigConfig();
        badNode["can"]["nodes"][3]["kind"] = "stepper";
        Result<std::unique_ptr<sim::SimRig>> node = Error{"not", "run"};
        try {
            node = sim::SimRig::create(badNode, o);
        } catch (...) {
            QFAIL("SimRig::create threw");
        }
        QVERIFY(!node.ok());
        QVERIFY2(node.error().what.rfind("can.nodes[3]", 0) == 0, node.error().message().c_str());
        QVERIFY2(!node.error().why.empty(), node.error().message().c_str());
    }

    void operatorScriptsInterpolate()
    {
        const auto parsed = sim::OperatorScript::parse(
            "# t mu1 mu2 mu3 handle\n0 0 0 0 0\n1, 10, -10, 20, 50\n\n2 10 -10 20 50\n", "script.txt");
        QVERIFY2(parsed.ok(), parsed.ok() ? "" : parsed.error().message().c_str());
        const sim::OperatorScript& s = *parsed;
        QCOMPARE(s.size(), std::size_t{3});
        const auto p = s.sample(0.5);
        QVERIFY(std::abs(p.mu[0] - deg2rad(5)) < 1e-12);
        QVERIFY(std::abs(p.handle - 0.025) < 1e-12);
        QCOMPARE(s.sample(5).handle, 0.050);
        QCOMPARE(s.sample(-1).handle, 0.0);
        for (const char* bad : {"0 0 0 0\n", "0 0 0 0 0\n0 1 1 1 1\n", "0 0 x 0 0\n"}) {
            const auto r = sim::OperatorScript::parse(bad, "s.txt");
            QVERIFY2(!r.ok(), bad);
            QVERIFY2(r.error().message().find("s.txt:") == 0, r.error().message().c_str());
        }
    }

    void operatorMovesTheMasterAndTheConsoleReadsIt()
    {
        ns::test::RigHarness h;
        QCOMPARE(h.bootAndActivate(), std::string());
        const Vec3 target(deg2rad(8), deg2rad(4), deg2rad(-10));
        h.sim->virtualOperator().setTargetPose(target, 0.040);
        h.run(2500, [&](const RigState&) { return h.hold(); });
        const MasterInverseResult ik = solveMasterInverse(h.sim->masterGeometry(), target);
        for (int c = 0; c < 4; ++c)
            QVERIFY2(std::abs(wrapAngle(h.state.masterJoint[static_cast<std::size_t>(c)] - ik.phi[c])) < 1e-4,
                     std::to_string(h.state.masterJoint[static_cast<std::size_t>(c)] - ik.phi[c]).c_str());
        QVERIFY(std::abs(h.state.handlePosition - 0.040) < 1e-5);
        // Force reflection through CAN: -2 N on the handle, the operator's hand gives 6.7 mm.
        RigCommand c = h.hold();
        c.handleForce = -2.0;
        h.run(2500, [&](const RigState&) { return c; });
        QVERIFY2(std::abs(h.state.handlePosition - (0.040 - 2.0 / 300.0)) < 2e-5,
                 std::to_string(h.state.handlePosition).c_str());
        QVERIFY(std::abs(h.sim->cstDrive(RigNode::MasterHandle).appliedTorque() - (-2.0 * 0.010)) < 1e-4);
        // Encoder faults reach the console as they would from a real encoder.
        QVERIFY(h.inject("encoder-jump:3:5"));
        h.run(3, [&](const RigState&) { return c; });
        QVERIFY(std::abs(wrapAngle(h.state.masterJoint[2] - ik.phi[2]) - deg2rad(5)) < 1e-4);
    }
};

QTEST_GUILESS_MAIN(TestSimRig)
#include "tst_sim_rig.moc"
