#include "core/imaging/metaimage_io.hpp"

#include "core/imaging/header_text.hpp"
#include "core/text/number_text.hpp"

#include <cmath>
#include <optional>

namespace ns::imaging {

namespace {

struct MetaFields {
    std::optional<std::vector<double>> dimSize;
    std::optional<std::vector<double>> spacing;
    std::optional<std::vector<double>> offset;
    std::optional<std::vector<double>> matrix;
    std::optional<VoxelType> type;
    std::optional<std::string> dataFile;
    bool bigEndian = false;
    bool compressed = false;
    std::uint64_t compressedSize = 0;
    std::uint64_t headerSize = 0;
    std::string modality = "OT";
};

std::optional<VoxelType> metaType(const std::string& t)
{
    if (t == "MET_CHAR") return VoxelType::Int8;
    if (t == "MET_UCHAR") return VoxelType::UInt8;
    if (t == "MET_SHORT") return VoxelType::Int16;
    if (t == "MET_USHORT") return VoxelType::UInt16;
    if (t == "MET_INT") return VoxelType::Int32;
    if (t == "MET_UINT") return VoxelType::UInt32;
    if (t == "MET_FLOAT") return VoxelType::Float32;
    if (t == "MET_DOUBLE") return VoxelType::Float64;
    return std::nullopt;
}

Result<bool> boolValue(std::string_view v, const std::string& field)
{
    const std::string b = lowerAscii(v);
    if (b == "true" || b == "1") return true;
    if (b == "false" || b == "0") return false;
    return Error{field, quoteToken(v) + " is neither True nor False"};
}

Status unsignedValue(std::string_view v, const std::string& field, std::uint64_t& out)
{
    std::string reason;
    const auto n = parseUnsigned(v, 0, std::uint64_t{1} << 40, &reason);
    if (!n) return Error{field, quoteToken(v) + " " + reason};
    out = *n;
    return {};
}

Status numbersField(std::string_view v, std::size_t count, const std::string& field,
                    std::optional<std::vector<double>>& out)
{
    auto n = numbersIn(v, count, field);
    if (!n) return n.error();
    out = *n;
    return {};
}

Status parseField(MetaFields& f, const std::string& key, std::string_view v, const std::string& what)
{
    const std::string field = what + ": " + key;
    if (key == "objecttype") {
        if (lowerAscii(v) != "image") return Error{field, quoteToken(v) + " is not an Image"};
    } else if (key == "ndims") {
        if (v != "3") return Error{field, quoteToken(v) + " (only 3 dimensions are supported)"};
    } else if (key == "dimsize") {
        return numbersField(v, 3, field, f.dimSize);
    } else if (key == "elementspacing") {
        return numbersField(v, 3, field, f.spacing);
    } else if (key == "offset" || key == "position" || key == "origin") {
        return numbersField(v, 3, field, f.offset);
    } else if (key == "transformmatrix" || key == "rotation" || key == "orientation") {
        return numbersField(v, 9, field, f.matrix);
    } else if (key == "elementtype") {
        f.type = metaType(std::string(v));
        if (!f.type) return Error{field, "unknown element type " + quoteToken(v)};
    } else if (key == "elementbyteordermsb" || key == "binarydatabyteordermsb") {
        auto b = boolValue(v, field);
        if (!b) return b.error();
        f.bigEndian = *b;
    } else if (key == "compresseddata") {
        auto b = boolValue(v, field);
        if (!b) return b.error();
        f.compressed = *b;
    } else if (key == "compresseddatasize") {
        return unsignedValue(v, field, f.compressedSize);
    } else if (key == "headersize") {
        return unsignedValue(v, field + " (only >= 0 is supported)", f.headerSize);
    } else if (key == "elementnumberofchannels") {
        if (v != "1") return Error{field, "only one channel is supported"};
    } else if (key == "modality") {
        f.modality = v == "MET_MOD_CT" ? "CT" : v == "MET_MOD_MR" ? "MR" : "OT";
    } else if (key == "elementdatafile") {
        if (v.empty()) return Error{field, "is empty"};
        if (lowerAscii(v.substr(0, 4)) == "list" || v.find('%') != std::string_view::npos)
            return Error{field, "lists of data files are not supported"};
        f.dataFile = std::string(v);
    }
    return {};
}

Status fillGeometry(const MetaFields& f, Volume& v, const std::string& what)
{
    if (!f.dimSize) return Error{what, "no DimSize"};
    if (!f.type) return Error{what, "no ElementType"};
    if (auto s = setVolumeDimensions(*f.dimSize, "DimSize", voxelTypeSize(*f.type), what, v); !s) return s;
    for (int a = 0; a < 3; ++a) {
        if (f.spacing) v.spacing[a] = (*f.spacing)[static_cast<std::size_t>(a)] * 1e-3;
        if (f.offset) v.origin[a] = (*f.offset)[static_cast<std::size_t>(a)] * 1e-3;
        for (int r = 0; r < 3 && f.matrix; ++r)
            v.direction(r, a) = (*f.matrix)[static_cast<std::size_t>(3 * a + r)];
    }
    const Eigen::Matrix3d gram = v.direction.transpose() * v.direction;
    if (!((gram - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= 1e-4))
        return Error{what, "TransformMatrix is not a rotation (orthonormal rows)"};
    for (int a = 0; a < 3; ++a)
        if (!(v.spacing[a] > 0)) return Error{what, "ElementSpacing must be > 0"};
    return {};
}

} // namespace

Result<VolumeHeader> parseMetaImageHeader(std::string_view text, const std::string& what)
{
    MetaFields f;
    std::size_t pos = 0;
    std::size_t lineNo = 0;
    while (pos < text.size() && !f.dataFile) {
        const std::size_t nl = text.find('\n', pos);
        std::string_view line = text.substr(pos, nl == std::string_view::npos ? nl : nl - pos);
        pos = nl == std::string_view::npos ? text.size() : nl + 1;
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        ++lineNo;
        if (trimBlanks(line).empty()) continue;
        const std::size_t eq = line.find('=');
        if (eq == std::string_view::npos)
            return Error{what,
                         "header line " + std::to_string(lineNo) + " " + quoteToken(line) + " is not 'Key = Value'"};
        const std::string key = lowerAscii(trimBlanks(line.substr(0, eq)));
        if (lineNo == 1 && key != "objecttype" && key != "ndims")
            return Error{what, "not a MetaImage file (it starts with neither ObjectType nor NDims)"};
        if (auto s = parseField(f, key, trimBlanks(line.substr(eq + 1)), what); !s) return s.error();
    }
    if (!f.dataFile) return Error{what, "no ElementDataFile (the header does not end)"};
    VolumeHeader h;
    if (auto s = fillGeometry(f, h.volume, what); !s) return s.error();
    h.volume.modality = f.modality;
    h.layout.type = *f.type;
    h.layout.bigEndian = f.bigEndian;
    h.layout.encoding = f.compressed ? DataEncoding::Zlib : DataEncoding::Raw;
    h.layout.compressedSize = f.compressedSize;
    const bool local = lowerAscii(*f.dataFile) == "local";
    h.layout.dataFile = local ? std::string() : *f.dataFile;
    h.layout.dataOffset = local ? pos : f.headerSize;
    return h;
}

Result<Volume> readMetaImage(const std::string& path)
{
    return readHeaderedVolume(path, &parseMetaImageHeader);
}

} // namespace ns::imaging
