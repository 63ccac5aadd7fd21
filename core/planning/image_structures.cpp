#include "core/planning/image_structures.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace ns::planning {
namespace {

using imaging::Volume;
using Component = std::vector<std::size_t>; ///< voxel indices

/// The 26-connected components of `mask` with at least minVoxels voxels.
std::vector<Component> components(const Volume& v, const std::vector<std::uint8_t>& mask, int minVoxels)
{
    std::vector<Component> out;
    std::vector<std::uint8_t> seen(mask.size(), 0);
    std::vector<std::array<int, 3>> stack;
    for (int k = 0; k < v.dims[2]; ++k)
        for (int j = 0; j < v.dims[1]; ++j)
            for (int i = 0; i < v.dims[0]; ++i) {
                const std::size_t n0 = v.index(i, j, k);
                if (!mask[n0] || seen[n0]) continue;
                Component c;
                seen[n0] = 1;
                stack.assign(1, {i, j, k});
                while (!stack.empty()) {
                    const auto [a, b, e] = stack.back();
                    stack.pop_back();
                    c.push_back(v.index(a, b, e));
                    for (int dk = -1; dk <= 1; ++dk)
                        for (int dj = -1; dj <= 1; ++dj)
                            for (int di = -1; di <= 1; ++di) {
                                if (!v.contains(a + di, b + dj, e + dk)) continue;
                                const std::size_t n = v.index(a + di, b + dj, e + dk);
                                if (!mask[n] || seen[n]) continue;
                                seen[n] = 1;
                                stack.push_back({a + di, b + dj, e + dk});
                            }
                }
                if (static_cast<int>(c.size()) >= minVoxels) out.push_back(std::move(c));
            }
    return out;
}

Eigen::Vector3d ijkOf(const Volume& v, std::size_t n)
{
    const auto ni = static_cast<std::size_t>(v.dims[0]), nj = static_cast<std::size_t>(v.dims[1]);
    return Eigen::Vector3d(static_cast<double>(n % ni), static_cast<double>((n / ni) % nj),
                           static_cast<double>(n / (ni * nj)));
}

Eigen::Vector3d centroidIjk(const Volume& v, const Component& c)
{
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (std::size_t n : c)
        sum += ijkOf(v, n);
    return sum / static_cast<double>(c.size());
}

/// A component's line fit in LPS (m): centroid, unit axis, elongation, and the capsule.
struct LineFit {
    Eigen::Vector3d centroid, axis;
    double elongation = 0;
};

LineFit fitLine(const Volume& v, const Component& c)
{
    LineFit f;
    f.centroid = v.ijkToLps(centroidIjk(v, c));
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (std::size_t n : c) {
        const Eigen::Vector3d d = v.ijkToLps(ijkOf(v, n)) - f.centroid;
        cov += d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov / static_cast<double>(c.size()));
    const Eigen::Vector3d ev = eig.eigenvalues(); // ascending
    f.axis = eig.eigenvectors().col(2);
    f.elongation = ev[1] > 0 ? std::sqrt(ev[2] / ev[1]) : std::numeric_limits<double>::infinity();
    return f;
}

Capsule capsuleOf(const Volume& v, const Component& c, const LineFit& f)
{
    std::vector<double> along;
    along.reserve(c.size());
    for (std::size_t n : c)
        along.push_back((v.ijkToLps(ijkOf(v, n)) - f.centroid).dot(f.axis));
    const auto [lo, hi] = std::minmax_element(along.begin(), along.end());
    const double mid = 0.5 * (*lo + *hi), half = 0.3 * (*hi - *lo);
    const auto inMiddle =
        std::count_if(along.begin(), along.end(), [&](double a) { return std::abs(a - mid) <= half; });
    const double voxelVolume = v.spacing.prod();
    const double radius = half > 0 ? std::sqrt(static_cast<double>(inMiddle) * voxelVolume / (kPi * 2 * half)) : 0;
    Capsule cap;
    cap.name = "vessel";
    cap.radius = radius;
    cap.from = f.centroid + (*lo + radius) * f.axis;
    cap.to = f.centroid + (*hi - radius) * f.axis;
    return cap;
}

std::string band(std::int16_t lo, std::int16_t hi)
{
    return "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
}

/// The target's band on the 3x3x3 mean, excluding the neighbourhoods of brighter voxels.
std::vector<std::uint8_t> targetMask(const Volume& v, const TargetSearch& s)
{
    std::vector<std::uint8_t> mask(v.voxels.size(), 0);
    for (int k = 0; k < v.dims[2]; ++k)
        for (int j = 0; j < v.dims[1]; ++j)
            for (int i = 0; i < v.dims[0]; ++i) {
                double sum = 0;
                int count = 0;
                bool bright = false;
                for (int dk = -1; dk <= 1 && !bright; ++dk)
                    for (int dj = -1; dj <= 1; ++dj)
                        for (int di = -1; di <= 1; ++di) {
                            if (!v.contains(i + di, j + dj, k + dk)) continue;
                            const std::int16_t x = v.at(i + di, j + dj, k + dk);
                            bright = bright || x > s.upper;
                            sum += x;
                            ++count;
                        }
                const double mean = sum / count;
                mask[v.index(i, j, k)] = !bright && mean >= s.lower && mean <= s.upper;
            }
    return mask;
}

} // namespace

