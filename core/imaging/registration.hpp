#pragma once
// Paired-point rigid registration, image (LPS) -> robot (the slave's base frame): Arun / Umeyama
// least squares without scaling, each fiducial's residual, the fiducial registration error and
// the expected target registration error of Fitzpatrick, West & Maurer (IEEE TMI 17(5), 1998).
// Metres in, metres out.
#include "core/text/result.hpp"

#include <Eigen/Core>
#include <string>
#include <vector>

namespace ns::imaging {

struct RigidTransform {
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
    Eigen::Vector3d translation = Eigen::Vector3d::Zero(); ///< m
    Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return rotation * p + translation; }
    RigidTransform inverse() const { return {rotation.transpose(), -(rotation.transpose() * translation)}; }
};

/// Nearly collinear: the second singular value of the centred fiducials below this fraction of
/// the first (their spread across the best-fit line under 5 % of the spread along it) warns;
/// below kCollinearRefused the rotation about that line is undetermined and is refused.
constexpr double kCollinearWarn = 0.05;
constexpr double kCollinearRefused = 1e-6;

struct Registration {
    RigidTransform imageToRobot;
    std::vector<double> pointErrors; ///< m, |T(image_i) - robot_i| per fiducial
    double fre = 0;                  ///< m, RMS of pointErrors
    double collinearity = 0;         ///< second / first singular value of the centred fiducials
    std::vector<std::string> warnings;
};

/// The rigid transform that best maps `image` onto `robot` (same order, same count). Refused:
/// different counts, fewer than 3 pairs, non-finite points, (nearly exactly) collinear points.
/// Warned: exactly 3 pairs (the minimum: an error in one is not seen in the FRE), nearly collinear.
Result<Registration> registerPaired(const std::vector<Eigen::Vector3d>& image,
                                    const std::vector<Eigen::Vector3d>& robot);

/// As registerPaired when the pairing is unknown (beads found by the detector, in the detector's
/// order): every assignment of the robot points to the image points is tried and the one with the
/// least FRE kept; `pairing[i]` is the robot point paired with image point i. Same counts, 3 to
/// kMaxUnorderedPoints points (8! assignments at most).
constexpr std::size_t kMaxUnorderedPoints = 8;
struct UnorderedRegistration {
    Registration registration;
    std::vector<std::size_t> pairing;
};
Result<UnorderedRegistration> registerUnordered(const std::vector<Eigen::Vector3d>& image,
                                                const std::vector<Eigen::Vector3d>& robot);

/// Expected RMS target registration error (m) at `target` for fiducials `fiducials` (same frame)
/// localised with RMS error `fle` (m, 3-D): TRE^2 = FLE^2 / N (1 + 1/3 sum_k d_k^2 / f_k^2), d_k
/// the target's distance from principal axis k of the fiducials, f_k their RMS distance from it.
double expectedTre(const std::vector<Eigen::Vector3d>& fiducials, const Eigen::Vector3d& target, double fle);

/// Expected FRE (m) for N fiducials with FLE `fle`: sqrt((1 - 2/N)) FLE.
double expectedFre(std::size_t n, double fle);

} // namespace ns::imaging
