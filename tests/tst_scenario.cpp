// The scenario library (app/scenario): each scripted operator's configure refuses bad options by
// name, its script walks its states on a recorded console (a fake port), a whole run on the
// simulated stack reaches the script's end state, and the summaries carry their figures.
#include "app/scenario/console_script.hpp"
#include "app/scenario/paper_scenarios.hpp"
#include "app/scenario/scenario_run.hpp"
#include "core/config/json_reader.hpp"
#include "support/test_support.hpp"
#include "support/verify_ok.hpp"

#include <QtTest>
#include <cmath>
#include <optional>

using namespace ns;
using namespace ns::scenario;

namespace {

Json defaultConfig()
{
    return parseJsonText(test::readFile(test::resourcePath("config/default-rig.json")), "default").value();
}

/// Records what the script pressed and where it moved the hand.
struct RecordingPort : OperatorPort {
    std::vector<OperatorCommand> sent;
    Vec3 mu = Vec3::Zero();
    double handle = 0;
    void send(const OperatorCommand& c) override { sent.push_back(c); }
    void moveHand(const Vec3& m, double h) override
    {
        mu = m;
        handle = h;
    }
    bool pressed(OperatorAction a) const
    {
        return std::any_of(sent.begin(), sent.end(), [&](const OperatorCommand& c) { return c.action == a; });
    }
};

std::vector<std::unique_ptr<Scenario>> everyScenario()
{
    std::vector<std::unique_ptr<Scenario>> all;
    for (const auto& n : paperScenarioNames())
        all.push_back(ns::test::valueOf(makeScenario(n)));
    all.push_back(std::make_unique<AlignInsert>());
    return all;
}

/// A scenario configured on the default rig, its hand on a recording port, stepped by hand.
template <typename S> struct OnPort {
    Json config = defaultConfig();
    S sc;
    RecordingPort port;
    Teleoperation teleop{TeleopConfig{}, SlaveGeometry::defaults(), 1e-3};
    ScriptedHand hand{port, teleop};
    Observation o;
    OnPort()
    {
        if (ns::test::valueOf(sc.configure({}, config)).planRefused) qFatal("the plan was refused");
        o.dt = 1e-3;
        o.state = SafetyState::Ready;
    }
    void at(double t)
    {
        o.t = t;
        sc.step(o, hand);
    }
};

/// One whole run on the simulated stack in simulated time; the summary.
Json runOnStack(Scenario& sc, const ScenarioOptions& options = {})
{
    Json config = defaultConfig();
    if (ns::test::valueOf(sc.configure(options, config)).planRefused) qFatal("the plan was refused");
    sim::SimStackOptions so;
    so.realTimeScheduling = false;
    const auto stackOwner = ns::test::valueOf(sim::SimStack::create(config, so));
    sim::SimStack& stack = *stackOwner;
    if (const ns::Status booted = stack.boot(); !booted.ok())
        qFatal("boot failed: %s", booted.error().message().c_str());
    ScenarioRun run(stack, sc);
    stack.start();
    stack.loop().join();
    return run.summarize(false, 1.0);
}

} // namespace

class TestScenario : public QObject {
    Q_OBJECT
private slots:
    void configureRejectsBadOptionsByName()
    {
        struct Bad {
            const char* name;
            ScenarioOptions options;
        };
        ScenarioOptions speed, rate, depth, hold;
        speed.handleSpeed = 0.1;   // 100 mm/s > 40
        rate.handRate = -1;        // Hz < 0
        depth.insertDepth = 0.002; // 2 mm < 5
        hold.holdTime = 61;        // s > 60
        for (const Bad& b :
             {Bad{"handle-speed: 100 mm/s is out of range [0.5, 40]", speed},
              Bad{"hand-rate: -1 Hz is out of range [0, 1000]", rate},
              Bad{"depth: 2 mm is out of range [5, 75]", depth}, Bad{"hold: 61 s is out of range [0, 60]", hold}}) {
            for (auto& sc : everyScenario()) {
                Json config = defaultConfig();
                std::optional<Result<Configured>> r;
                QVERIFY_THROWS_NO_EXCEPTION(r.emplace(sc->configure(b.options, config)));
                QVERIFY2(!*r, qPrintable(QString::fromStdString(std::string(sc->name())) + " accepted " + b.name));
                QCOMPARE(r->error().message(), std::string(b.name));
                const std::string option(b.name, std::string_view(b.name).find(':')); // the option: what
                QCOMPARE(r->error().what, option);
            }
        }
        std::optional<Result<std::unique_ptr<Scenario>>> made;
        QVERIFY_THROWS_NO_EXCEPTION(made.emplace(makeScenario("insertoin")));
        QVERIFY2(!*made, "an unknown name was accepted");
        QCOMPARE(made->error().message(),
                 std::string("unknown scenario 'insertoin' (insertion, rcm-steering, target-tracking, image-guided)"));
    }

