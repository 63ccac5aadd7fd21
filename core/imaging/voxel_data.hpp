#pragma once
// The data block of an image file: read, inflated and converted to int16 voxels, each step
// refusing (with the file and the reason) rather than returning part of a volume.
#include "core/imaging/volume.hpp"

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace ns::imaging {

/// How the data block is stored.
enum class DataEncoding : std::uint8_t { Raw, Zlib }; ///< Zlib: zlib or gzip stream (auto-detected)

struct DataLayout {
    VoxelType type = VoxelType::Int16;
    bool bigEndian = false;
    DataEncoding encoding = DataEncoding::Raw;
    std::string dataFile;             ///< empty: the data follow the header in the same file
    std::uint64_t dataOffset = 0;     ///< bytes into the data file (attached: the header's length)
    std::uint64_t compressedSize = 0; ///< bytes of the compressed stream when known, else 0
};

/// A header's result: the geometry (no voxels yet) and where and how the voxels are stored.
struct VolumeHeader {
    Volume volume;
    DataLayout layout;
};

/// The first `maxBytes` of a file (all of it when shorter); the error names the file.
Result<std::string> readFilePrefix(const std::string& path, std::size_t maxBytes);

/// A volume file that starts with its header (NRRD, MetaImage): the header parsed by `parse` from
/// the file's first 64 KiB, the voxels loaded from the data file it names (a relative name is
/// resolved against the header's folder; none: this file), the whole checked (checkVolume).
using HeaderParser = Result<VolumeHeader> (*)(std::string_view text, const std::string& what);
Result<Volume> readHeaderedVolume(const std::string& path, HeaderParser parse);

/// The header's voxels from `path` (the data file, already resolved against the header's
/// folder): seeks to dataOffset, inflates when compressed, converts to int16. Truncated or
/// surplus compressed data, a value that does not fit int16 and a non-finite value are errors.
Result<std::vector<std::int16_t>> loadVoxels(const std::string& path, const DataLayout& layout, std::size_t count);

/// Element bytes (count elements of layout.type, layout.bigEndian) to int16; `what` names the file.
Result<std::vector<std::int16_t>> convertVoxels(std::span<const std::uint8_t> bytes, const DataLayout& layout,
                                                std::size_t count, const std::string& what);

/// Inflates a zlib or gzip stream that must give exactly `expected` bytes.
Result<std::vector<std::uint8_t>> inflateExactly(std::span<const std::uint8_t> compressed, std::size_t expected,
                                                 const std::string& what);

/// A zlib stream (level 6) of `bytes`, for the writers.
std::vector<std::uint8_t> deflateBytes(std::span<const std::uint8_t> bytes, bool gzip);

} // namespace ns::imaging
