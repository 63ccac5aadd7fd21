#pragma once
// NRRD (teem's Nearly Raw Raster Data, format versions 1-5): `.nrrd` (header and data in one
// file) and `.nhdr` (detached data, "data file:"). Read: dimension 3, `type` (any of
// VoxelType), `sizes`, `endian`, `encoding` raw or gzip, `space` (left-posterior-superior,
// right-anterior-superior or left-anterior-superior; the last two converted to LPS), `space
// directions`, `space origin`, `space units` (mm only), `spacings` when there is no space,
// `byte skip` >= 0, `line skip` 0; "modality:=CT" is this project's key for the modality.
#include "core/imaging/voxel_data.hpp"

#include <string>
#include <string_view>

namespace ns::imaging {

/// The header at the start of `text` (a file's first bytes). For an attached header the data
/// start after its blank line (layout.dataOffset); for a detached one layout.dataFile is the
/// data file as written in the header (relative to the header's folder). `what` names the
/// file in errors.
Result<VolumeHeader> parseNrrdHeader(std::string_view text, const std::string& what);

/// Reads a `.nrrd` or `.nhdr` file.
Result<Volume> readNrrd(const std::string& path);

/// Writes `volume` as an attached NRRD (int16 little-endian, gzip or raw) in LPS millimetres.
Status writeNrrd(const Volume& volume, const std::string& path, bool gzip = true);

} // namespace ns::imaging
