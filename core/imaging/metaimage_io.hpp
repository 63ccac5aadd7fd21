#pragma once
// MetaImage (ITK's MetaIO): `.mha` (header and data in one file, "ElementDataFile = LOCAL") and
// `.mhd` (data in the file ElementDataFile names). Read: ObjectType Image, NDims 3, DimSize,
// ElementSpacing, Offset (or Position / Origin), TransformMatrix (or Rotation / Orientation:
// row-major, row a = the direction of axis a, as ITK writes it), ElementType MET_CHAR, MET_UCHAR,
// MET_SHORT, MET_USHORT, MET_INT, MET_UINT, MET_FLOAT, MET_DOUBLE, ElementByteOrderMSB /
// BinaryDataByteOrderMSB, CompressedData (zlib) with CompressedDataSize, HeaderSize >= 0,
// ElementNumberOfChannels 1, Modality (MET_MOD_CT, MET_MOD_MR). Coordinates in LPS millimetres.
#include "core/imaging/voxel_data.hpp"

#include <string>
#include <string_view>

namespace ns::imaging {

/// The header at the start of `text` (a file's first bytes), as parseNrrdHeader.
Result<VolumeHeader> parseMetaImageHeader(std::string_view text, const std::string& what);

/// Reads a `.mha` or `.mhd` file.
Result<Volume> readMetaImage(const std::string& path);

} // namespace ns::imaging
