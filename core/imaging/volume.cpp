#include "core/imaging/volume.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace ns::imaging {

std::size_t voxelTypeSize(VoxelType t)
{
    switch (t) {
    case VoxelType::Int8:
    case VoxelType::UInt8: return 1;
    case VoxelType::Int16:
    case VoxelType::UInt16: return 2;
    case VoxelType::Int32:
    case VoxelType::UInt32:
    case VoxelType::Float32: return 4;
    case VoxelType::Float64: return 8;
    }
    return 1;
}

const char* toString(VoxelType t)
{
    switch (t) {
    case VoxelType::Int8: return "int8";
    case VoxelType::UInt8: return "uint8";
    case VoxelType::Int16: return "int16";
    case VoxelType::UInt16: return "uint16";
    case VoxelType::Int32: return "int32";
    case VoxelType::UInt32: return "uint32";
    case VoxelType::Float32: return "float";
    case VoxelType::Float64: return "double";
    }
    return "?";
}

std::string orientationCode(const Eigen::Matrix3d& direction)
{
    static const char kPositive[] = {'L', 'P', 'S'};
    static const char kNegative[] = {'R', 'A', 'I'};
    std::string code;
    for (int c = 0; c < 3; ++c) {
        Eigen::Index axis = 0;
        direction.col(c).cwiseAbs().maxCoeff(&axis);
        code += direction(axis, c) >= 0 ? kPositive[axis] : kNegative[axis];
    }
    return code;
}

std::string Volume::patientOrientation() const
{
    return orientationCode(direction);
}

std::size_t Volume::voxelCount() const
{
    return static_cast<std::size_t>(std::max(dims[0], 0)) * static_cast<std::size_t>(std::max(dims[1], 0)) *
           static_cast<std::size_t>(std::max(dims[2], 0));
}

Eigen::Vector3d Volume::ijkToLps(const Eigen::Vector3d& ijk) const
{
    return origin + direction * spacing.asDiagonal() * ijk;
}

Eigen::Vector3d Volume::lpsToIjk(const Eigen::Vector3d& lps) const
{
    const Eigen::Matrix3d m = direction * spacing.asDiagonal();
    return m.inverse() * (lps - origin);
}

ValueRange Volume::valueRange() const
{
    if (voxels.empty()) return {};
    const auto [lo, hi] = std::minmax_element(voxels.begin(), voxels.end());
    return {*lo, *hi};
}

Status checkVolume(const Volume& v, const std::string& what)
{
    for (int a = 0; a < 3; ++a) {
        if (v.dims[static_cast<std::size_t>(a)] < 1)
            return Error{what,
                         "dimension " + std::to_string(a) + " is " + std::to_string(v.dims[a]) + " (must be >= 1)"};
        if (!std::isfinite(v.spacing[a]) || v.spacing[a] <= 0)
            return Error{what, "spacing along axis " + std::to_string(a) + " is not a positive finite number"};
    }
    if (!v.origin.allFinite()) return Error{what, "the origin is not finite"};
    const Eigen::Matrix3d gram = v.direction.transpose() * v.direction;
    if (!v.direction.allFinite() || !((gram - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= 1e-4))
        return Error{what, "the direction cosines are not orthonormal"};
    if (v.voxels.size() != v.voxelCount())
        return Error{what, "holds " + std::to_string(v.voxels.size()) + " voxels, its dimensions say " +
                               std::to_string(v.voxelCount())};
    return {};
}

Status checkVolumeSize(const std::array<std::int64_t, 3>& dims, std::size_t elementBytes, const std::string& what)
{
    std::uint64_t count = 1;
    constexpr std::uint64_t kGuard = std::uint64_t{1} << 40; // keeps the products below overflow
    for (std::size_t a = 0; a < 3; ++a) {
        if (dims[a] < 1)
            return Error{what,
                         "size along axis " + std::to_string(a) + " is " + std::to_string(dims[a]) + " (must be >= 1)"};
        const auto d = static_cast<std::uint64_t>(dims[a]);
        if (d > kGuard || count > kGuard / d)
            return Error{what, "the volume is larger than 2 GiB (refused before loading)"};
        count *= d;
    }
    const std::uint64_t bytes = count * std::max<std::uint64_t>(elementBytes, 2);
    if (bytes > kMaxVolumeBytes)
        return Error{what, "the volume is " + std::to_string(bytes >> 20) +
                               " MiB, larger than 2 GiB (refused before loading)"};
    return {};
}

Status setVolumeDimensions(const std::vector<double>& sizes, std::string_view key, std::size_t elementBytes,
                           const std::string& what, Volume& v)
{
    std::array<std::int64_t, 3> dims{};
    for (std::size_t a = 0; a < 3; ++a) {
        const double s = a < sizes.size() ? sizes[a] : 0;
        if (s < 1 || s != std::floor(s) || s > 1e12)
            return Error{what, std::string(key) + " must be whole numbers >= 1"};
        dims[a] = static_cast<std::int64_t>(s);
    }
    if (auto s = checkVolumeSize(dims, elementBytes, what); !s) return s;
    for (std::size_t a = 0; a < 3; ++a)
        v.dims[a] = static_cast<int>(dims[a]);
    return {};
}

} // namespace ns::imaging
