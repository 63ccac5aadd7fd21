// The boot sequence of the console against the simulated rig: all eleven nodes booted,
// configured by SDO (and verified in their object dictionaries), started and enabled; a node
// that does not answer is named with the object and the timeout; retries are bounded; aborts
// and wrong device types are explained; a node that misses one attempt is taken by the next.
#include "support/rig_harness.hpp"
#include "support/state_compare.hpp"

#include <QtTest>

using namespace ns;
using namespace ns::canopen;
using ns::test::RigHarness;

namespace {
Json configWith(const std::function<void(Json&)>& edit)
{
    Json j = ns::test::defaultRigConfig();
    edit(j);
    return j;
}
bool contains(const std::string& s, const std::string& part)
{
    return s.find(part) != std::string::npos;
}
} // namespace

class TestCanopenBoot : public QObject {
    Q_OBJECT
private slots:
    void allElevenNodesReachOperationalAndEnabled()
    {
        RigHarness h;
        const std::int64_t t0 = h.clock->nowNs();
        NS_COMPARE_STATE(h.rig->configure(), RigResult::Ok);
        const double bootTime = static_cast<double>(h.clock->nowNs() - t0) * 1e-9;
        QVERIFY2(bootTime < 0.2, std::to_string(bootTime).c_str()); // a few heartbeat periods, not the timeout
        QCOMPARE(h.rig->statistics().bootAttempts, 1u);
        for (std::size_t i = 0; i < kRigNodeCount; ++i) {
            const auto role = static_cast<RigNode>(i);
            const auto& n = h.sim->node(role);
            QCOMPARE(n.nmtState(), NmtWireState::Operational);
            NS_COMPARE_STATE(h.rig->manager().node(i).nmt, NmtState::Operational);
            // The configuration really is in the node's dictionary.
            QCOMPARE(n.od().get(od::kProducerHeartbeat), 20u);
            QCOMPARE(n.od().get(od::kCommCyclePeriod), 1000u);
            const auto& layout = h.sim->layout().node(role);
            if (layout.isDrive()) {
                QCOMPARE(n.od().getSigned(od::kModesOfOperation), layout.isCsp() ? 8 : 10);
                QCOMPARE(n.od().get(od::kConsumerHeartbeat, 1), 0x007F001Eu); // console 0x7F, 3 x 10 ms
                QCOMPARE(n.od().get(od::kAbortConnection), 3u);
                QCOMPARE(n.od().get(od::kQuickStopOption), 2u); // the sim's factory default is 6
            }
            if (layout.isCsp()) {
                QCOMPARE(n.od().getSigned(od::kSoftwarePositionLimit, 1),
                         static_cast<std::int32_t>(std::lround(layout.positionMin * layout.countsPerUnit)));
                QCOMPARE(n.od().getSigned(od::kSoftwarePositionLimit, 2),
                         static_cast<std::int32_t>(std::lround(layout.positionMax * layout.countsPerUnit)));
                QCOMPARE(n.od().get(od::kFollowingErrorWindow), 2000u); // 2 mm at 1000 counts/mm
            }
        }
        QCOMPARE(h.sim->layout().node(RigNode::SlaveLeg1).positionMin, 0.040);
        NS_COMPARE_STATE(h.rig->activate(), RigResult::Ok);
        h.rig->read(h.state);
        for (std::size_t i = 0; i < kRigNodeCount; ++i) {
            const auto role = static_cast<RigNode>(i);
            QCOMPARE(toString(h.state.nodes[i].nmt), "operational");
            QCOMPARE(toString(h.state.nodes[i].drive), "operation-enabled");
            QVERIFY(h.state.nodes[i].heartbeatOk);
            if (h.sim->layout().node(role).isDrive()) {
                const auto* d = dynamic_cast<const sim::SimDrive*>(&h.sim->node(role));
                QVERIFY(d);
                NS_COMPARE_STATE(d->device().state(), Cia402State::OperationEnabled);
            }
        }
        QCOMPARE(h.rig->statistics().malformedTotal, 0u);
        QCOMPARE(h.rig->statistics().sdoAborts, 0u);
        // The boot plan of a leg: device type first, then mode, limits, following error,
        // heartbeats, abort connection, quick stop option, cycle period.
        const auto plan = rig::bootPlan(h.sim->layout(), h.sim->layout().node(RigNode::SlaveLeg1));
        QCOMPARE(plan.size(), std::size_t{10});
        QCOMPARE(plan.front().index, od::kDeviceType);
        QCOMPARE(plan.back().index, od::kCommCyclePeriod);
    }