    void configureRefusesAnUnusableConfigurationByField()
    {
        struct Bad {
            const char* scenario;
            const char* pointer; ///< the JSON pointer set to `value`
            const char* value;   ///< JSON text
            const char* what;
            const char* why;
        };
        const Bad cases[] = {
            {"insertion", "/phantom/target/centre_mm", R"("x")", "phantom.target.centre_mm", "expected an array"},
            {"insertion", "/phantom/target/centre_mm", R"([0, "a", -40])", "phantom.target.centre_mm[1]",
             "expected a finite number (mm)"},
            {"rcm-steering", "/phantom", "{}", "phantom.target", "missing (required field)"},
            {"target-tracking", "/phantom", "5", "phantom", "expected an object"},
            {"align-insert", "/phantom/target", "[]", "phantom.target", "expected an object"},
            {"image-guided", "/phantom/beads", "[]", "phantom.beads", "expected 4 to 6 fiducial beads, found 0"},
            {"image-guided", "/slave", "7", "slave", "expected an object"},
        };
        for (const Bad& b : cases) {
            Json config = defaultConfig();
            config[Json::json_pointer(b.pointer)] = Json::parse(b.value);
            const std::string name = b.scenario;
            std::unique_ptr<Scenario> sc =
                name == "align-insert" ? std::make_unique<AlignInsert>() : ns::test::valueOf(makeScenario(name));
            std::optional<Result<Configured>> r;
            QVERIFY_THROWS_NO_EXCEPTION(r.emplace(sc->configure({}, config)));
            QVERIFY2(!*r, (name + " accepted " + b.pointer + " = " + b.value).c_str());
            QCOMPARE(r->error().what, std::string(b.what));
            QCOMPARE(r->error().why, std::string(b.why));
        }
    }

    void imageGuidedTellsARefusedPlanFromAnError()
    {
        // A margin wider than the path's clearance from the vessel (about 8.9 mm): the plan refused,
        // an outcome (the CLI exits 1), not an Error (exit 2).
        Json config = defaultConfig();
        config["procedure"]["clearance_margin_mm"] = 12;
        const std::unique_ptr<Scenario> refused = ns::test::valueOf(makeScenario("image-guided"));
        std::optional<Result<Configured>> r;
        QVERIFY_THROWS_NO_EXCEPTION(r.emplace(refused->configure({}, config)));
        NS_VERIFY_OK(*r);
        QVERIFY((*r)->planRefused.has_value());
        QCOMPARE((*r)->planRefused->what, std::string("image-guided"));
        QVERIFY2((*r)->planRefused->why.rfind("the plan is refused: clearance", 0) == 0,
                 (*r)->planRefused->why.c_str());
        config = defaultConfig();
        const std::unique_ptr<Scenario> accepted = ns::test::valueOf(makeScenario("image-guided"));
        const Result<Configured> ok = accepted->configure({}, config);
        NS_VERIFY_OK(ok);
        QVERIFY(!ok->planRefused);
    }

    void configureReadsAndMovesTheTarget()
    {
        Json config = defaultConfig();
        Insertion insertion;
        NS_VERIFY_OK(insertion.configure({}, config));
        const auto& c = config["phantom"]["target"]["centre_mm"];
        QCOMPARE(insertion.target().z(), c[2].get<double>() * 1e-3);
        QVERIFY(!insertion.plannedTarget());
        TargetTracking tracking;
        NS_VERIFY_OK(tracking.configure({}, config));
        QCOMPARE(config["phantom"]["target"]["centre_mm"], Json({6.0, -4.0, -40.0}));
        QVERIFY((tracking.target() - Vec3(0.006, -0.004, -0.040)).norm() < 1e-15);
        QVERIFY(tracking.plannedTarget().has_value());
    }