Result<FoundVessel> segmentVessel(const Volume& v, const VesselSearch& s)
{
    std::vector<std::uint8_t> mask(v.voxels.size());
    for (std::size_t n = 0; n < mask.size(); ++n)
        mask[n] = v.voxels[n] >= s.lower && v.voxels[n] <= s.upper;
    const std::vector<Component> comps = components(v, mask, s.minVoxels);
    const Component* best = nullptr;
    LineFit bestFit;
    for (const Component& c : comps) {
        if (best && c.size() <= best->size()) continue;
        const LineFit f = fitLine(v, c);
        if (f.elongation < s.minElongation) continue;
        best = &c;
        bestFit = f;
    }
    if (!best)
        return Error{"vessel", "no elongated structure (a vessel) in the band " + band(s.lower, s.upper) +
                                   " of at least " + std::to_string(s.minVoxels) + " voxels"};
    FoundVessel out;
    out.capsule = capsuleOf(v, *best, bestFit);
    out.voxels = static_cast<int>(best->size());
    out.elongation = bestFit.elongation;
    return out;
}

Result<FoundTarget> findTarget(const Volume& v, const TargetSearch& s)
{
    const std::vector<Component> comps = components(v, targetMask(v, s), s.minVoxels);
    const Eigen::Vector3d centre =
        s.seedIjk.value_or(0.5 * Eigen::Vector3d(v.dims[0] - 1, v.dims[1] - 1, v.dims[2] - 1));
    const Component* best = nullptr;
    double bestDistance = std::numeric_limits<double>::infinity();
    for (const Component& c : comps) {
        // A seed inside a component picks it; else the nearest centroid (in mm, not voxels).
        const Eigen::Vector3d ijk = centroidIjk(v, c);
        double d = (v.ijkToLps(ijk) - v.ijkToLps(centre)).norm();
        if (s.seedIjk) {
            const Eigen::Vector3d r = s.seedIjk->array().round();
            const int i = static_cast<int>(r.x()), j = static_cast<int>(r.y()), k = static_cast<int>(r.z());
            if (v.contains(i, j, k) && std::find(c.begin(), c.end(), v.index(i, j, k)) != c.end()) d = -1;
        }
        if (d < bestDistance) {
            bestDistance = d;
            best = &c;
        }
    }
    if (!best)
        return Error{"target", "none in the band " + band(s.lower, s.upper) + " (3x3x3 mean) of at least " +
                                   std::to_string(s.minVoxels) + " voxels"};
    FoundTarget t;
    t.centroidIjk = centroidIjk(v, *best);
    t.centroidLps = v.ijkToLps(t.centroidIjk);
    t.voxels = static_cast<int>(best->size());
    return t;
}

Capsule capsuleInRobot(const Capsule& lps, const imaging::RigidTransform& imageToRobot, std::string name)
{
    return {std::move(name), imageToRobot.apply(lps.from), imageToRobot.apply(lps.to), lps.radius};
}

OperatorCommand loopStructureCommand(const Capsule& robot, const Vec3& entryRobot)
{
    return setStructureCommand(robot.from - entryRobot, robot.to - entryRobot, robot.radius);
}

} // namespace ns::planning
