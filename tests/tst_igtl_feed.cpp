// The messages made from the loop's snapshot (hardware/igtl/igtl_feed): names, types, poses in
// mm matching the sample within float precision, the plan, the rig state, the sensors with their
// units, and the change messages (step, state, each new fault) sent once.
#include "core/kinematics/rotations.hpp"
#include "hardware/igtl/igtl_feed.hpp"
#include "hardware/igtl/igtl_framer.hpp"

#include <QtTest>
#include <map>

namespace nig = ns::igtl;

namespace {

std::vector<nig::Message> frame(const std::vector<std::uint8_t>& bytes)
{
    nig::StreamFramer f;
    f.feed(bytes);
    std::vector<nig::Message> out;
    nig::Message m;
    while (f.next(m) == nig::FrameStatus::Message)
        out.push_back(m);
    return out;
}

std::map<std::string, nig::Message> byDevice(const std::vector<nig::Message>& v)
{
    std::map<std::string, nig::Message> out;
    for (const auto& m : v)
        out[m.header.device] = m;
    return out;
}

ns::ControlSnapshot snapshot()
{
    ns::ControlSnapshot s;
    s.sample.time = 12.5;
    s.sample.slaveMu = {0.1, -0.05, 0.2};
    s.sample.slavePlateDistance = 0.03;
    s.sample.needleDepth = 0.0123;
    s.sample.forceFiltered = 1.75;
    const ns::Vec3 tip = ns::needleTip({ns::Vec3(0.1, -0.05, 0.2), 0.03}, 0.0123);
    s.sample.tipPosition = {tip[0], tip[1], tip[2]};
    s.state = ns::SafetyState::Insert;
    s.step = ns::ProcedureStep::Insert;
    return s;
}

} // namespace

class TstIgtlFeed : public QObject {
    Q_OBJECT
private slots:
    void everyTick();
    void targetAndRegistration();
    void changesOnce();
    void receivedPlansAreReviewed();
};

void TstIgtlFeed::everyTick()
{
    nig::SnapshotFeed feed;
    std::vector<std::uint8_t> out;
    const ns::ControlSnapshot s = snapshot();
    feed.encode(s, out);
    const auto v = frame(out);
    std::vector<std::string> names;
    for (const auto& m : v)
        names.push_back(m.header.type + ":" + m.header.device);
    QCOMPARE(names, (std::vector<std::string>{"TRANSFORM:NeedleTipToRobot", "TRANSFORM:NeedleBaseToRobot", "POINT:Plan",
                                              "STATUS:RigState", "SENSOR:NeedleForce", "SENSOR:NeedleDepth"}));
    auto m = byDevice(v);
    for (const auto& msg : v)
        QCOMPARE(nig::secondsFromTimestamp(msg.header.timestamp), 12.5);
    const auto tip = nig::decodeTransform(m["NeedleTipToRobot"]);
    QVERIFY(tip.ok());
    for (std::size_t i = 0; i < 3; ++i) // float millimetres: far inside 0.01 mm
        QVERIFY(std::abs(tip->translationM[i] - s.sample.tipPosition[i]) < 1e-8);
    const ns::Mat3 r = ns::eulerXyz(ns::Vec3(0.1, -0.05, 0.2));
    // the needle points along -z of its frame: the tip is -depth along the rotation's third column
    for (int i = 0; i < 3; ++i) {
        QVERIFY(std::abs(tip->rotation[static_cast<std::size_t>(i * 3 + 2)] - r(i, 2)) < 1e-6);
        QVERIFY(std::abs(tip->translationM[static_cast<std::size_t>(i)] + 0.0123 * r(i, 2)) < 1e-8);
    }
    const auto base = nig::decodeTransform(m["NeedleBaseToRobot"]);
    QVERIFY(base.ok());
    QVERIFY(std::abs(base->translationM[2] - 0.03 * r(2, 2)) < 1e-8);
    const auto plan = nig::decodePoints(m["Plan"]);
    QVERIFY(plan.ok());
    QCOMPARE(plan->size(), std::size_t{2}); // no target yet
    const auto st = nig::decodeStatus(m["RigState"]);
    QVERIFY(st.ok());
    QCOMPARE(st->code, std::uint16_t{nig::kStatusOk});
    QCOMPARE(st->errorName, std::string(ns::toString(ns::SafetyState::Insert)));
    const auto force = nig::decodeSensor(m["NeedleForce"]);
    QVERIFY(force.ok());
    QCOMPARE(force->values, std::vector<double>{1.75});
    QCOMPARE(force->unit, nig::newtons().pack());
    const auto depth = nig::decodeSensor(m["NeedleDepth"]);
    QVERIFY(depth.ok());
    QVERIFY(std::abs(depth->values[0] - 12.3) < 1e-12);
    QCOMPARE(depth->unit, nig::millimetres().pack());
}

void TstIgtlFeed::targetAndRegistration()
{
    nig::SnapshotFeed feed;
    ns::ControlSnapshot s = snapshot();
    s.targetSet = true;
    s.target = {0.006, -0.004, -0.04};
    nig::Transform reg;
    reg.translationM = {0.1, 0.2, 0.3};
    feed.setRegistration(reg);
    std::vector<std::uint8_t> out;
    feed.encode(s, out);
    auto m = byDevice(frame(out));
    const auto target = nig::decodeTransform(m["TargetToRobot"]);
    QVERIFY(target.ok());
    QVERIFY(std::abs(target->translationM[2] + 0.04) < 1e-8);
    const auto image = nig::decodeTransform(m["ImageToRobot"]);
    QVERIFY(image.ok());
    QVERIFY(std::abs(image->translationM[1] - 0.2) < 1e-7);
    const auto plan = nig::decodePoints(m["Plan"]);
    QCOMPARE(plan->size(), std::size_t{3});
    QCOMPARE((*plan)[2].name, std::string("Target"));
    QVERIFY(std::abs((*plan)[2].positionM[0] - 0.006) < 1e-8);
}