    void aNodeThatDoesNotAnswerIsNamed()
    {
        RigHarness h;
        QVERIFY(h.inject("sdo-ignore:slave-leg-3:0x6060"));
        const std::int64_t t0 = h.clock->nowNs();
        NS_COMPARE_STATE(h.rig->configure(), RigResult::Error);
        const std::string e = h.rig->lastError();
        QVERIFY2(contains(e, "node 0x13 (slave-leg-3) did not answer SDO 0x6060:00 (modes of operation) within 50 ms"),
                 e.c_str());
        // Bounded: the first attempt and boot_retries (3) more, then it gives up.
        QVERIFY2(contains(e, "boot failed after 4 attempts"), e.c_str());
        QCOMPARE(h.rig->statistics().bootAttempts, 4u);
        QCOMPARE(h.rig->statistics().sdoTimeouts, 4u);
        QVERIFY(!h.rig->configured());
        const double spent = static_cast<double>(h.clock->nowNs() - t0) * 1e-9;
        QVERIFY2(spent < 4 * 2.0, std::to_string(spent).c_str());
        // The network is left quiet: pre-operational nodes send no PDOs.
        for (std::size_t i = 0; i < kRigNodeCount; ++i)
            QCOMPARE(h.sim->node(static_cast<RigNode>(i)).nmtState(), NmtWireState::PreOperational);
        NS_COMPARE_STATE(h.rig->activate(), RigResult::Error);
        QVERIFY(contains(h.rig->lastError(), "not configured"));
    }

    void aNodeThatNeverBootsIsNamed()
    {
        // One retry only, to keep the simulated time short.
        RigHarness h(configWith([](Json& j) { j["can"]["boot_retries"] = 1; }));
        QVERIFY(h.inject("power-off:0x16"));
        NS_COMPARE_STATE(h.rig->configure(), RigResult::Error);
        const std::string e = h.rig->lastError();
        QVERIFY2(contains(e, "node 0x16 (force-sensor) did not send its boot-up message within 2000 ms"), e.c_str());
        QVERIFY2(contains(e, "after 2 attempts"), e.c_str());
        QCOMPARE(h.rig->statistics().bootAttempts, 2u);
    }

    void refusedWritesAndWrongDeviceTypesAreExplained()
    {
        {
            RigHarness h(configWith([](Json& j) { j["can"]["boot_retries"] = 0; }));
            h.sim->node(RigNode::SlaveLeg2).od().setRange(od::kProducerHeartbeat, 0, 0, 10);
            NS_COMPARE_STATE(h.rig->configure(), RigResult::Error);
            const std::string e = h.rig->lastError();
            QVERIFY2(contains(e, "node 0x12 (slave-leg-2) refused SDO write 0x1017:00 (producer heartbeat time) = 20: "
                                 "abort 0x06090031 (value of parameter written too high)"),
                     e.c_str());
            QVERIFY2(contains(e, "after 1 attempt:"), e.c_str());
            QCOMPARE(h.rig->statistics().sdoAborts, 1u);
        }
        {
            RigHarness h(configWith([](Json& j) { j["can"]["boot_retries"] = 0; }));
            h.sim->node(RigNode::MasterHandle).od().set(od::kDeviceType, 0, 0x00020191);
            NS_COMPARE_STATE(h.rig->configure(), RigResult::Error);
            const std::string e = h.rig->lastError();
            QVERIFY2(contains(e, "node 0x05 (master-handle) reports 0x1000:00 (device type) = 0x00020191, expected "
                                 "0x00020192"),
                     e.c_str());
        }
    }

    void aNodeThatMissesOneAttemptIsTakenByTheNext()
    {
        RigHarness h;
        QVERIFY(h.inject("sdo-silent:master-joint-2"));
        // The node recovers once the first attempt has given up on it (e.g. it was still starting up).
        h.everyStep = [&] {
            if (h.rig->statistics().bootAttempts == 2) h.sim->node(RigNode::MasterJoint2).faults().sdoSilent = false;
        };
        NS_COMPARE_STATE(h.rig->configure(), RigResult::Ok);
        QCOMPARE(h.rig->statistics().bootAttempts, 2u);
        QCOMPARE(h.rig->statistics().sdoTimeouts, 1u);
        h.everyStep = nullptr;
        NS_COMPARE_STATE(h.rig->activate(), RigResult::Ok);
        // A second configure() boots again from reset communication.
        NS_COMPARE_STATE(h.rig->configure(), RigResult::Ok);
        QCOMPARE(h.rig->statistics().bootAttempts, 1u);
        QCOMPARE(h.sim->node(RigNode::MasterJoint2).nmtState(), NmtWireState::Operational);
    }

    void bootWorksWithoutTheBitRateModelAndOnClassicCan()
    {
        RigHarness fast(ns::test::defaultRigConfig(), false);
        QCOMPARE(fast.bootAndActivate(), std::string());
        const Json classic =
            ns::parseJsonText(ns::test::readFile(ns::test::resourcePath("config/classic-can-rig.json")),
                              "classic-can-rig.json")
                .value();
        RigHarness slow(classic, true);
        QCOMPARE(slow.bootAndActivate(), std::string());
        QCOMPARE(slow.sim->layout().period, 0.002);
        QVERIFY(!slow.sim->layout().buses[0].fd);
    }
};

QTEST_GUILESS_MAIN(TestCanopenBoot)
#include "tst_canopen_boot.moc"
