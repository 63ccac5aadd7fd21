#include "hardware/sim/phantom_image.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <vector>

namespace ns::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;

/// The phantom's materials, classified point by point (m, robot frame; the densest material
/// wins). Scalars, not Eigen expressions: this runs ~10^7 times per CT, and the sanitizer builds
/// do not inline Eigen's small functions (a 3-vector difference's squaredNorm was ~20 calls).
class Materials {
public:
    Materials(const PhantomParams& p, const PhantomHu& hu) : p_(p), hu_(hu)
    {
        const PhantomFeatures& f = p.features;
        // insidePhantom(p, x, 0): within the lateral size, between the surface and the bottom.
        halfX_ = f.sizeX / 2;
        halfY_ = f.sizeY / 2;
        thickness_ = p.totalThickness();
        skin_ = p.layerCount > 1 && p.layers[0].name == "skin";
        for (int a = 0; a < 3; ++a) { // the vessel's bounding box: no distance computed outside it
            vesselLo_[a] = std::min(f.vessel.from[a], f.vessel.to[a]) - f.vessel.radius;
            vesselHi_[a] = std::max(f.vessel.from[a], f.vessel.to[a]) + f.vessel.radius;
        }
    }

    double at(double x, double y, double z) const
    {
        const PhantomFeatures& f = p_.features;
        const auto sq = [](double v) { return v * v; };
        for (int n = 0; n < f.beadCount; ++n) {
            const PhantomBead& b = f.beads[static_cast<std::size_t>(n)];
            if (sq(x - b.centre[0]) + sq(y - b.centre[1]) + sq(z - b.centre[2]) <= b.radius * b.radius) return hu_.bead;
        }
        const double dx = x - p_.entryPoint[0], dy = y - p_.entryPoint[1], dz = z - p_.entryPoint[2];
        if (!(std::abs(dx) <= halfX_ && std::abs(dy) <= halfY_ && dz <= 0 && dz >= -thickness_)) return hu_.air;
        if (f.hasVessel && x >= vesselLo_[0] && x <= vesselHi_[0] && y >= vesselLo_[1] && y <= vesselHi_[1] &&
            z >= vesselLo_[2] && z <= vesselHi_[2] &&
            distanceToSegment(Vec3(x, y, z), f.vessel.from, f.vessel.to) <= f.vessel.radius)
            return hu_.vessel;
        if (p_.hasTarget) {
            const Vec3& c = p_.target.centre;
            const Vec3& a = p_.target.semiAxes;
            if (sq((x - c[0]) / a[0]) + sq((y - c[1]) / a[1]) + sq((z - c[2]) / a[2]) <= 1) return hu_.almond;
        }
        return skin_ && -dz < p_.layers[0].thickness ? hu_.skin : hu_.gelatin;
    }

private:
    const PhantomParams& p_;
    const PhantomHu& hu_;
    double halfX_ = 0, halfY_ = 0, thickness_ = 0;
    bool skin_ = false;
    double vesselLo_[3] = {}, vesselHi_[3] = {};
};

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
    const Materials m(p, o.hu);
    const double lx = lo[0], ly = lo[1], lz = lo[2], sx = step[0], sy = step[1], sz = step[2];
    const auto cornerPlane = [&](int k, std::vector<double>& plane) {
        for (int j = 0; j < cy; ++j)
            for (int i = 0; i < cx; ++i)
                plane[static_cast<std::size_t>(j) * cx + i] =
                    m.at(lx + sx * (i - 0.5), ly + sy * (j - 0.5), lz + sz * (k - 0.5));
    };
    std::vector<double> sub(static_cast<std::size_t>(ss)); // the sub-samples' offsets, in voxels
    for (int a = 0; a < ss; ++a)
        sub[static_cast<std::size_t>(a)] = (a + 0.5) / ss - 0.5;
    cornerPlane(0, below);
    for (int k = 0; k < v.dims[2]; ++k) {
        cornerPlane(k + 1, above);
        for (int j = 0; j < v.dims[1]; ++j)
            for (int i = 0; i < v.dims[0]; ++i) {
                const double x = lx + sx * i, y = ly + sy * j, z = lz + sz * k;
                // A voxel whose 8 corners agree with its centre is taken as uniform.
                const double c0 = m.at(x, y, z);
                bool uniform = true;
                for (int c = 0; c < 8 && uniform; ++c) {
                    const std::vector<double>& plane = (c & 4) ? above : below;
                    uniform = plane[static_cast<std::size_t>(j + (c & 2 ? 1 : 0)) * cx + i + (c & 1 ? 1 : 0)] == c0;
                }
                double value = c0;
                if (!uniform) {
                    double sum = 0;
                    for (const double a : sub)
                        for (const double b : sub)
                            for (const double c : sub)
                                sum += m.at(x + sx * a, y + sy * b, z + sz * c);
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
