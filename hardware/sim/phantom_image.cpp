#include "hardware/sim/phantom_image.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <vector>

namespace ns::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;

/// The material's HU at a point (m, robot frame); the densest material wins.
double huAt(const PhantomParams& p, const PhantomHu& hu, const Vec3& x)
{
    const PhantomFeatures& f = p.features;
    for (int n = 0; n < f.beadCount; ++n) {
        const PhantomBead& b = f.beads[static_cast<std::size_t>(n)];
        if ((x - b.centre).squaredNorm() <= b.radius * b.radius) return hu.bead;
    }
    if (!insidePhantom(p, x, 0)) return hu.air;
    if (f.hasVessel && distanceToSegment(x, f.vessel.from, f.vessel.to) <= f.vessel.radius) return hu.vessel;
    if (p.hasTarget && ((x - p.target.centre).array() / p.target.semiAxes.array()).matrix().squaredNorm() <= 1)
        return hu.almond;
    const double depth = p.entryPoint.z() - x.z();
    const bool skin = p.layerCount > 1 && p.layers[0].name == "skin";
    return skin && depth < p.layers[0].thickness ? hu.skin : hu.gelatin;
}

} // namespace

imaging::RigidTransform phantomRobotToImage()
{
    Eigen::Matrix3d axes; // columns: the robot's x, y, z in LPS (L, S, A = -P)
    axes.col(0) = Eigen::Vector3d(1, 0, 0);
    axes.col(1) = Eigen::Vector3d(0, 0, 1);
    axes.col(2) = Eigen::Vector3d(0, -1, 0);
    const Eigen::Matrix3d turn = (Eigen::AngleAxisd(10 * kPi / 180, Eigen::Vector3d::UnitZ()) *
                                  Eigen::AngleAxisd(6 * kPi / 180, Eigen::Vector3d::UnitX()))
                                     .toRotationMatrix();
    return {turn * axes, Eigen::Vector3d(0.035, -0.120, -0.410)};
}

imaging::Volume makePhantomCt(const PhantomParams& p, const PhantomImageOptions& o)
{
    const PhantomFeatures& f = p.features;
    const double depth = p.totalThickness();
    // The block's extent in the robot frame, with the margin, and the voxel grid over it.
    const Vec3 lo = p.entryPoint + Vec3(-f.sizeX / 2 - o.margin, -f.sizeY / 2 - o.margin, -depth - o.margin);
    const Vec3 hi = p.entryPoint + Vec3(f.sizeX / 2 + o.margin, f.sizeY / 2 + o.margin, o.margin);
    const Vec3 step(o.pixelSize, o.pixelSize, o.sliceSpacing);
    imaging::Volume v;
    for (int a = 0; a < 3; ++a)
        v.dims[static_cast<std::size_t>(a)] = static_cast<int>(std::ceil((hi[a] - lo[a]) / step[a])) + 1;
    const imaging::RigidTransform toImage = phantomRobotToImage();
    v.spacing = step;
    v.direction = toImage.rotation;
    v.origin = toImage.apply(lo);
    v.modality = "CT";
    v.voxels.assign(v.voxelCount(), 0);
    GaussianNoise noise(o.noiseHu, o.seed);
    const int ss = std::max(1, o.supersample);
    // Each voxel corner (lo + step * (index - 0.5)) is classified once, shared by the 8 voxels
    // that meet there: two planes of them, below and above the slice (9 classifications per voxel
    // became ~2; under the sanitizers' uninlined Eigen this was the CT's whole cost).
    const int cx = v.dims[0] + 1, cy = v.dims[1] + 1;
    std::vector<double> below(static_cast<std::size_t>(cx) * static_cast<std::size_t>(cy));
    std::vector<double> above(below.size());
    const auto cornerPlane = [&](int k, std::vector<double>& plane) {
        for (int j = 0; j < cy; ++j)
            for (int i = 0; i < cx; ++i)
                plane[static_cast<std::size_t>(j) * cx + i] =
                    huAt(p, o.hu, lo + step.cwiseProduct(Vec3(i - 0.5, j - 0.5, k - 0.5)));
    };
    cornerPlane(0, below);
    for (int k = 0; k < v.dims[2]; ++k) {
        cornerPlane(k + 1, above);
        for (int j = 0; j < v.dims[1]; ++j)
            for (int i = 0; i < v.dims[0]; ++i) {
                const Vec3 centre = lo + step.cwiseProduct(Vec3(i, j, k));
                // A voxel whose 8 corners agree with its centre is taken as uniform.
                const double c0 = huAt(p, o.hu, centre);
                bool uniform = true;
                for (int c = 0; c < 8 && uniform; ++c) {
                    const std::vector<double>& plane = (c & 4) ? above : below;
                    uniform = plane[static_cast<std::size_t>(j + (c & 2 ? 1 : 0)) * cx + i + (c & 1 ? 1 : 0)] == c0;
                }
                double value = c0;
                if (!uniform) {
                    double sum = 0;
                    for (int a = 0; a < ss; ++a)
                        for (int b = 0; b < ss; ++b)
                            for (int c = 0; c < ss; ++c) {
                                const Vec3 sub = (Vec3(a, b, c) + Vec3::Constant(0.5)) / ss - Vec3::Constant(0.5);
                                sum += huAt(p, o.hu, centre + step.cwiseProduct(sub));
                            }
                    value = sum / (ss * ss * ss);
                }
                value = std::clamp(std::round(value + noise.next()), -2048.0, 30000.0);
                v.voxels[v.index(i, j, k)] = static_cast<std::int16_t>(value);
            }
        below.swap(above);
    }
    return v;
}

} // namespace ns::sim
