#pragma once
// One entry point for every volume format: by the path's kind and extension.
#include "core/imaging/volume.hpp"

#include <string>

namespace ns::imaging {

/// A folder: a DICOM series; `.nrrd` / `.nhdr`: NRRD; `.mha` / `.mhd`: MetaImage; anything else
/// refused with the path and the formats known. Nothing is returned half-loaded.
Result<Volume> readVolume(const std::string& path);

} // namespace ns::imaging
