#include "core/imaging/volume_io.hpp"

#include "core/imaging/dicom_series.hpp"
#include "core/imaging/header_text.hpp"
#include "core/imaging/metaimage_io.hpp"
#include "core/imaging/nrrd_io.hpp"

#include <filesystem>

namespace ns::imaging {

Result<Volume> readVolume(const std::string& path)
{
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) return Error{path, "does not exist"};
    if (std::filesystem::is_directory(path, ec)) return readDicomSeries(path);
    const std::string ext = lowerAscii(std::filesystem::path(path).extension().string());
    if (ext == ".nrrd" || ext == ".nhdr") return readNrrd(path);
    if (ext == ".mha" || ext == ".mhd") return readMetaImage(path);
    return Error{path, "unknown volume format (a DICOM folder, .nrrd, .nhdr, .mha or .mhd)"};
}

} // namespace ns::imaging
