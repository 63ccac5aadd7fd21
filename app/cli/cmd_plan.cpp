// needlesteer plan: a target (and an entry point) picked on an image, mapped to the robot by a
// registration file, checked against the slave's workspace and the vessel segmented from the
// image (core/planning). Millimetres, degrees and LPS on this interface; metres inside.
#include "app/cli/cli_common.hpp"
#include "app/cli/cli_options.hpp"
#include "app/cli/registration_file.hpp"
#include "core/config/control_config.hpp"
#include "core/imaging/volume_io.hpp"
#include "core/planning/image_structures.hpp"
#include "core/planning/plan_check.hpp"

#include <cmath>
#include <ostream>

namespace ns::cli {
namespace {

using planning::PlanCheck;

Json mm3(const Eigen::Vector3d& v)
{
    return Json::array({tidy(v.x() * 1e3), tidy(v.y() * 1e3), tidy(v.z() * 1e3)});
}

/// The arguments with each point option's three numbers joined into its value ("--target-lps X Y Z"
/// -> "--target-lps=X Y Z"; negative numbers are not options).
std::vector<std::string> joinPointOptions(const std::vector<std::string>& args)
{
    std::vector<std::string> out;
    for (std::size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        if (a != "--target-ijk" && a != "--target-lps" && a != "--entry-lps") {
            out.push_back(a);
            continue;
        }
        if (i + 3 >= args.size()) throw UsageError(a + ": expected three numbers (X Y Z)");
        out.push_back(a + "=" + args[i + 1] + " " + args[i + 2] + " " + args[i + 3]);
        i += 3;
    }
    return out;
}

/// A point option's three numbers (times `scale`: mm to m, or 1 for voxel indices).
std::optional<Eigen::Vector3d> pointOption(const Options& o, const std::string& name, double scale)
{
    const auto text = o.value(name);
    if (!text) return std::nullopt;
    try {
        const auto v = parseNumberLine(*text, {"X", "Y", "Z"});
        if (!v || v->size() != 3) throw UsageError("expected three numbers (X Y Z)");
        return Eigen::Vector3d((*v)[0], (*v)[1], (*v)[2]) * scale;
    } catch (const UsageError& e) { // the number line's error, prefixed with the option's name
        throw UsageError(name + ": " + e.what());
    }
}

Json checkJson(const PlanCheck& c)
{
    const bool angle = c.limit == planning::PlanLimit::Tilt || c.limit == planning::PlanLimit::Roll;
    const double s = angle ? 180.0 / kPi : 1e3;
    Json j = {
        {"reachable", c.ok()},
        {"limit", toString(c.limit)},
        {"reason", planning::describe(c)},
        {"depth_mm", tidy(c.depth * 1e3)},
        {"pose",
         {{"mu_deg", {tidy(rad2deg(c.pose.mu[0])), tidy(rad2deg(c.pose.mu[1])), tidy(rad2deg(c.pose.mu[2]))}},
          {"tilt_deg", tidy(rad2deg(tiltOf(c.pose.mu)))},
          {"plate_distance_mm", tidy(c.pose.d * 1e3)}}},
        {"legs_mm", {tidy(c.legs[0] * 1e3), tidy(c.legs[1] * 1e3), tidy(c.legs[2] * 1e3), tidy(c.legs[3] * 1e3)}}};
    if (!c.ok() && c.limit != planning::PlanLimit::NotFinite && c.limit != planning::PlanLimit::AtEntryPoint) {
        const std::string unit = angle ? "_deg" : "_mm";
        j["value" + unit] = tidy(c.value * s);
        j["limit" + unit] = tidy(c.threshold * s);
        j["excess" + unit] = tidy(c.excess * s);
        if (c.leg >= 0) j["leg"] = c.leg + 1;
    }
    if (c.clearance.checked)
        j["clearance"] = {{"structure", c.clearance.structure},
                          {"distance_mm", tidy(c.clearance.distance * 1e3)},
                          {"along_path_mm", tidy(c.clearance.alongPath * 1e3)},
                          {"margin_mm", tidy(c.clearance.margin * 1e3)},
                          {"point_robot_mm", mm3(c.clearance.pointOnPath)}};
    else
        j["clearance"] = nullptr;
    return j;
}

/// The numbers of a JSON value (a number or an array of them) with 3 decimals, blank-separated.
std::string fixed3(const Json& v)
{
    if (v.is_number()) return formatFixed(std::abs(v.get<double>()) < 5e-4 ? 0.0 : v.get<double>(), 3);
    std::string s;
    for (const Json& x : v)
        s += (s.empty() ? "" : " ") + fixed3(x);
    return s;
}

void printPlan(std::ostream& out, const Json& j)
{
    out << "target (mm, LPS): " << fixed3(j["target"]["lps_mm"]) << "\n"
        << "target (mm, robot): " << fixed3(j["target"]["robot_mm"]) << "\n"
        << "entry (mm, robot): " << fixed3(j["entry"]["robot_mm"]) << "\n"
        << "depth (mm): " << fixed3(j["depth_mm"]) << "\n"
        << "pose mu (deg): " << fixed3(j["pose"]["mu_deg"]) << ", plate distance (mm) "
        << fixed3(j["pose"]["plate_distance_mm"]) << "\n"
        << "legs (mm): " << fixed3(j["legs_mm"]) << "\n"
        << "FRE (mm): " << fixed3(j["fre_mm"]) << "\n";
    if (j["tre_estimate_mm"].is_number())
        out << "TRE estimate at the target (mm): " << fixed3(j["tre_estimate_mm"]) << "\n";
    out << (j["reachable"].get<bool>() ? "plan: " : "refused: ") << j["reason"].get<std::string>() << "\n";
}

int runPlan(CommandContext& ctx)
{
    const Options o = parseOptions(
        joinPointOptions(ctx.args),
        {"--image", "--registration", "--target-ijk", "--target-lps", "--entry-lps", "--config"}, {"--json"});
    if (!o.positional.empty() || !o.value("--image") || !o.value("--registration") ||
        (o.has("--target-ijk") == o.has("--target-lps")))
        throw UsageError("usage: plan --image PATH --registration FILE (--target-ijk I J K | --target-lps X Y Z) "
                         "[--entry-lps X Y Z] [--config FILE] [--json]");
    const auto reg = readRegistrationFile(*o.value("--registration"));
    if (!reg) {
        ctx.err << "needlesteer plan: " << reg.error().message() << "\n";
        return kExitRefused;
    }
    auto volume = imaging::readVolume(*o.value("--image"));
    if (!volume) {
        ctx.err << "needlesteer plan: " << volume.error().message() << "\n";
        return kExitRefused;
    }
    const Json config = valueOrRefuse(loadConfigJson(o));
    const SlaveGeometry slave =
        sectionOrRefuse([&] { return SlaveGeometry::fromJson(JsonReader(config, "").object("slave")); });
    const ProcedureConfig procedure = sectionOrRefuse([&] { return ControlConfig::fromJson(config).procedure.steps; });

    const auto ijk = pointOption(o, "--target-ijk", 1);
    const Eigen::Vector3d targetLps = ijk ? volume->ijkToLps(*ijk) : *pointOption(o, "--target-lps", 1e-3);
    const Eigen::Vector3d entryLps =
        pointOption(o, "--entry-lps", 1e-3).value_or(reg->imageToRobot.inverse().apply(Eigen::Vector3d::Zero()));
    const planning::Plan plan = planning::planFromImage(reg->imageToRobot, entryLps, targetLps);

    const auto vessel = planning::segmentVessel(*volume);
    planning::Capsule structure;
    if (vessel)
        structure = planning::capsuleInRobot(vessel->capsule, reg->imageToRobot, "vessel (segmented from the image)");
    const PlanCheck check = planning::checkPlan(plan, slave, procedure, vessel ? &structure : nullptr);

    Json j = checkJson(check);
    j["image"] = *o.value("--image");
    j["registration"] = *o.value("--registration");
    j["target"] = {{"lps_mm", mm3(plan.targetLps)},
                   {"robot_mm", mm3(plan.targetRobot)},
                   {"ijk", Json::array({tidy(volume->lpsToIjk(targetLps).x()), tidy(volume->lpsToIjk(targetLps).y()),
                                        tidy(volume->lpsToIjk(targetLps).z())})}};
    j["entry"] = {{"lps_mm", mm3(plan.entryLps)}, {"robot_mm", mm3(plan.entryRobot)}};
    j["fre_mm"] = tidy(reg->fre * 1e3);
    const double tre = registrationTre(*reg, plan.targetRobot);
    j["tre_estimate_mm"] = tre >= 0 ? Json(tidy(tre * 1e3)) : Json(nullptr);
    if (!vessel) j["structure_note"] = vessel.error().message();
    if (o.has("--json"))
        ctx.out << j.dump() << "\n";
    else
        printPlan(ctx.out, j);
    if (!check.ok()) {
        ctx.err << "needlesteer plan: refused: " << planning::describe(check) << "\n";
        return kExitRefused;
    }
    return kExitOk;
}

const CommandRegistration kPlan(Command{
    "plan", "check a target picked on an image against the slave's workspace and the vessel",
    "usage: needlesteer plan --image PATH --registration FILE (--target-ijk I J K | --target-lps X Y Z)\n"
    "                        [--entry-lps X Y Z] [--config FILE] [--json]\n\n"
    "The target (voxel indices, or mm in LPS) and the entry point on the skin (mm, LPS; default the\n"
    "registration's image of the robot's RCM) are mapped to the robot by the registration file that\n"
    "`register --out` writes. The plan is checked as the procedure checks it: the pose that points\n"
    "the needle from the entry at the target (roll 0, the nominal plate distance), its leg lengths,\n"
    "the depth; refused with the limit and by how much (tilt-limit, insertion-stroke, roll-limit,\n"
    "plate-distance, leg-stroke with the leg, at-entry-point, not-finite) or when the path passes\n"
    "the vessel (segmented from the image: HU 140..1000, the largest elongated component) closer\n"
    "than procedure.clearance_margin_mm (default 3). With the registration's fiducials, the expected\n"
    "TRE at the target (Fitzpatrick & West, FLE from the FRE). JSON: {reachable, limit, reason,\n"
    "value_mm|_deg, limit_mm|_deg, excess_mm|_deg, leg, depth_mm, pose {mu_deg, tilt_deg,\n"
    "plate_distance_mm}, legs_mm, clearance {structure, distance_mm, along_path_mm, margin_mm,\n"
    "point_robot_mm} or null, target {lps_mm, robot_mm, ijk}, entry {lps_mm, robot_mm}, fre_mm,\n"
    "tre_estimate_mm}.\n"
    "Exit: 0 reachable and clear, 1 refused (the reason on stderr) or an unreadable image or\n"
    "registration file, 2 usage.\n",
    runPlan});

} // namespace
} // namespace ns::cli