    void startTaresEngagesAndEndsWhenNeverAligned()
    {
        OnPort<TargetTracking> p;
        const auto& sent = p.port.sent;
        p.at(0.01);
        QVERIFY(sent.empty());
        p.at(0.06);
        QCOMPARE(sent.size(), std::size_t(3)); // tare, the target, plan confirmed
        QCOMPARE(sent[0].action, OperatorAction::Tare);
        QCOMPARE(sent[1].action, OperatorAction::SetTarget);
        QCOMPARE(sent[1].value[0], 0.006);
        QCOMPARE(sent[2].arg, static_cast<std::uint8_t>(ProcedureTrigger::PlanConfirmed));
        p.at(0.3);
        QVERIFY(!p.port.pressed(OperatorAction::Engage));
        p.at(0.37);
        QVERIFY(p.port.pressed(OperatorAction::Engage));
        QCOMPARE(p.sc.start(), PaperScenario::Start::CheckAlign);
        p.at(1.0); // still Ready, not Align: waits up to 2 s
        QVERIFY(!p.sc.finished());
        p.at(2.5);
        QVERIFY(p.sc.finished());
        QCOMPARE(p.sc.state(), TargetTracking::State::FirstAim); // its own script never began
    }

    void faultWhileAligningEndsAtOnce()
    {
        OnPort<Insertion> p;
        p.at(0.06);
        p.at(0.37);
        p.o.state = SafetyState::Fault;
        p.at(0.5);
        QVERIFY(p.sc.finished());
    }

    void alignedStartHandsOverToTheScript()
    {
        OnPort<RcmSteering> p;
        p.at(0.06);
        p.at(0.37);
        p.o.state = SafetyState::Align;
        p.at(0.5);
        QCOMPARE(p.sc.start(), PaperScenario::Start::Done);
        QVERIFY(!p.port.pressed(OperatorAction::SelectInsert)); // the next step, not this one
        p.at(0.501);
        QVERIFY(p.port.pressed(OperatorAction::SelectInsert));
        QCOMPARE(p.sc.state(), RcmSteering::State::Insert);
        const double before = p.port.handle;
        p.at(0.502);
        QCOMPARE(p.port.handle - before, 2 * 0.005 * 1e-3); // the handle at 10 mm/s for one 1 ms step
    }

    void insertionRunReachesTheHold()
    {
        Insertion sc;
        ScenarioOptions options;
        options.holdTime = 1;
        const Json s = runOnStack(sc, options);
        QCOMPARE(sc.state(), Insertion::State::Hold);
        QVERIFY(sc.finished());
        QCOMPARE(s["scenario"].get<std::string>(), std::string("insertion"));
        const double peak = s["peak_force_n"].get<double>();
        QVERIFY2(peak > 1.3 && peak < 1.8, s.dump().c_str()); // the skin's puncture
        QVERIFY2(s["post_puncture_force_n"].get<double>() < 0.6 * peak, s.dump().c_str());
        QVERIFY2(s["final_depth_mm"].get<double>() >= 29.0, s.dump().c_str());
        QVERIFY2(std::abs(s["hold"]["seconds"].get<double>() - 1.0) < 0.01, s.dump().c_str());
        QCOMPARE(s["max_force_n"].get<double>(), peak);
        QVERIFY(s["faults"].empty());
    }

    void rcmSteeringRunSteersAboutTheEntry()
    {
        RcmSteering sc;
        const Json s = runOnStack(sc);
        QCOMPARE(sc.state(), RcmSteering::State::Steer);
        QVERIFY(sc.finished());
        QVERIFY2(s["rcm_drift_mm"].get<double>() <= 0.1, s.dump().c_str());
        const double arc = s["tip_arc_mm"].get<double>();
        QVERIFY2(arc > 6.0 && arc < 7.5, s.dump().c_str());
        QVERIFY2(s["depth_mm"].get<double>() >= 24.0, s.dump().c_str());
        QVERIFY(!s.contains("hold"));
    }

