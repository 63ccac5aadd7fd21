#include "app/cli/registration_file.hpp"

#include "core/text/number_text.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <fstream>
#include <sstream>

namespace ns::cli {
namespace {

Json mmJson(const Eigen::Vector3d& v)
{
    return Json::array({tidy(v.x() * 1e3), tidy(v.y() * 1e3), tidy(v.z() * 1e3)});
}

Eigen::Vector3d readVec(const JsonReader& r, std::string_view key, double scale)
{
    const Json& a = r.array(key, 3);
    Eigen::Vector3d v;
    for (std::size_t i = 0; i < 3; ++i) {
        if (!a[i].is_number() || !std::isfinite(a[i].get<double>()))
            r.fail(std::string(key) + "[" + std::to_string(i) + "]", "expected a finite number");
        v[static_cast<Eigen::Index>(i)] = a[i].get<double>() * scale;
    }
    return v;
}

Eigen::Matrix3d readRotation(const JsonReader& t)
{
    const Json& rows = t.array("rotation", 3);
    Eigen::Matrix3d r;
    for (std::size_t i = 0; i < 3; ++i) {
        if (!rows[i].is_array() || rows[i].size() != 3)
            t.fail("rotation[" + std::to_string(i) + "]", "expected a row of 3 numbers");
        for (std::size_t j = 0; j < 3; ++j) {
            const Json& x = rows[i][j];
            if (!x.is_number() || !std::isfinite(x.get<double>()))
                t.fail("rotation[" + std::to_string(i) + "][" + std::to_string(j) + "]", "expected a finite number");
            r(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = x.get<double>();
        }
    }
    const double off = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (off > 1e-6 || r.determinant() < 0)
        t.fail("rotation", "not a rotation (orthonormal within 1e-6, determinant +1): |R^T R - I| " +
                               formatDecimal(off, 3) + ", det " + formatDecimal(r.determinant(), 6));
    return r;
}

RegistrationFile parse(const Json& root)
{
    const JsonReader top(root, "");
    if (top.string("format") != kRegistrationFormat)
        top.fail("format", std::string("expected \"") + kRegistrationFormat + "\"");
    (void)top.integer("version", kRegistrationVersion, kRegistrationVersion);
    RegistrationFile f;
    const JsonReader t = top.object("image_to_robot");
    f.imageToRobot.rotation = readRotation(t);
    f.imageToRobot.translation = readVec(t, "translation_mm", 1e-3);
    f.fre = top.number("fre_mm", 0, 1e4) * 1e-3;
    if (top.has("fiducials")) {
        const Json& list = top.array("fiducials");
        for (std::size_t n = 0; n < list.size(); ++n) {
            const JsonReader e = top.element("fiducials", n);
            RegistrationFiducial fid;
            fid.label = e.stringOr("label", std::to_string(n + 1));
            fid.image = readVec(e, "image_mm", 1e-3);
            fid.robot = readVec(e, "robot_mm", 1e-3);
            fid.error = e.numberOr("error_mm", 0, 0, 1e4) * 1e-3;
            f.fiducials.push_back(fid);
        }
    }
    if (top.has("warnings"))
        for (const Json& w : top.array("warnings"))
            if (w.is_string()) f.warnings.push_back(w.get<std::string>());
    return f;
}

} // namespace

Json registrationJson(const RegistrationFile& r, double collinearity)
{
    Json rows = Json::array();
    for (int i = 0; i < 3; ++i)
        rows.push_back({tidy(r.imageToRobot.rotation(i, 0)), tidy(r.imageToRobot.rotation(i, 1)),
                        tidy(r.imageToRobot.rotation(i, 2))});
    Json fids = Json::array();
    for (const auto& f : r.fiducials)
        fids.push_back({{"label", f.label},
                        {"image_mm", mmJson(f.image)},
                        {"robot_mm", mmJson(f.robot)},
                        {"error_mm", tidy(f.error * 1e3)}});
    return {{"format", kRegistrationFormat},
            {"version", kRegistrationVersion},
            {"image_to_robot", {{"rotation", rows}, {"translation_mm", mmJson(r.imageToRobot.translation)}}},
            {"fre_mm", tidy(r.fre * 1e3)},
            {"collinearity", tidy(collinearity)},
            {"warnings", r.warnings},
            {"fiducials", fids}};
}

Result<RegistrationFile> readRegistrationFile(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in) return Error{path, "cannot be read"};
    std::ostringstream text;
    text << in.rdbuf();
    const Result<Json> root = parseJsonText(text.str(), path);
    if (!root) return Error{path, root.error().message()};
    Result<RegistrationFile> f = configResult([&] { return parse(*root); }); // JsonReader's errors end here
    if (!f) return Error{path, f.error().message()};
    // tidy's 12 digits leave the rotation orthonormal to ~1e-12: re-orthonormalise it.
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(f->imageToRobot.rotation, Eigen::ComputeFullU | Eigen::ComputeFullV);
    f->imageToRobot.rotation = svd.matrixU() * svd.matrixV().transpose();
    return f;
}

double registrationTre(const RegistrationFile& r, const Eigen::Vector3d& targetRobot)
{
    const std::size_t n = r.fiducials.size();
    if (n < 3) return -1;
    std::vector<Eigen::Vector3d> robot;
    for (const auto& f : r.fiducials)
        robot.push_back(f.robot);
    const double fle = r.fre / std::sqrt(1.0 - 2.0 / static_cast<double>(n));
    return imaging::expectedTre(robot, targetRobot, fle);
}

} // namespace ns::cli
