// The image-guided target-tracking scenario (paper_scenarios.hpp): the imaging chain headless.
#include "app/scenario/paper_scenarios.hpp"
#include "core/config/config_error.hpp"
#include "core/config/control_config.hpp"
#include "core/imaging/bead_detector.hpp"
#include "core/imaging/registration.hpp"
#include "core/planning/image_structures.hpp"
#include "core/planning/plan_check.hpp"
#include "hardware/sim/phantom_image.hpp"

#include <algorithm>
#include <cmath>

namespace ns::scenario {
namespace {

Json mm3(const Vec3& v)
{
    return Json::array({tidy(v.x() * 1e3), tidy(v.y() * 1e3), tidy(v.z() * 1e3)});
}

/// The beads found in the CT registered to the beads' robot positions (the detector's order is
/// not the configuration's: the pairing with the least FRE).
Result<imaging::Registration> registerBeads(const imaging::Volume& ct, const sim::PhantomFeatures& f,
                                            std::vector<Vec3>& robotBeads)
{
    std::vector<Vec3> image;
    for (const auto& b : imaging::detectBeads(ct))
        image.push_back(b.centroidLps);
    for (int n = 0; n < f.beadCount; ++n)
        robotBeads.push_back(f.beads[static_cast<std::size_t>(n)].centre);
    if (image.size() != robotBeads.size())
        return Error{"image-guided", std::to_string(image.size()) + " beads found in the phantom's CT, " +
                                         std::to_string(robotBeads.size()) + " configured"};
    auto r = imaging::registerUnordered(image, robotBeads);
    if (!r) return Error{"image-guided", "registration refused: " + r.error().message()};
    return r->registration;
}

/// The configuration's sections the chain reads (section readers: ConfigError naming the field).
struct ChainSections {
    sim::PhantomParams phantom;
    SlaveGeometry slave;
    ProcedureConfig procedure;
};

ChainSections readSections(const Json& config)
{
    return {sim::PhantomParams::fromJson(JsonReader(config, "").object("phantom")),
            config.contains("slave") ? SlaveGeometry::fromJson(JsonReader(config, "").object("slave"))
                                     : SlaveGeometry::defaults(),
            ControlConfig::fromJson(config).procedure.steps};
}

} // namespace

Result<Configured> ImageGuided::configure(const ScenarioOptions& options, Json& config)
{
    // The almond off the home axis; target_ = its centre
    if (Result<Configured> tracked = TargetTracking::configure(options, config); !tracked) return tracked;
    trueTarget_ = target_;
    Result<ChainSections> sections = configResult([&] { return readSections(config); });
    if (!sections) return sections.error();
    const sim::PhantomParams& phantom = sections->phantom;
    const ProcedureConfig& procedure = sections->procedure;
    const imaging::Volume ct = sim::makePhantomCt(phantom);

    std::vector<Vec3> robotBeads;
    const Result<imaging::Registration> registered = registerBeads(ct, phantom.features, robotBeads);
    if (!registered) return registered.error();
    const imaging::Registration& reg = *registered;
    const auto found = planning::findTarget(ct);
    if (!found) return Error{"image-guided", found.error().message()};
    const auto vessel = planning::segmentVessel(ct);
    planning::Capsule structure;
    if (vessel) structure = planning::capsuleInRobot(vessel->capsule, reg.imageToRobot, vessel->capsule.name);
    const Vec3 entryLps = reg.imageToRobot.inverse().apply(phantom.entryPoint);
    const planning::Plan plan = planning::planFromImage(reg.imageToRobot, entryLps, found->centroidLps);
    breach_ = planning::BreachMonitor(planning::breachConfigOf(procedure));
    if (phantom.features.hasVessel) breach_.setStructure(phantom.features.vessel.capsule());
    // What the console knows of the vessel, from the image, for the loop (its RCM frame).
    if (vessel) loopStructure_ = planning::loopStructureCommand(structure, plan.entryRobot);
    const planning::PlanCheck check =
        planning::checkPlan(plan, sections->slave, procedure, vessel ? &structure : nullptr);

    const double n = static_cast<double>(robotBeads.size());
    const double tre = imaging::expectedTre(robotBeads, plan.targetRobot, reg.fre / std::sqrt(1 - 2 / n));
    imaging_ = {{"fre_mm", tidy(reg.fre * 1e3)},
                {"tre_estimate_mm", tidy(tre * 1e3)},
                {"beads", robotBeads.size()},
                {"planned_target_mm", mm3(plan.targetRobot)},
                {"planned_target_error_mm", tidy((plan.targetRobot - trueTarget_).norm() * 1e3)},
                {"true_target_mm", mm3(trueTarget_)},
                {"plan", planning::describe(check)},
                {"path_clearance_mm", check.clearance.checked ? Json(tidy(check.clearance.distance * 1e3)) : Json()},
                {"margin_mm", tidy(procedure.clearanceMargin * 1e3)},
                {"breach_warning_mm", tidy(procedure.breachWarning * 1e3)},
                {"breach_hold_mm", tidy(procedure.breachHold * 1e3)}};
    if (!check.ok()) return Configured{Error{"image-guided", "the plan is refused: " + planning::describe(check)}};
    target_ = plan.targetFromRcm(); // the procedure's plan: relative to the RCM on the entry point
    return Configured{};
}

void ImageGuided::onTare(ScriptedHand& hand)
{
    if (loopStructure_) hand.send(*loopStructure_);
    TargetTracking::onTare(hand);
}

void ImageGuided::stepOwn(const Observation& o, ScriptedHand& hand)
{
    if (o.truth) breach_.update(o.truth->tip);
    if (std::isfinite(o.breachDistance)) loopMinClearance_ = std::min(loopMinClearance_, o.breachDistance);
    if (o.needleHold.latched && !held_ && ++loopHolds_ == 1) firstHold_ = o.needleHold;
    held_ = o.needleHold.latched;
    TargetTracking::stepOwn(o, hand);
    if (!finalTipKnown_ && state() == State::Hold && o.truth) {
        finalTip_ = o.truth->tip;
        finalTipKnown_ = true;
    }
}

Json ImageGuided::summarize(const RunRecord& record) const
{
    Json s = TargetTracking::summarize(record);
    // The procedure measured the tip against the planned target; the phantom's is the truth.
    s["planned_target_tip_error_mm"] = s["final_tip_error_mm"];
    s["final_tip_error_mm"] = finalTipKnown_ ? tidy((finalTip_ - trueTarget_).norm() * 1e3) : -1;
    s["min_clearance_mm"] = breach_.hasStructure() ? Json(tidy(breach_.minDistance() * 1e3)) : Json();
    // The loop's own measurement: the shaft (RCM -> tip) against the vessel found in the image.
    s["loop_min_clearance_mm"] = loopMinClearance_ < 1e9 ? Json(tidy(loopMinClearance_ * 1e3)) : Json();
    s["loop_needle_holds"] = loopHolds_;
    if (loopHolds_ > 0) { // the supervisor's words for it, as the session records them
        SupervisorEvent e;
        e.from = e.to = SafetyState::Insert;
        e.fault = FaultKind::NeedleHold;
        e.value = firstHold_.distance;
        e.threshold = firstHold_.threshold;
        char text[160];
        formatEvent(e, text, sizeof text);
        s["loop_needle_hold"] = {{"reason", text}, {"depth_mm", tidy(firstHold_.depth * 1e3)}};
    }
    s["breach"] = {
        {"warnings", breach_.warnings()}, {"holds", breach_.holds()}, {"level", planning::toString(breach_.level())}};
    for (auto it = imaging_.begin(); it != imaging_.end(); ++it)
        s[it.key()] = it.value();
    return s;
}

} // namespace ns::scenario
