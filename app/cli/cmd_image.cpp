// Image guidance on the command line (issue 12): `image info`, `image beads`, `phantom-image`,
// `register`. Millimetres and LPS patient coordinates on this interface; metres inside.
#include "app/cli/cli_common.hpp"
#include "app/cli/cli_options.hpp"
#include "app/cli/registration_file.hpp"
#include "core/imaging/bead_detector.hpp"
#include "core/imaging/dicom_series.hpp"
#include "core/imaging/nrrd_io.hpp"
#include "core/imaging/point_file.hpp"
#include "core/imaging/registration.hpp"
#include "core/imaging/volume_io.hpp"
#include "core/text/number_text.hpp"
#include "hardware/sim/phantom_image.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <ostream>

namespace ns::cli {
namespace {

using imaging::Volume;

Json vecMm(const Eigen::Vector3d& v)
{
    return Json::array({tidy(v.x() * 1e3), tidy(v.y() * 1e3), tidy(v.z() * 1e3)});
}
Json vec(const Eigen::Vector3d& v)
{
    return Json::array({tidy(v.x()), tidy(v.y()), tidy(v.z())});
}
/// `v` with `decimals` digits after the point; what rounds to zero is "0.000", never "-0.000".
std::string fixed(double v, int decimals)
{
    const double unit = std::pow(10.0, -decimals);
    return formatFixed(std::abs(v) < unit / 2 ? 0.0 : v, decimals);
}
std::string text3(const Eigen::Vector3d& v, double scale, int decimals = 4)
{
    return fixed(v.x() * scale, decimals) + " " + fixed(v.y() * scale, decimals) + " " + fixed(v.z() * scale, decimals);
}

Json rotationJson(const Eigen::Matrix3d& r)
{
    Json rows = Json::array();
    for (int i = 0; i < 3; ++i)
        rows.push_back(vec(r.row(i).transpose()));
    return rows;
}

Json infoJson(const std::string& path, const Volume& v)
{
    const auto range = v.valueRange();
    return {
        {"path", path},
        {"dimensions", {v.dims[0], v.dims[1], v.dims[2]}},
        {"spacing_mm", vecMm(v.spacing)},
        {"origin_mm", vecMm(v.origin)},
        {"direction", {{"i", vec(v.direction.col(0))}, {"j", vec(v.direction.col(1))}, {"k", vec(v.direction.col(2))}}},
        {"value_range", {range.min, range.max}},
        {"modality", v.modality},
        {"patient_orientation", v.patientOrientation()}};
}

void printInfo(std::ostream& out, const std::string& path, const Volume& v)
{
    const auto range = v.valueRange();
    out << "volume: " << path << "\n"
        << "dimensions: " << v.dims[0] << " x " << v.dims[1] << " x " << v.dims[2] << "\n"
        << "spacing (mm): " << text3(v.spacing, 1e3) << "\n"
        << "origin (mm, LPS): " << text3(v.origin, 1e3) << "\n"
        << "direction i: " << text3(v.direction.col(0), 1, 6) << "\n"
        << "direction j: " << text3(v.direction.col(1), 1, 6) << "\n"
        << "direction k: " << text3(v.direction.col(2), 1, 6) << "\n"
        << "value range: " << range.min << " .. " << range.max << "\n"
        << "modality: " << v.modality << "\n"
        << "patient orientation: " << v.patientOrientation() << "\n";
}

Volume loadOrThrow(const std::string& path, CommandContext& ctx, int& rc)
{
    auto v = imaging::readVolume(path);
    if (!v) {
        ctx.err << "needlesteer image: " << v.error().message() << "\n";
        rc = kExitRefused;
        return {};
    }
    return std::move(*v);
}

int runBeads(CommandContext& ctx, const Options& o)
{
    imaging::BeadDetectorOptions bo;
    if (auto t = numberOption(o, "--threshold", -32768, 32767)) bo.threshold = static_cast<std::int16_t>(*t);
    if (auto m = unsignedOption(o, "--min-voxels", 1, 1000000)) bo.minVoxels = static_cast<int>(*m);
    int rc = kExitOk;
    const Volume v = loadOrThrow(o.positional[1], ctx, rc);
    if (rc != kExitOk) return rc;
    const auto beads = imaging::detectBeads(v, bo);
    if (o.has("--json")) {
        Json list = Json::array();
        for (const auto& b : beads)
            list.push_back({{"lps_mm", vecMm(b.centroidLps)},
                            {"ijk", vec(b.centroidIjk)},
                            {"voxels", b.voxels},
                            {"peak", b.peak}});
        ctx.out << Json{{"path", o.positional[1]}, {"threshold", bo.threshold}, {"beads", list}}.dump() << "\n";
    } else {
        std::vector<imaging::LabelledPoint> points;
        for (std::size_t n = 0; n < beads.size(); ++n)
            points.push_back({"bead" + std::to_string(n + 1), beads[n].centroidLps});
        ctx.out << imaging::formatPoints(points, "beads of " + o.positional[1] + " (LPS, threshold " +
                                                     std::to_string(bo.threshold) + ")");
    }
    return beads.empty() ? kExitRefused : kExitOk;
}

int runImage(CommandContext& ctx)
{
    const Options o = parseOptions(ctx.args, {"--threshold", "--min-voxels"}, {"--json"});
    if (o.positional.size() != 2 || (o.positional[0] != "info" && o.positional[0] != "beads"))
        throw UsageError("usage: image info PATH [--json] | image beads PATH [--threshold HU] "
                         "[--min-voxels N] [--json]");
    if (o.positional[0] == "beads") return runBeads(ctx, o);
    int rc = kExitOk;
    const Volume v = loadOrThrow(o.positional[1], ctx, rc);
    if (rc != kExitOk) return rc;
    if (o.has("--json"))
        ctx.out << infoJson(o.positional[1], v).dump() << "\n";
    else
        printInfo(ctx.out, o.positional[1], v);
    return kExitOk;
}

const CommandRegistration kImage(Command{
    "image", "volume information (NRRD, MetaImage, DICOM) and its fiducial beads",
    "usage: needlesteer image info PATH [--json]\n"
    "       needlesteer image beads PATH [--threshold HU] [--min-voxels N] [--json]\n\n"
    "PATH: a DICOM series folder, .nrrd, .nhdr, .mha or .mhd. `info` prints dimensions, spacing\n"
    "(mm), origin (mm, LPS), direction cosines (the i, j, k axes in LPS), value range, modality\n"
    "and patient orientation (where i, j, k point: \"LPS\", \"RAS\", ...). `beads` finds the\n"
    "radio-opaque beads (voxels >= --threshold, default 1500, 26-connected, at least "
    "--min-voxels,\n"
    "default 4) and prints their centroids as a points file (LABEL X Y Z, mm, LPS) for "
    "`register`.\n"
    "Exit: 0 ok, 1 the volume was refused (the message names the file and why) or no bead found,\n"
    "2 usage.\n",
    runImage});

// ---------------------------------------------------------------------------------------------

void writeText(const std::filesystem::path& path, const std::string& text)
{
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f << text;
    if (!f) throw InputRefused(Error{"", "cannot write " + path.string()}); // main: "needlesteer CMD: ...", exit 2
}

Json truthJson(const sim::PhantomParams& p, const imaging::RigidTransform& robotToImage)
{
    const imaging::RigidTransform toRobot = robotToImage.inverse();
    Json beads = Json::array();
    for (int n = 0; n < p.features.beadCount; ++n) {
        const auto& b = p.features.beads[static_cast<std::size_t>(n)];
        beads.push_back({{"robot_mm", vecMm(b.centre)},
                         {"lps_mm", vecMm(robotToImage.apply(b.centre))},
                         {"radius_mm", tidy(b.radius * 1e3)}});
    }
    Json j = {{"image_to_robot",
               {{"rotation", rotationJson(toRobot.rotation)}, {"translation_mm", vecMm(toRobot.translation)}}},
              {"beads", beads}};
    if (p.hasTarget)
        j["target"] = {{"robot_mm", vecMm(p.target.centre)}, {"lps_mm", vecMm(robotToImage.apply(p.target.centre))}};
    if (p.features.hasVessel) {
        const auto& v = p.features.vessel;
        j["vessel"] = {
            {"from_robot_mm", vecMm(v.from)}, {"to_robot_mm", vecMm(v.to)}, {"radius_mm", tidy(v.radius * 1e3)}};
    }
    return j;
}

int runPhantomImage(CommandContext& ctx)
{
    const Options o = parseOptions(ctx.args, {"--out", "--format", "--config", "--seed"}, {});
    if (!o.positional.empty() || !o.value("--out"))
        throw UsageError("usage: phantom-image --out DIR [--format nrrd|dicom] [--config FILE] [--seed N]");
    const std::string format = o.value("--format").value_or("nrrd");
    if (format != "nrrd" && format != "dicom") throw UsageError("--format: '" + format + "' is neither nrrd nor dicom");
    const Json config = valueOrRefuse(loadConfigJson(o));
    const sim::PhantomParams phantom =
        sectionOrRefuse([&] { return sim::PhantomParams::fromJson(JsonReader(config, "").object("phantom")); });
    if (phantom.features.beadCount == 0) {
        ctx.err << "needlesteer phantom-image: the configuration's phantom has no fiducial beads "
                   "(phantom.beads)\n";
        return kExitRefused;
    }
    sim::PhantomImageOptions io;
    if (auto s = unsignedOption(o, "--seed", 0, std::numeric_limits<std::uint64_t>::max())) io.seed = *s;
    const Volume ct = sim::makePhantomCt(phantom, io);
    const std::filesystem::path dir(*o.value("--out"));
    std::filesystem::create_directories(dir);
    const std::filesystem::path image = format == "nrrd" ? dir / "phantom_ct.nrrd" : dir / "phantom_ct";
    const Status written =
        format == "nrrd" ? imaging::writeNrrd(ct, image.string()) : imaging::writeDicomSeries(ct, image.string());
    if (!written) {
        ctx.err << "needlesteer phantom-image: " << written.error().message() << "\n";
        return kExitRefused;
    }
    const imaging::RigidTransform toImage = sim::phantomRobotToImage();
    std::vector<imaging::LabelledPoint> robot;
    for (int n = 0; n < phantom.features.beadCount; ++n)
        robot.push_back({"bead" + std::to_string(n + 1), phantom.features.beads[static_cast<std::size_t>(n)].centre});
    writeText(dir / "beads_robot.txt", imaging::formatPoints(robot, "the phantom's beads in the robot frame"));
    writeText(dir / "phantom_truth.json", truthJson(phantom, toImage).dump(2) + "\n");
    ctx.out << Json{{"image", image.string()},
                    {"format", format},
                    {"dimensions", {ct.dims[0], ct.dims[1], ct.dims[2]}},
                    {"beads_robot", (dir / "beads_robot.txt").string()},
                    {"truth", (dir / "phantom_truth.json").string()}}
                   .dump()
            << "\n";
    return kExitOk;
}

const CommandRegistration kPhantomImage(Command{
    "phantom-image", "synthetic CT of the simulated phantom (NRRD or DICOM)",
    "usage: needlesteer phantom-image --out DIR [--format nrrd|dicom] [--config FILE] [--seed "
    "N]\n\n"
    "Writes a CT of the configuration's phantom (air -1000 HU, skin +40, gelatin +30, the almond\n"
    "+70, the vessel +250, the fiducial beads +2500, Gaussian noise 12 HU RMS seeded by --seed;\n"
    "0.5 x 0.5 mm pixels, 1 mm slices) in an image frame rotated and offset from the robot's:\n"
    "DIR/phantom_ct.nrrd or the series DIR/phantom_ct/ (one CT file per slice), the beads' robot\n"
    "positions DIR/beads_robot.txt (a points file for `register`) and the truth\n"
    "DIR/phantom_truth.json (image_to_robot, beads, target, vessel). Prints {\"image\", "
    "\"format\",\n"
    "\"dimensions\", \"beads_robot\", \"truth\"}. Exit: 0 written, 1 refused, 2 usage.\n",
    runPhantomImage});

// ---------------------------------------------------------------------------------------------

std::vector<Eigen::Vector3d> pointsOrRefuse(const std::string& option, const Options& o,
                                            std::vector<imaging::LabelledPoint>& labelled)
{
    auto points = imaging::readPointFile(*o.value(option));
    if (!points) throw InputRefused(Error{option, points.error().message()}); // "OPTION: FILE: line N: ...", exit 2
    labelled = std::move(*points);
    std::vector<Eigen::Vector3d> out;
    for (const auto& p : labelled)
        out.push_back(p.position);
    return out;
}

void printRegistration(std::ostream& out, const imaging::Registration& r, const std::vector<std::string>& labels)
{
    out << "rotation (image -> robot):\n";
    for (int i = 0; i < 3; ++i)
        out << "  " << text3(r.imageToRobot.rotation.row(i).transpose(), 1, 6) << "\n";
    out << "translation (mm): " << text3(r.imageToRobot.translation, 1e3, 3) << "\n";
    for (std::size_t n = 0; n < r.pointErrors.size(); ++n)
        out << "error " << labels[n] << " (mm): " << fixed(r.pointErrors[n] * 1e3, 3) << "\n";
    out << "FRE (mm, RMS): " << fixed(r.fre * 1e3, 3) << "\n";
    for (const auto& w : r.warnings)
        out << "warning: " << w << "\n";
}

int runRegister(CommandContext& ctx)
{
    const Options o = parseOptions(ctx.args, {"--image-points", "--robot-points", "--out"}, {"--json", "--match"});
    if (!o.positional.empty() || !o.value("--image-points") || !o.value("--robot-points"))
        throw UsageError("usage: register --image-points FILE --robot-points FILE [--match] [--out FILE] [--json]");
    std::vector<imaging::LabelledPoint> imageLabelled, robotLabelled;
    const auto image = pointsOrRefuse("--image-points", o, imageLabelled);
    const auto robot = pointsOrRefuse("--robot-points", o, robotLabelled);
    std::vector<std::size_t> pairing(robot.size());
    for (std::size_t n = 0; n < pairing.size(); ++n)
        pairing[n] = n;
    Result<imaging::Registration> r = Error{};
    if (o.has("--match")) {
        auto u = imaging::registerUnordered(image, robot);
        if (u) pairing = u->pairing;
        r = u ? Result<imaging::Registration>(u->registration) : Result<imaging::Registration>(u.error());
    } else {
        r = imaging::registerPaired(image, robot);
    }
    if (!r) {
        ctx.err << "needlesteer register: " << r.error().message() << "\n";
        return kExitRefused;
    }
    std::vector<std::string> labels;
    Json points = Json::array();
    RegistrationFile file{r->imageToRobot, r->fre, {}, r->warnings};
    for (std::size_t n = 0; n < image.size(); ++n) {
        const std::string a = imageLabelled[n].label.empty() ? std::to_string(n + 1) : imageLabelled[n].label;
        const std::string& b = robotLabelled[pairing[n]].label;
        labels.push_back(b.empty() || b == a ? a : a + "/" + b);
        points.push_back({{"image", a},
                          {"robot", b.empty() ? std::to_string(pairing[n] + 1) : b},
                          {"error_mm", tidy(r->pointErrors[n] * 1e3)}});
        file.fiducials.push_back({labels.back(), image[n], robot[pairing[n]], r->pointErrors[n]});
    }
    if (auto out = o.value("--out")) writeText(*out, registrationJson(file, r->collinearity).dump(2) + "\n");
    if (!o.has("--json")) {
        printRegistration(ctx.out, *r, labels);
        return kExitOk;
    }
    ctx.out << Json{{"points", points},
                    {"rotation", rotationJson(r->imageToRobot.rotation)},
                    {"translation_mm", vecMm(r->imageToRobot.translation)},
                    {"fre_mm", tidy(r->fre * 1e3)},
                    {"collinearity", tidy(r->collinearity)},
                    {"warnings", r->warnings}}
                   .dump()
            << "\n";
    return kExitOk;
}

const CommandRegistration kRegister(Command{
    "register", "rigid image -> robot registration from paired points",
    "usage: needlesteer register --image-points FILE --robot-points FILE [--match] [--out FILE] [--json]\n\n"
    "Points files: one point a line, \"[LABEL] X Y Z\" in mm (blanks or commas between fields,\n"
    "'.' decimals, '#' comments); the image file in LPS, the robot file in the slave's base "
    "frame,\n"
    "paired line by line, or with --match by the assignment with the least FRE (up to 8 points;\n"
    "for the beads `image beads` finds). Prints the rigid transform image -> robot (Umeyama, no\n"
    "scaling), each point's error, the FRE (RMS) and the warnings (only 3 points; nearly "
    "collinear:\n"
    "the spread across their line under 5 % of the spread along it). JSON: {\"points\": "
    "[{\"image\",\n"
    "\"robot\", \"error_mm\"}], \"rotation\" (rows), \"translation_mm\", \"fre_mm\", "
    "\"collinearity\",\n"
    "\"warnings\"}. --out FILE also writes the registration file that `plan` reads (JSON, mm:\n"
    "{\"format\": \"needlesteer-registration\", \"version\": 1, \"image_to_robot\": {\"rotation\",\n"
    "\"translation_mm\"}, \"fre_mm\", \"collinearity\", \"warnings\", \"fiducials\": [{\"label\", \"image_mm\",\n"
    "\"robot_mm\", \"error_mm\"}]}). Exit: 0 registered, 1 refused (fewer than 3 pairs, counts differ,\n"
    "collinear), 2 usage or an unreadable points file.\n",
    runRegister});

} // namespace
} // namespace ns::cli