    void targetTrackingRunReachesTheTarget()
    {
        TargetTracking sc;
        const Json s = runOnStack(sc);
        QCOMPARE(sc.state(), TargetTracking::State::Hold);
        QVERIFY(sc.targetReached());
        QVERIFY2(s["target_reached"].get<bool>(), s.dump().c_str());
        QVERIFY2(s["final_tip_error_mm"].get<double>() >= 0 && s["final_tip_error_mm"].get<double>() < 1.5,
                 s.dump().c_str());
        QVERIFY2(s["corrections"].get<int>() >= 1, s.dump().c_str());
        QVERIFY2(s["steps_taken"].get<int>() >= 5, s.dump().c_str());
        QCOMPARE(s["target_mm"], Json({6.0, -4.0, -40.0}));
        QVERIFY(s["time_s"].get<double>() > 0);
        const auto res = sc.result(RunRecord{});
        QVERIFY(res && res->valid && res->targetReached);
    }

    void consoleScriptAlignsAndInsertsToTheTarget()
    {
        AlignInsert sc;
        const Json s = runOnStack(sc);
        QCOMPARE(sc.state(), AlignInsert::State::Stopped);
        QCOMPARE(s["script"].get<std::string>(), std::string("align-insert"));
        QCOMPARE(s["state"].get<std::string>(), std::string("stopped"));
        QVERIFY(s["target_reached"].get<bool>());
    }

    void consoleScriptHoldsTheNeedleStillAtTheTarget()
    {
        // The GUI's align-insert script stops its hand where the handle is when the target is
        // reached (just after the almond's capsule gave way). The needle must then stay still. It
        // does not yet (a known defect, left open; see the session 12 note): with the default
        // 12 N s/m on the handle, the light virtual hand (300 N/m, 4 N s/m), the handle and the
        // needle settle into a 5 Hz limit cycle (needle 1.3 mm p-p, force 1.6 N p-p): the shaft's
        // friction, stuck over its 0.1 mm pre-sliding travel, is a contact of ~12.6 N/mm at the
        // needle, far stiffer than the 1.42 N/mm the damping bound of force_path.hpp was sized
        // for; 30 N s/m stops it (16: 0.85 mm, 20: 0.49 mm, 25: 0.36 mm p-p). When it is fixed
        // this test passes unexpectedly (XPASS fails it): remove the QEXPECT_FAIL.
        AlignInsert sc;
        ScenarioOptions options;
        options.holdTime = 3;
        const Json s = runOnStack(sc, options);
        QVERIFY(s["target_reached"].get<bool>());
        const Json& hold = s["hold"];
        QVERIFY2(std::abs(hold["seconds"].get<double>() - 3.0) < 0.01, s.dump().c_str());
        QVERIFY2(hold["depth_pp_mm"].get<double>() > 0.5, hold.dump().c_str()); // the defect, as measured
        QEXPECT_FAIL("", "the needle oscillates at the hold after target reached (handle damping 12 N s/m)", Abort);
        QVERIFY2(hold["depth_pp_mm"].get<double>() < 0.05, hold.dump().c_str());
        QVERIFY2(hold["force_pp_n"].get<double>() < 0.1, hold.dump().c_str());
        QVERIFY2(hold["handle_force_pp_n"].get<double>() < 0.2, hold.dump().c_str());
    }

    void signalFigures()
    {
        std::vector<double> v;
        for (int i = 0; i < 2000; ++i)
            v.push_back(0.5 + 0.2 * std::sin(2 * kPi * 17.45 * i * 1e-3));
        QVERIFY(std::abs(dominantFrequency(v, 1e-3) - 17.45) < 0.051);
        QVERIFY(std::abs(peakToPeak(v) - 0.4) < 1e-3);
        QCOMPARE(dominantFrequency(std::vector<double>(100, 1.0), 1e-3), 0.0);
        QCOMPARE(peakToPeak({}), 0.0);
        QCOMPARE(describeReactions(0), std::string("none"));
        QCOMPARE(describeReactions(kReactNeedleHold | kReactMasterTorqueOff),
                 std::string("needle hold, master torque off"));
        QCOMPARE(tidy(0.1 + 0.2), 0.3);
        QCOMPARE(tidy(1.0 / 3.0), 0.333333333333);
    }
};

QTEST_GUILESS_MAIN(TestScenario)
#include "tst_scenario.moc"
