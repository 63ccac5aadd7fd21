#pragma once
// A DICOM series (one folder, one file per slice) read and written with GDCM's C++ library
// (Debian libgdcm-dev). Reading: every regular file of the folder must be a DICOM image of one
// series (Series Instance UID) with one orientation (Image Orientation (Patient)), one size and
// pixel spacing, single-frame, one sample per pixel; slices are sorted along the normal
// (row x column) by Image Position (Patient), the slice spacing is taken from the positions and
// must be uniform (a gap of a whole number of steps is reported as missing slices); a file
// shorter than its elements say is refused as truncated (GDCM only warns). Stored
// values are rescaled (Rescale Slope / Intercept) to int16 (Hounsfield units for CT).
#include "core/imaging/volume.hpp"

#include <string>

namespace ns::imaging {

/// Reads the series in `folder`; the error names the file (or the folder) and the reason.
Result<Volume> readDicomSeries(const std::string& folder);

struct DicomWriteOptions {
    std::string patientName = "Phantom^NeedleSteer";
    std::string patientId = "NS-PHANTOM";
    std::string seriesDescription = "NeedleSteer synthetic CT";
};

/// Writes `volume` as a CT Image Storage series, one file per k slice (slice_0000.dcm, ...) in
/// `folder` (created): Image Position / Orientation (Patient), Pixel Spacing, Slice Thickness,
/// Rescale Intercept -1024 / Slope 1, new Study, Series, Frame of Reference and SOP Instance UIDs.
/// The volume's direction must be right-handed (k = i x j), as a DICOM stack is.
Status writeDicomSeries(const Volume& volume, const std::string& folder, const DicomWriteOptions& options = {});

} // namespace ns::imaging