void TstIgtlFeed::changesOnce()
{
    nig::SnapshotFeed feed;
    ns::ControlSnapshot s = snapshot();
    std::vector<std::uint8_t> out;
    feed.encode(s, out); // the first call reports no change
    QVERIFY(!byDevice(frame(out)).count("Event"));
    s.state = ns::SafetyState::Fault;
    s.step = ns::ProcedureStep::Check;
    s.faultCount = 1;
    s.faults[0].kind = ns::FaultKind::SlaveTrackingError;
    s.faults[0].node = ns::RigNode::Count;
    s.faults[0].value = 0.0021;
    s.faults[0].threshold = 0.002;
    out.clear();
    feed.encode(s, out);
    auto m = byDevice(frame(out));
    QCOMPARE(nig::decodeString(m["ProcedureStep"])->text, std::string("step ") +
                                                              ns::toString(ns::ProcedureStep::Insert) + " -> " +
                                                              ns::toString(ns::ProcedureStep::Check));
    QCOMPARE(nig::decodeString(m["Event"])->text, std::string("state ") + ns::toString(ns::SafetyState::Insert) +
                                                      " -> " + ns::toString(ns::SafetyState::Fault));
    const auto fault = nig::decodeStatus(m["Fault"]);
    QVERIFY(fault.ok());
    QCOMPARE(fault->code, std::uint16_t{nig::kStatusHardwareFailure});
    QCOMPARE(fault->subcode, static_cast<std::int64_t>(ns::FaultKind::SlaveTrackingError));
    QVERIFY2(fault->message.find("value 0.0021, threshold 0.002") != std::string::npos, fault->message.c_str());
    QCOMPARE(nig::decodeStatus(m["RigState"])->code, std::uint16_t{nig::kStatusHardwareFailure});
    out.clear();
    feed.encode(s, out); // nothing changed: no STRING, no Fault STATUS again
    m = byDevice(frame(out));
    QVERIFY(!m.count("Event") && !m.count("ProcedureStep") && !m.count("Fault"));
}

void TstIgtlFeed::receivedPlansAreReviewed()
{
    const auto message = [](const char* device, const nig::Transform& t) {
        std::vector<std::uint8_t> b;
        nig::encodeTransform(b, device, 0, t);
        return frame(b).at(0);
    };
    nig::Transform target;
    target.translationM = {0.005, 0, -0.04};
    ns::ControlSnapshot s = snapshot();
    s.step = ns::ProcedureStep::SetTargetAndEntry;
    auto r = nig::reviewPlan(message("TargetToRobot", target), s);
    QVERIFY(r.acceptable);
    QCOMPARE(r.reply.errorName, std::string("awaiting-confirm"));
    s.step = ns::ProcedureStep::Insert;
    r = nig::reviewPlan(message("TargetToRobot", target), s);
    QVERIFY(!r.acceptable);
    QCOMPARE(r.reply.code, std::uint16_t{nig::kStatusAccessDenied});
    QVERIFY2(r.reply.message.find("step") != std::string::npos, r.reply.message.c_str());
    nig::Transform skew = target;
    skew.rotation[1] = 0.3;
    s.step = ns::ProcedureStep::SetTargetAndEntry;
    r = nig::reviewPlan(message("ImageToRobot", skew), s);
    QVERIFY(!r.acceptable);
    QCOMPARE(r.reply.errorName, std::string("malformed"));
    QVERIFY(r.reply.message.find("not rigid") != std::string::npos);
    r = nig::reviewPlan(message("NeedleTipToRobot", target), s);
    QVERIFY(!r.acceptable);
    QCOMPARE(r.reply.errorName, std::string("not-a-plan"));
    nig::Message badPoint;
    badPoint.header.type = "POINT";
    badPoint.header.device = "Target";
    badPoint.content.assign(100, 0);
    r = nig::reviewPlan(badPoint, s);
    QVERIFY(!r.acceptable);
    QCOMPARE(r.reply.errorName, std::string("malformed"));

    // Against the slave's workspace: a robot-frame target beyond a limit is refused by name and
    // by how much; inside it, it waits for the clinician.
    nig::PlanWorkspace ws;
    ws.slave = ns::SlaveGeometry::defaults();
    ws.procedure.needleStroke = 0.080;
    ws.procedure.tiltLimit = 25 * 3.14159265358979323846 / 180;
    r = nig::reviewPlan(message("TargetToRobot", target), s, &ws);
    QVERIFY2(r.acceptable, r.reply.message.c_str());
    nig::Transform deep = target;
    deep.translationM = {0, 0, -0.150}; // 150 mm deep: beyond the 80 mm stroke
    r = nig::reviewPlan(message("TargetToRobot", deep), s, &ws);
    QVERIFY(!r.acceptable);
    QCOMPARE(r.reply.errorName, std::string("out-of-workspace"));
    QCOMPARE(r.reply.code, std::uint16_t{nig::kStatusConfigError});
    QVERIFY2(r.reply.message.find("stroke") != std::string::npos, r.reply.message.c_str());
    nig::Transform wide = target;
    wide.translationM = {0.040, 0, -0.020}; // 63 deg from the axis: beyond the 25 deg tilt cone
    r = nig::reviewPlan(message("TargetToRobot", wide), s, &ws);
    QVERIFY(!r.acceptable);
    QVERIFY2(r.reply.message.find("tilt") != std::string::npos, r.reply.message.c_str());
}

QTEST_APPLESS_MAIN(TstIgtlFeed)
#include "tst_igtl_feed.moc"
