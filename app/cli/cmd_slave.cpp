// slave-ik / slave-fk: the slave's kinematics on the command line (degrees and millimetres).
#include "app/cli/cli_common.hpp"
#include "app/cli/cli_numbers.hpp"
#include "core/kinematics/slave_kinematics.hpp"

#include <cmath>

namespace ns::cli {
namespace {

constexpr double kMaxAngleDeg = 360.0;
constexpr double kMaxLengthMm = 1000.0;

SlaveGeometry loadSlaveGeometry(const Options& options)
{
    const Json root = valueOrRefuse(loadConfigJson(options));
    const JsonReader reader(root, "");
    return sectionOrRefuse([&] { return SlaveGeometry::fromJson(reader.object("slave")); });
}

void checkAngle(const std::vector<double>& v, std::size_t i, const std::string& name)
{
    if (std::abs(v[i]) > kMaxAngleDeg) {
        throw UsageError("field " + std::to_string(i + 1) + " (" + name + "): value " + numberText(v[i]) +
                         " out of range [-360, 360] deg");
    }
}

void checkLength(const std::vector<double>& v, std::size_t i, const std::string& name)
{
    if (!(v[i] > 0) || v[i] > kMaxLengthMm) {
        throw UsageError("field " + std::to_string(i + 1) + " (" + name + "): value " + numberText(v[i]) +
                         " out of range (0, 1000] mm");
    }
}

Json statusFields(Json j, SlaveStatus status, int failedLeg)
{
    j["status"] = toString(status);
    if (status == SlaveStatus::LegStroke && failedLeg >= 0) j["leg"] = failedLeg + 1;
    return j;
}

int runSlaveIk(CommandContext& ctx)
{
    const Options options = parseOptions(ctx.args, {"--config"}, {});
    if (!options.positional.empty()) throw UsageError("unexpected argument '" + options.positional.front() + "'");
    const SlaveGeometry g = loadSlaveGeometry(options);
    const std::vector<std::string> fields = {"mu1_deg", "mu2_deg", "mu3_deg", "d_mm"};
    bool refused = false;
    const int rc = forEachNumberLine(ctx, "slave-ik", fields, 4, [&](const std::vector<double>& v, std::size_t) {
        for (std::size_t i = 0; i < 3; ++i)
            checkAngle(v, i, fields[i]);
        checkLength(v, 3, fields[3]);
        SlavePose pose;
        pose.mu = Vec3(deg2rad(v[0]), deg2rad(v[1]), deg2rad(v[2]));
        pose.d = v[3] * 1e-3;
        const SlaveInverseResult r = solveSlaveInverse(g, pose);
        refused = refused || r.status != SlaveStatus::Ok;
        Json out;
        out["legs_mm"] = Json::array();
        for (int i = 0; i < 4; ++i)
            out["legs_mm"].push_back(tidy(r.legs[i] * 1e3));
        out = statusFields(out, r.status, r.failedLeg);
        out["tilt_deg"] = tidy(rad2deg(tiltOf(pose.mu)));
        out["condition"] = tidy(slaveConditionNumber(g, slaveJacobian(g, pose)));
        return out;
    });
    return rc != kExitOk ? rc : (refused ? kExitRefused : kExitOk);
}

int runSlaveFk(CommandContext& ctx)
{
    const Options options = parseOptions(ctx.args, {"--config"}, {});
    if (!options.positional.empty()) throw UsageError("unexpected argument '" + options.positional.front() + "'");
    const SlaveGeometry g = loadSlaveGeometry(options);
    const std::vector<std::string> fields = {"L1_mm", "L2_mm", "L3_mm", "L4_mm"};
    SlaveFkState state; // warm start carried from line to line
    bool refused = false;
    const int rc = forEachNumberLine(ctx, "slave-fk", fields, 4, [&](const std::vector<double>& v, std::size_t) {
        Vec4 legs;
        for (std::size_t i = 0; i < 4; ++i) {
            checkLength(v, i, fields[i]);
            legs[static_cast<Eigen::Index>(i)] = v[i] * 1e-3;
        }
        const SlaveForwardResult r = solveSlaveForward(g, legs, state);
        refused = refused || r.status != SlaveStatus::Ok;
        Json out;
        out["mu_deg"] = Json::array();
        for (int i = 0; i < 3; ++i)
            out["mu_deg"].push_back(tidy(rad2deg(r.pose.mu[i])));
        out["d_mm"] = tidy(r.pose.d * 1e3);
        out["residual_mm"] = tidy(r.residual * 1e3);
        out["iterations"] = r.iterations;
        out = statusFields(out, r.status, r.failedLeg);
        if (r.status != SlaveStatus::NotConverged && r.status != SlaveStatus::InvalidInput) {
            out["tilt_deg"] = tidy(rad2deg(tiltOf(r.pose.mu)));
            out["condition"] = tidy(r.conditionNumber);
        }
        return out;
    });
    return rc != kExitOk ? rc : (refused ? kExitRefused : kExitOk);
}

const char* const kStatusHelp = "Status values:\n"
                                "  ok              inside the workspace and the leg strokes\n"
                                "  tilt-limit      tilt of the needle axis beyond slave.tilt_limit_deg\n"
                                "  roll-limit      |roll| (mu3, with mu2 in [-90, 90]) beyond slave.roll_limit_deg\n"
                                "  distance-limit  d outside [plate_distance_min_mm, plate_distance_max_mm]\n"
                                "  leg-stroke      a leg outside [leg_min_mm, leg_max_mm]; \"leg\" names it (1..4)\n"
                                "  not-converged   forward Newton did not reach the tolerance (slave-fk only)\n"
                                "  near-singular   the Jacobian is (nearly) singular there (slave-fk only)\n"
                                "Checks are made in this order and the first failing one is reported.\n";

const char* const kCommonHelp = "Options:\n"
                                "  --config FILE   rig configuration (default: the shipped default-rig.json;\n"
                                "                  the NEEDLESTEER_CONFIG environment variable overrides it)\n"
                                "  --help          this text\n\n"
                                "Input: one case per line, numbers separated by spaces or commas; empty lines\n"
                                "and lines starting with '#' are skipped.\n"
                                "Exit status: 0 every line ok, 1 at least one line refused (its status says\n"
                                "why; every line is still answered), 2 malformed or out-of-range input (the\n"
                                "message names the line and the field; output stops there) or a bad\n"
                                "configuration (the message names the field).\n";

const CommandRegistration kSlaveIk{
    Command{"slave-ik", "slave pose (mu1 mu2 mu3 deg, d mm) -> four leg lengths",
            std::string("usage: needlesteer slave-ik [--config FILE] < poses\n\n"
                        "Inverse kinematics of the slave (closed form). Each input line is a pose\n"
                        "  mu1 mu2 mu3 d\n"
                        "with R = Rx(mu1) Ry(mu2) Rz(mu3) in degrees (|angle| <= 360) and d the distance\n"
                        "of the moving plate from the RCM along the needle axis in mm (0 < d <= 1000).\n"
                        "Each output line is one JSON object:\n"
                        "  {\"legs_mm\":[L1,L2,L3,L4],\"status\":\"ok\",\"tilt_deg\":t,\"condition\":c}\n"
                        "legs_mm is filled even when the pose is refused, to show how far outside it is;\n"
                        "condition is that of the Jacobian with the angle columns divided by the top\n"
                        "radius. Example:\n"
                        "  echo '10 -5 20 80' | needlesteer slave-ik\n\n") +
                kStatusHelp + "\n" + kCommonHelp,
            runSlaveIk}};

const CommandRegistration kSlaveFk{Command{
    "slave-fk", "four slave leg lengths (mm) -> pose, Newton warm-started line to line",
    std::string("usage: needlesteer slave-fk [--config FILE] < legs\n\n"
                "Forward kinematics of the slave by Newton's method. Each input line holds the\n"
                "four leg lengths\n"
                "  L1 L2 L3 L4\n"
                "in mm (0 < L <= 1000). The first line starts from the nominal home pose, each\n"
                "later line from the previous line's solution (as the control loop does); a\n"
                "failed warm start retries from home. Each output line is one JSON object:\n"
                "  {\"mu_deg\":[mu1,mu2,mu3],\"d_mm\":d,\"residual_mm\":r,\"iterations\":n,\n"
                "   \"status\":\"ok\",\"tilt_deg\":t,\"condition\":c}\n"
                "with mu2 in [-90, 90] deg and residual the largest leg-length mismatch left.\n"
                "Round trip:\n"
                "  echo '10 -5 20 80' | needlesteer slave-ik | jq -r '.legs_mm|@tsv' | needlesteer slave-fk\n\n") +
        kStatusHelp + "\n" + kCommonHelp,
    runSlaveFk}};

} // namespace
} // namespace ns::cli
