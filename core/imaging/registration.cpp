#include "core/imaging/registration.hpp"

#include "core/text/number_text.hpp"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

namespace ns::imaging {

namespace {

Eigen::Matrix3Xd columns(const std::vector<Eigen::Vector3d>& points)
{
    Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(points.size()));
    for (std::size_t n = 0; n < points.size(); ++n)
        m.col(static_cast<Eigen::Index>(n)) = points[n];
    return m;
}

/// Singular values of the centred points (descending).
Eigen::Vector3d spread(const Eigen::Matrix3Xd& m)
{
    const Eigen::Matrix3Xd centred = m.colwise() - m.rowwise().mean();
    return Eigen::JacobiSVD<Eigen::Matrix3Xd>(centred).singularValues();
}

} // namespace

Result<Registration> registerPaired(const std::vector<Eigen::Vector3d>& image,
                                    const std::vector<Eigen::Vector3d>& robot)
{
    if (image.size() != robot.size())
        return Error{"registration", std::to_string(image.size()) + " image points but " +
                                         std::to_string(robot.size()) + " robot points"};
    if (image.size() < 3)
        return Error{"registration",
                     std::to_string(image.size()) + " point pairs: at least 3 non-collinear pairs are needed"};
    for (std::size_t n = 0; n < image.size(); ++n)
        if (!image[n].allFinite() || !robot[n].allFinite())
            return Error{"registration", "point " + std::to_string(n + 1) + " is not finite"};
    const Eigen::Matrix3Xd src = columns(image), dst = columns(robot);
    Registration r;
    const Eigen::Vector3d s = spread(src);
    r.collinearity = s[0] > 0 ? s[1] / s[0] : 0;
    if (r.collinearity < kCollinearRefused)
        return Error{"registration", "the image points are collinear (or coincide): the rotation about their line "
                                     "is undetermined"};
    if (r.collinearity < kCollinearWarn)
        r.warnings.push_back("the fiducials are nearly collinear (spread across their line " +
                             formatDecimal(r.collinearity * 100, 3) + " % of the spread along it, under 5 %)");
    if (image.size() == 3)
        r.warnings.push_back("only 3 fiducials: the minimum; an error in one is not visible in the FRE");
    const Eigen::Matrix4d t = Eigen::umeyama(src, dst, false);
    r.imageToRobot.rotation = t.topLeftCorner<3, 3>();
    r.imageToRobot.translation = t.topRightCorner<3, 1>();
    double sum = 0;
    for (std::size_t n = 0; n < image.size(); ++n) {
        const double e = (r.imageToRobot.apply(image[n]) - robot[n]).norm();
        r.pointErrors.push_back(e);
        sum += e * e;
    }
    r.fre = std::sqrt(sum / static_cast<double>(image.size()));
    return r;
}

Result<UnorderedRegistration> registerUnordered(const std::vector<Eigen::Vector3d>& image,
                                                const std::vector<Eigen::Vector3d>& robot)
{
    if (image.size() != robot.size())
        return Error{"registration", std::to_string(image.size()) + " image points but " +
                                         std::to_string(robot.size()) + " robot points"};
    if (image.size() > kMaxUnorderedPoints)
        return Error{"registration", std::to_string(image.size()) + " points to pair by search: at most " +
                                         std::to_string(kMaxUnorderedPoints) + " (give them in order)"};
    std::vector<std::size_t> order(robot.size());
    for (std::size_t n = 0; n < order.size(); ++n)
        order[n] = n;
    std::optional<UnorderedRegistration> best;
    std::vector<Eigen::Vector3d> permuted(robot.size());
    do {
        for (std::size_t n = 0; n < order.size(); ++n)
            permuted[n] = robot[order[n]];
        auto r = registerPaired(image, permuted);
        if (!r) return r.error(); // every assignment fails alike (count, collinearity, finiteness)
        if (!best || r->fre < best->registration.fre) best = UnorderedRegistration{std::move(*r), order};
    } while (std::next_permutation(order.begin(), order.end()));
    return std::move(*best);
}

double expectedTre(const std::vector<Eigen::Vector3d>& fiducials, const Eigen::Vector3d& target, double fle)
{
    if (fiducials.size() < 3) return std::numeric_limits<double>::infinity();
    const Eigen::Matrix3Xd m = columns(fiducials);
    const Eigen::Vector3d centroid = m.rowwise().mean();
    const Eigen::Matrix3Xd centred = m.colwise() - centroid;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(centred * centred.transpose());
    const auto n = static_cast<double>(fiducials.size());
    double sum = 0;
    for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d axis = eig.eigenvectors().col(k);
        const auto distance2 = [&](const Eigen::Vector3d& p) { return (p - p.dot(axis) * axis).squaredNorm(); };
        double f2 = 0;
        for (Eigen::Index c = 0; c < centred.cols(); ++c)
            f2 += distance2(centred.col(c));
        f2 /= n;
        if (!(f2 > 0)) return std::numeric_limits<double>::infinity();
        sum += distance2(target - centroid) / f2;
    }
    return fle * std::sqrt((1 + sum / 3) / n);
}

double expectedFre(std::size_t n, double fle)
{
    return n > 2 ? fle * std::sqrt(1 - 2.0 / static_cast<double>(n)) : 0;
}

} // namespace ns::imaging
