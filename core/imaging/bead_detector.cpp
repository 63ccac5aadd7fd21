#include "core/imaging/bead_detector.hpp"

#include <algorithm>
#include <array>

namespace ns::imaging {

namespace {

struct Component {
    Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
    double weight = 0;
    int voxels = 0;
    std::int16_t peak = 0;
};

Component flood(const Volume& v, std::int16_t threshold, int i0, int j0, int k0, std::vector<std::uint8_t>& seen)
{
    Component c;
    std::vector<std::array<int, 3>> stack{{i0, j0, k0}};
    seen[v.index(i0, j0, k0)] = 1;
    while (!stack.empty()) {
        const auto [i, j, k] = stack.back();
        stack.pop_back();
        const std::int16_t value = v.at(i, j, k);
        const double w = static_cast<double>(value) - threshold + 1;
        c.weighted += w * Eigen::Vector3d(i, j, k);
        c.weight += w;
        ++c.voxels;
        c.peak = std::max(c.peak, value);
        for (int dk = -1; dk <= 1; ++dk)
            for (int dj = -1; dj <= 1; ++dj)
                for (int di = -1; di <= 1; ++di) {
                    const int a = i + di, b = j + dj, e = k + dk;
                    if (!v.contains(a, b, e)) continue;
                    const std::size_t n = v.index(a, b, e);
                    if (seen[n] || v.voxels[n] < threshold) continue;
                    seen[n] = 1;
                    stack.push_back({a, b, e});
                }
    }
    return c;
}

} // namespace

std::vector<DetectedBead> detectBeads(const Volume& volume, const BeadDetectorOptions& options)
{
    std::vector<DetectedBead> beads;
    std::vector<std::uint8_t> seen(volume.voxels.size(), 0);
    for (int k = 0; k < volume.dims[2]; ++k)
        for (int j = 0; j < volume.dims[1]; ++j)
            for (int i = 0; i < volume.dims[0]; ++i) {
                const std::size_t n = volume.index(i, j, k);
                if (seen[n] || volume.voxels[n] < options.threshold) continue;
                const Component c = flood(volume, options.threshold, i, j, k, seen);
                if (c.voxels < options.minVoxels || c.voxels > options.maxVoxels) continue;
                DetectedBead b;
                b.centroidIjk = c.weighted / c.weight;
                b.centroidLps = volume.ijkToLps(b.centroidIjk);
                b.voxels = c.voxels;
                b.peak = c.peak;
                beads.push_back(b);
            }
    return beads;
}

} // namespace ns::imaging
