// `needlesteer master-fk` and `master-ik`: the master's kinematics on numeric input lines (degrees).
#include "app/cli/cli_common.hpp"
#include "app/cli/cli_numbers.hpp"
#include "app/cli/master_fk_line.hpp"
#include "core/kinematics/master_kinematics.hpp"

#include <cmath>

namespace ns::cli {
namespace {

MasterGeometry loadMasterGeometry(const Options& options)
{
    const Json config = valueOrRefuse(loadConfigJson(options));
    const JsonReader root(config, "");
    return sectionOrRefuse([&] { return MasterGeometry::fromJson(root.object("master")); });
}

void refusePositional(const Options& options)
{
    if (!options.positional.empty()) throw UsageError("unexpected argument '" + options.positional.front() + "'");
}

Json degrees(const Eigen::Ref<const Eigen::VectorXd>& v)
{
    Json a = Json::array();
    for (Eigen::Index i = 0; i < v.size(); ++i)
        a.push_back(tidy(rad2deg(v[i])));
    return a;
}

int runMasterFk(CommandContext& ctx)
{
    const Options options = parseOptions(ctx.args, {"--config", "--chains"}, {});
    refusePositional(options);
    MasterFkOptions fk;
    if (auto chains = options.value("--chains")) {
        if (*chains == "3") {
            fk.chains = MasterFkChains::Three;
        } else if (*chains == "4") {
            fk.chains = MasterFkChains::Four;
        } else {
            throw UsageError("--chains must be 3 or 4, got '" + *chains + "'");
        }
    }
    MasterFkLines lines(loadMasterGeometry(options), fk);
    const int rc = forEachLine(ctx, "master-fk",
                               [&](std::string_view line, std::size_t, std::string& out) { lines.run(line, out); });
    if (rc != kExitOk) return rc;
    return lines.allConverged() ? kExitOk : kExitRefused;
}

int runMasterIk(CommandContext& ctx)
{
    const Options options = parseOptions(ctx.args, {"--config"}, {});
    refusePositional(options);
    const MasterGeometry geometry = loadMasterGeometry(options);
    const MasterConstants constants = MasterConstants::from(geometry);
    const std::vector<std::string> names = {"mu1_deg", "mu2_deg", "mu3_deg"};
    bool allReachable = true;
    const int rc = forEachNumberLine(ctx, "master-ik", names, 3, [&](const std::vector<double>& v, std::size_t) {
        checkAngles(v, names);
        const MasterInverseResult r = solveMasterInverse(constants, Vec3(deg2rad(v[0]), deg2rad(v[1]), deg2rad(v[2])));
        Json out;
        if (r.status == MasterIkStatus::Ok) {
            out["phi_deg"] = degrees(r.phi);
            out["status"] = toString(r.status);
            return out;
        }
        allReachable = false;
        out["status"] = toString(r.status);
        if (r.failedChain >= 0) {
            const int chain = r.failedChain + 1;
            out["chain"] = chain;
            out["reason"] = "chain " + std::to_string(chain) +
                            " cannot reach this orientation: its S3 axis is outside the cone "
                            "|alpha12 - alpha23| <= angle(S1, S3) <= alpha12 + alpha23 (|C| > s12*rho)";
        }
        return out;
    });
    if (rc != kExitOk) return rc;
    return allReachable ? kExitOk : kExitRefused;
}

const CommandRegistration kMasterFk{Command{"master-fk",
                                            "master forward kinematics: joint angles -> platform orientation",
                                            R"(usage: needlesteer master-fk [--config FILE] [--chains 3|4]

Forward kinematics of the master (a spherical parallel mechanism with four redundantly actuated
chains, KINEMATICS.md): from the four actuated base-joint angles phi1 to the platform orientation.

Input: one case per line on standard input, numbers separated by blanks or commas, '#' starts a
comment line:
    phi1 phi2 phi3 phi4 [mu1 mu2 mu3]
  phi1..phi4  actuated joint angles of chains 1..4, deg (joint angles, not raw encoder readings)
  mu1..mu3    optional initial guess: x-y-z Euler angles of the platform, deg
Every angle must lie in [-360, 360] deg.

Without a guess a line is warm-started from the previous lines' solutions (linear prediction from
the last two, as the 1 kHz loop does). The first line, and any line on which tracking fails,
starts cold (Gauss-Newton from home, then continuation from home along the joint path). A line
with a guess starts from it alone (no fallback) and becomes the start of the following lines.

Output: one JSON object per line:
  mu_deg                [mu1, mu2, mu3], x-y-z Euler angles, deg (mu2 in [-90, 90])
  residual              redundant-chain inconsistency, rad: RMS over the four chains of the
                        joint-angle mismatch (g_m / dg_m/dphi1); ~1e-15 for a consistent set
  iterations            Newton / Gauss-Newton iterations spent (all attempts)
  status                converged | not-converged | near-singular | branch-mismatch | invalid-input
  tilt_deg              angle between the platform axis R z and z
  condition             condition number of the mechanism Jacobian used (null if singular)
  encoder_inconsistent  residual above the fault threshold (0.05 deg): an encoder disagrees with
                        the others (which one cannot be told with a single redundant chain)

Options:
  --config FILE   rig configuration (default: the shipped default-rig.json); uses its "master"
  --chains 3|4    solve on chains 1-3 (square Newton; chain 4 only checks) or on all four
                  (Gauss-Newton, least squares; default)

Exit status: 0 every line converged, 1 some line did not (its status says why), 2 usage error
or malformed input (the message names the line and the field).

Example:
  echo "10.04 169.96 10.04 169.96" | needlesteer master-fk
)",
                                            runMasterFk}};

const CommandRegistration kMasterIk{Command{"master-ik",
                                            "master inverse kinematics: platform orientation -> joint angles",
                                            R"(usage: needlesteer master-ik [--config FILE]

Inverse kinematics of the master, in closed form per chain: from the platform orientation to the
four actuated base-joint angles phi1, each on its chain's configured assembly branch ("elbow").

Input: one case per line on standard input, numbers separated by blanks or commas, '#' starts a
comment line:
    mu1 mu2 mu3
  x-y-z Euler angles of the platform (R = Rx(mu1) Ry(mu2) Rz(mu3)), deg, each in [-360, 360].

Output: one JSON object per line:
  {"phi_deg": [phi1, phi2, phi3, phi4], "status": "ok"}      angles in [-180, 180) deg
  {"status": "unreachable", "chain": N, "reason": "..."}     chain N (1..4, the first that fails)
                                                             cannot close at this orientation

Options:
  --config FILE   rig configuration (default: the shipped default-rig.json); uses its "master"

Exit status: 0 every line reachable, 1 some line unreachable, 2 usage error or malformed input
(the message names the line and the field).

Example:
  echo "0 0 0" | needlesteer master-ik     # home: phi = 10.04, 169.96, 10.04, 169.96 deg
)",
                                            runMasterIk}};

} // namespace
} // namespace ns::cli
