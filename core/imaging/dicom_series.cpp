#include "core/imaging/dicom_series.hpp"

#include "core/imaging/header_text.hpp"
#include "core/text/number_text.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <gdcmAttribute.h>
#include <gdcmExplicitDataElement.h>
#include <gdcmImageReader.h>
#include <gdcmImageWriter.h>
#include <gdcmImplicitDataElement.h>
#include <gdcmReader.h>
#include <gdcmUIDGenerator.h>
#include <limits>

namespace ns::imaging {

namespace {

namespace fs = std::filesystem;

const gdcm::Tag kSeriesUid(0x0020, 0x000e);
const gdcm::Tag kPosition(0x0020, 0x0032);
const gdcm::Tag kOrientation(0x0020, 0x0037);
const gdcm::Tag kPixelSpacing(0x0028, 0x0030);
const gdcm::Tag kModality(0x0008, 0x0060);
const gdcm::Tag kFrames(0x0028, 0x0008);
const gdcm::Tag kPixelData(0x7fe0, 0x0010);

struct SliceHeader {
    std::string path;
    std::string series;
    std::string modality;
    Eigen::Vector3d position = Eigen::Vector3d::Zero(); // mm
    std::array<double, 6> orientation{};
    std::array<double, 2> pixelSpacing{}; // mm: between rows, between columns
    unsigned rows = 0, columns = 0;
    double along = 0; // mm, position along the normal
};

std::string tagText(const gdcm::DataSet& ds, const gdcm::Tag& tag)
{
    if (!ds.FindDataElement(tag)) return {};
    const gdcm::ByteValue* bv = ds.GetDataElement(tag).GetByteValue();
    if (!bv) return {};
    std::string s(bv->GetPointer(), bv->GetLength());
    while (!s.empty() && (s.back() == ' ' || s.back() == '\0'))
        s.pop_back();
    while (!s.empty() && s.front() == ' ')
        s.erase(0, 1);
    return s;
}

Result<std::vector<double>> decimalStrings(const gdcm::DataSet& ds, const gdcm::Tag& tag, std::size_t count,
                                           const std::string& what, const std::string& name)
{
    std::string text = tagText(ds, tag);
    if (text.empty()) return Error{what, "no " + name};
    std::replace(text.begin(), text.end(), '\\', ' ');
    return numbersIn(text, count, what + ": " + name);
}

Result<SliceHeader> readSliceHeader(const std::string& path)
{
    gdcm::Reader reader;
    reader.SetFileName(path.c_str());
    if (!reader.ReadUpToTag(kPixelData)) return Error{path, "is not a DICOM file GDCM can read"};
    const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
    SliceHeader h;
    h.path = path;
    h.series = tagText(ds, kSeriesUid);
    h.modality = tagText(ds, kModality);
    if (const std::string frames = tagText(ds, kFrames); !frames.empty() && frames != "1")
        return Error{path, "is a multi-frame image (" + frames + " frames); single-frame slices only"};
    gdcm::Attribute<0x0028, 0x0010> rows{};
    gdcm::Attribute<0x0028, 0x0011> columns{};
    if (!ds.FindDataElement(rows.GetTag()) || !ds.FindDataElement(columns.GetTag()))
        return Error{path, "no Rows / Columns (not an image)"};
    rows.SetFromDataSet(ds);
    columns.SetFromDataSet(ds);
    h.rows = rows.GetValue();
    h.columns = columns.GetValue();
    auto position = decimalStrings(ds, kPosition, 3, path, "Image Position (Patient)");
    if (!position) return position.error();
    auto orientation = decimalStrings(ds, kOrientation, 6, path, "Image Orientation (Patient)");
    if (!orientation) return orientation.error();
    auto spacing = decimalStrings(ds, kPixelSpacing, 2, path, "Pixel Spacing");
    if (!spacing) return spacing.error();
    h.position = Eigen::Vector3d((*position)[0], (*position)[1], (*position)[2]);
    std::copy(orientation->begin(), orientation->end(), h.orientation.begin());
    h.pixelSpacing = {(*spacing)[0], (*spacing)[1]};
    if (!(h.pixelSpacing[0] > 0 && h.pixelSpacing[1] > 0)) return Error{path, "Pixel Spacing must be > 0"};
    return h;
}

Result<std::vector<SliceHeader>> readHeaders(const std::string& folder)
{
    std::error_code ec;
    if (!fs::is_directory(folder, ec)) return Error{folder, "is not a folder"};
    std::vector<std::string> files;
    for (const auto& e : fs::directory_iterator(folder, ec)) {
        const std::string name = e.path().filename().string();
        if (e.is_regular_file() && name.front() != '.' && name != "DICOMDIR") files.push_back(e.path().string());
    }
    if (ec) return Error{folder, "cannot be listed (" + ec.message() + ")"};
    if (files.empty()) return Error{folder, "holds no files"};
    std::sort(files.begin(), files.end());
    std::vector<SliceHeader> headers;
    for (const auto& f : files) {
        auto h = readSliceHeader(f);
        if (!h) return h.error();
        headers.push_back(std::move(*h));
    }
    return headers;
}

Eigen::Matrix3d directionOf(const SliceHeader& h)
{
    Eigen::Matrix3d d;
    d.col(0) = Eigen::Vector3d(h.orientation[0], h.orientation[1], h.orientation[2]).normalized();
    d.col(1) = Eigen::Vector3d(h.orientation[3], h.orientation[4], h.orientation[5]).normalized();
    d.col(2) = d.col(0).cross(d.col(1));
    return d;
}

Status checkConsistent(const std::vector<SliceHeader>& s, const std::string& folder)
{
    const SliceHeader& first = s.front();
    for (const auto& h : s) {
        if (h.series != first.series)
            return Error{folder, "holds two series (Series Instance UID " + quoteToken(first.series, 64) + " in " +
                                     fs::path(first.path).filename().string() + ", " + quoteToken(h.series, 64) +
                                     " in " + fs::path(h.path).filename().string() + ")"};
        for (std::size_t n = 0; n < 6; ++n)
            if (std::abs(h.orientation[n] - first.orientation[n]) > 1e-4)
                return Error{h.path, "has another orientation than " + fs::path(first.path).filename().string() +
                                         " (a series with two orientations)"};
        if (h.rows != first.rows || h.columns != first.columns)
            return Error{h.path, "has another size than " + fs::path(first.path).filename().string()};
        if (std::abs(h.pixelSpacing[0] - first.pixelSpacing[0]) > 1e-4 ||
            std::abs(h.pixelSpacing[1] - first.pixelSpacing[1]) > 1e-4)
            return Error{h.path, "has another pixel spacing than " + fs::path(first.path).filename().string() +
                                     " (inconsistent spacing)"};
    }
    const Eigen::Matrix3d d = directionOf(first);
    if (std::abs(d.col(0).dot(d.col(1))) > 1e-4) return Error{first.path, "Image Orientation axes are not orthogonal"};
    return {};
}

/// Sorted along the normal; the slice step (mm), or the error for duplicates, gaps, unevenness.
Result<double> sortAndStep(std::vector<SliceHeader>& s, const std::string& folder)
{
    const Eigen::Vector3d normal = directionOf(s.front()).col(2);
    for (auto& h : s)
        h.along = h.position.dot(normal);
    std::sort(s.begin(), s.end(), [](const SliceHeader& a, const SliceHeader& b) { return a.along < b.along; });
    if (s.size() == 1) return 1.0; // one slice: a nominal 1 mm thickness
    std::vector<double> steps;
    for (std::size_t n = 1; n < s.size(); ++n) {
        const double step = s[n].along - s[n - 1].along;
        if (step < 1e-3)
            return Error{folder, "two slices at the same position (" + fs::path(s[n - 1].path).filename().string() +
                                     ", " + fs::path(s[n].path).filename().string() + ")"};
        const Eigen::Vector3d offAxis = (s[n].position - s[0].position) - (s[n].along - s[0].along) * normal;
        if (offAxis.norm() > 0.01)
            return Error{s[n].path, "is not stacked along the slice normal (tilted or shifted stack)"};
        steps.push_back(step);
    }
    std::vector<double> sorted = steps;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
    const double median = sorted[sorted.size() / 2];
    for (std::size_t n = 0; n < steps.size(); ++n) {
        if (std::abs(steps[n] - median) <= 1e-3 + 1e-3 * median) continue;
        const double ratio = steps[n] / median;
        const std::string between = fs::path(s[n].path).filename().string() + " (at " + formatDecimal(s[n].along, 6) +
                                    " mm) and " + fs::path(s[n + 1].path).filename().string() + " (at " +
                                    formatDecimal(s[n + 1].along, 6) + " mm)";
        if (ratio > 1.5 && std::abs(ratio - std::round(ratio)) < 0.05)
            return Error{folder, "missing slices: " + std::to_string(static_cast<long>(std::round(ratio)) - 1) +
                                     " between " + between + ", the step elsewhere is " + formatDecimal(median, 6) +
                                     " mm"};
        return Error{folder, "inconsistent slice spacing: " + formatDecimal(steps[n], 6) + " mm between " + between +
                                 ", " + formatDecimal(median, 6) + " mm elsewhere"};
    }
    return median;
}

/// GDCM reads a file cut short inside the Pixel Data with a warning only, the missing bytes
/// zero: the file must be as long as its elements say.
Status checkComplete(const gdcm::File& file, const std::string& path)
{
    const bool explicitVr = file.GetHeader().GetDataSetTransferSyntax().IsExplicit();
    const std::uint64_t expected =
        std::uint64_t{file.GetHeader().GetFullLength()} +
        (explicitVr ? std::uint64_t{file.GetDataSet().GetLength<gdcm::ExplicitDataElement>()}
                    : std::uint64_t{file.GetDataSet().GetLength<gdcm::ImplicitDataElement>()});
    std::error_code ec;
    const std::uint64_t size = fs::file_size(path, ec);
    if (ec || size < expected)
        return Error{path, "truncated data: the file has " + std::to_string(size) + " bytes, its elements need " +
                               std::to_string(expected)};
    return {};
}

Status readSlicePixels(const SliceHeader& h, Volume& v, int k)
{
    gdcm::ImageReader reader;
    reader.SetFileName(h.path.c_str());
    if (!reader.Read()) return Error{h.path, "GDCM cannot read its image"};
    if (auto c = checkComplete(reader.GetFile(), h.path); !c) return c;
    const gdcm::Image& image = reader.GetImage();
    const gdcm::PixelFormat pf = image.GetPixelFormat();
    if (pf.GetSamplesPerPixel() != 1) return Error{h.path, "has more than one sample per pixel (colour)"};
    VoxelType type{};
    switch (pf.GetScalarType()) {
    case gdcm::PixelFormat::INT8: type = VoxelType::Int8; break;
    case gdcm::PixelFormat::UINT8: type = VoxelType::UInt8; break;
    case gdcm::PixelFormat::INT16: type = VoxelType::Int16; break;
    case gdcm::PixelFormat::UINT16: type = VoxelType::UInt16; break;
    case gdcm::PixelFormat::INT32: type = VoxelType::Int32; break;
    case gdcm::PixelFormat::UINT32: type = VoxelType::UInt32; break;
    default: return Error{h.path, std::string("pixel type ") + pf.GetScalarTypeAsString() + " is not supported"};
    }
    const std::size_t count = std::size_t{h.rows} * h.columns;
    std::vector<char> buffer(image.GetBufferLength());
    if (buffer.size() < count * voxelTypeSize(type) || !image.GetBuffer(buffer.data()))
        return Error{h.path, "truncated pixel data"};
    const double slope = image.GetSlope(), intercept = image.GetIntercept();
    const std::size_t base = v.index(0, 0, k);
    for (std::size_t n = 0; n < count; ++n) {
        const char* p = buffer.data() + n * voxelTypeSize(type);
        double stored = 0;
        switch (type) {
        case VoxelType::Int8: stored = static_cast<std::int8_t>(*p); break;
        case VoxelType::UInt8: stored = static_cast<std::uint8_t>(*p); break;
        case VoxelType::Int16: stored = *reinterpret_cast<const std::int16_t*>(p); break;
        case VoxelType::UInt16: stored = *reinterpret_cast<const std::uint16_t*>(p); break;
        case VoxelType::Int32: stored = *reinterpret_cast<const std::int32_t*>(p); break;
        default: stored = *reinterpret_cast<const std::uint32_t*>(p); break;
        }
        const double value = std::round(stored * slope + intercept);
        if (!(value >= std::numeric_limits<std::int16_t>::min() && value <= std::numeric_limits<std::int16_t>::max()))
            return Error{h.path, "rescaled value " + formatDecimal(value) + " does not fit a 16-bit voxel"};
        v.voxels[base + n] = static_cast<std::int16_t>(value);
    }
    return {};
}

} // namespace

Result<Volume> readDicomSeries(const std::string& folder)
{
    auto headers = readHeaders(folder);
    if (!headers) return headers.error();
    auto& s = *headers;
    if (auto c = checkConsistent(s, folder); !c) return c.error();
    auto step = sortAndStep(s, folder);
    if (!step) return step.error();
    const SliceHeader& first = s.front();
    if (auto c = checkVolumeSize(
            {std::int64_t{first.columns}, std::int64_t{first.rows}, static_cast<std::int64_t>(s.size())}, 2, folder);
        !c)
        return c.error();
    Volume v;
    v.dims = {static_cast<int>(first.columns), static_cast<int>(first.rows), static_cast<int>(s.size())};
    v.spacing = Eigen::Vector3d(first.pixelSpacing[1], first.pixelSpacing[0], *step) * 1e-3;
    v.origin = first.position * 1e-3;
    v.direction = directionOf(first);
    v.modality = first.modality.empty() ? "OT" : first.modality;
    v.voxels.assign(v.voxelCount(), 0);
    for (std::size_t k = 0; k < s.size(); ++k)
        if (auto r = readSlicePixels(s[k], v, static_cast<int>(k)); !r) return r.error();
    if (auto c = checkVolume(v, folder); !c) return c.error();
    return v;
}

namespace {

void setText(gdcm::DataSet& ds, std::uint16_t group, std::uint16_t element, gdcm::VR vr, std::string value)
{
    if (value.size() % 2) value += vr == gdcm::VR::UI ? '\0' : ' ';
    gdcm::DataElement de(gdcm::Tag(group, element));
    de.SetVR(vr);
    de.SetByteValue(value.data(), static_cast<std::uint32_t>(value.size()));
    ds.Replace(de);
}

std::string decimalList(std::initializer_list<double> values)
{
    std::string s;
    for (double v : values)
        s += (s.empty() ? "" : "\\") + formatDecimal(v, 10);
    return s;
}

struct SeriesUids {
    std::string study, series, frame;
};

Status writeSlice(const Volume& v, int k, const std::string& path, const SeriesUids& uids, const DicomWriteOptions& o)
{
    constexpr double kIntercept = -1024;
    gdcm::ImageWriter writer;
    gdcm::Image& image = writer.GetImage();
    image.SetNumberOfDimensions(2);
    image.SetDimension(0, static_cast<unsigned>(v.dims[0]));
    image.SetDimension(1, static_cast<unsigned>(v.dims[1]));
    image.SetPixelFormat(gdcm::PixelFormat::INT16);
    image.SetPhotometricInterpretation(gdcm::PhotometricInterpretation::MONOCHROME2);
    image.SetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
    const Eigen::Vector3d ipp = v.ijkToLps(Eigen::Vector3d(0, 0, k)) * 1e3;
    const double origin[3] = {ipp[0], ipp[1], ipp[2]};
    const Eigen::Matrix3d& d = v.direction;
    const double iop[6] = {d(0, 0), d(1, 0), d(2, 0), d(0, 1), d(1, 1), d(2, 1)};
    image.SetOrigin(origin);
    image.SetOrigin(2, origin[2]); // a 2-D image keeps only (x, y) of SetOrigin(double[3])
    image.SetDirectionCosines(iop);
    image.SetSpacing(0, v.spacing[0] * 1e3);
    image.SetSpacing(1, v.spacing[1] * 1e3);
    image.SetSpacing(2, v.spacing[2] * 1e3);
    image.SetIntercept(kIntercept);
    image.SetSlope(1);
    const std::size_t count = static_cast<std::size_t>(v.dims[0]) * static_cast<std::size_t>(v.dims[1]);
    std::vector<std::int16_t> stored(count);
    for (std::size_t n = 0; n < count; ++n) {
        const int value = v.voxels[v.index(0, 0, k) + n] - static_cast<int>(kIntercept);
        if (value > std::numeric_limits<std::int16_t>::max())
            return Error{path, "a value above 31743 HU cannot be stored with intercept -1024"};
        stored[n] = static_cast<std::int16_t>(value);
    }
    gdcm::DataElement pixels(kPixelData);
    pixels.SetByteValue(reinterpret_cast<const char*>(stored.data()), static_cast<std::uint32_t>(count * 2));
    image.SetDataElement(pixels);
    gdcm::DataSet& ds = writer.GetFile().GetDataSet();
    gdcm::UIDGenerator uid;
    setText(ds, 0x0008, 0x0016, gdcm::VR::UI, "1.2.840.10008.5.1.4.1.1.2"); // CT Image Storage
    setText(ds, 0x0008, 0x0018, gdcm::VR::UI, uid.Generate());
    setText(ds, 0x0008, 0x0008, gdcm::VR::CS, "DERIVED\\SECONDARY");
    setText(ds, 0x0008, 0x0060, gdcm::VR::CS, v.modality.empty() ? "CT" : v.modality);
    setText(ds, 0x0008, 0x103e, gdcm::VR::LO, o.seriesDescription);
    setText(ds, 0x0010, 0x0010, gdcm::VR::PN, o.patientName);
    setText(ds, 0x0010, 0x0020, gdcm::VR::LO, o.patientId);
    setText(ds, 0x0018, 0x0050, gdcm::VR::DS, formatDecimal(v.spacing[2] * 1e3, 10));
    setText(ds, 0x0020, 0x000d, gdcm::VR::UI, uids.study);
    setText(ds, 0x0020, 0x000e, gdcm::VR::UI, uids.series);
    setText(ds, 0x0020, 0x0052, gdcm::VR::UI, uids.frame);
    setText(ds, 0x0020, 0x0011, gdcm::VR::IS, "1");
    setText(ds, 0x0020, 0x0013, gdcm::VR::IS, std::to_string(k + 1));
    setText(ds, 0x0020, 0x0032, gdcm::VR::DS, decimalList({ipp[0], ipp[1], ipp[2]}));
    setText(ds, 0x0020, 0x0037, gdcm::VR::DS, decimalList({iop[0], iop[1], iop[2], iop[3], iop[4], iop[5]}));
    setText(ds, 0x0028, 0x0004, gdcm::VR::CS, "MONOCHROME2");
    setText(ds, 0x0028, 0x0030, gdcm::VR::DS, decimalList({v.spacing[1] * 1e3, v.spacing[0] * 1e3}));
    writer.SetFileName(path.c_str());
    if (!writer.Write()) return Error{path, "GDCM could not write the slice"};
    return {};
}

} // namespace

Status writeDicomSeries(const Volume& volume, const std::string& folder, const DicomWriteOptions& options)
{
    if (auto s = checkVolume(volume, folder); !s) return s;
    const Eigen::Matrix3d& d = volume.direction;
    if ((d.col(0).cross(d.col(1)) - d.col(2)).norm() > 1e-4)
        return Error{folder, "the volume's k axis is not i x j (a left-handed volume cannot be a DICOM stack)"};
    std::error_code ec;
    fs::create_directories(folder, ec);
    if (ec) return Error{folder, "cannot be created (" + ec.message() + ")"};
    gdcm::UIDGenerator uid;
    SeriesUids uids;
    uids.study = uid.Generate();
    uids.series = uid.Generate();
    uids.frame = uid.Generate();
    for (int k = 0; k < volume.dims[2]; ++k) {
        char name[32];
        std::snprintf(name, sizeof name, "slice_%04d.dcm", k);
        if (auto s = writeSlice(volume, k, (fs::path(folder) / name).string(), uids, options); !s) return s;
    }
    return {};
}

} // namespace ns::imaging
