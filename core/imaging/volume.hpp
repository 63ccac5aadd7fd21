#pragma once
// A 3-D scalar image placed in LPS patient coordinates (DICOM's frame: x to the patient's Left,
// y Posterior, z Superior). SI inside: spacing and origin in metres; millimetres only in files.
#include "core/text/result.hpp"

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace ns::imaging {

/// Element types of the image files read. Every one is converted to int16 on load (rounded to
/// the nearest integer); a file with a value outside [-32768, 32767] or a non-finite value is
/// refused, never clipped.
enum class VoxelType : std::uint8_t { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };
/// Bytes per element.
std::size_t voxelTypeSize(VoxelType t);
const char* toString(VoxelType t);

/// The largest image a reader accepts: 2 GiB of file data or of int16 voxels, checked from the
/// header before anything is allocated.
constexpr std::uint64_t kMaxVolumeBytes = std::uint64_t{2} << 30;

struct ValueRange {
    std::int16_t min = 0;
    std::int16_t max = 0;
};

struct Volume {
    std::array<int, 3> dims{0, 0, 0};                         ///< voxels along i, j, k
    Eigen::Vector3d spacing = Eigen::Vector3d::Ones() * 1e-3; ///< m between voxel centres, i, j, k
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();         ///< m, LPS, centre of voxel (0,0,0)
    Eigen::Matrix3d direction = Eigen::Matrix3d::Identity();  ///< columns: unit i, j, k axes in LPS
    std::vector<std::int16_t> voxels;                         ///< i fastest, then j, then k
    std::string modality = "OT";                              ///< DICOM modality: "CT", "MR", "OT"
    /// The three-letter code of where the i, j, k axes point ("LPS": i to the left, j posterior,
    /// k superior; "RAS", "LAI", ...): the nearest anatomical direction of each column.
    std::string patientOrientation() const;

    std::size_t voxelCount() const;
    std::size_t index(int i, int j, int k) const
    {
        return static_cast<std::size_t>(i) +
               static_cast<std::size_t>(dims[0]) *
                   (static_cast<std::size_t>(j) + static_cast<std::size_t>(dims[1]) * static_cast<std::size_t>(k));
    }
    std::int16_t at(int i, int j, int k) const { return voxels[index(i, j, k)]; }
    bool contains(int i, int j, int k) const
    {
        return i >= 0 && j >= 0 && k >= 0 && i < dims[0] && j < dims[1] && k < dims[2];
    }
    /// Voxel index (continuous) to LPS (m): origin + direction * diag(spacing) * ijk.
    Eigen::Vector3d ijkToLps(const Eigen::Vector3d& ijk) const;
    /// The inverse of ijkToLps.
    Eigen::Vector3d lpsToIjk(const Eigen::Vector3d& lps) const;
    /// Smallest and largest voxel value (0, 0 for an empty volume).
    ValueRange valueRange() const;
};

/// The volume's geometry is usable: dims >= 1, spacing finite and > 0, origin finite, direction
/// orthonormal within 1e-4, voxels.size() == the product of dims. The error names `what`.
Status checkVolume(const Volume& v, const std::string& what);

/// Refuses (naming `what`) dims that are not all >= 1, or whose element data (elementBytes each)
/// or int16 voxels would exceed kMaxVolumeBytes. Call before allocating.
Status checkVolumeSize(const std::array<std::int64_t, 3>& dims, std::size_t elementBytes, const std::string& what);
/// The header's three sizes (`key`: its name in the file) as the volume's dims: whole numbers >= 1,
/// checked with checkVolumeSize before anything is allocated.
Status setVolumeDimensions(const std::vector<double>& sizes, std::string_view key, std::size_t elementBytes,
                           const std::string& what, Volume& v);

/// The three-letter orientation code of a direction matrix (see Volume::patientOrientation).
std::string orientationCode(const Eigen::Matrix3d& direction);

} // namespace ns::imaging
