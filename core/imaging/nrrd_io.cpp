#include "core/imaging/nrrd_io.hpp"

#include "core/imaging/header_text.hpp"
#include "core/text/number_text.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <optional>

namespace ns::imaging {

namespace {

struct NrrdFields {
    std::optional<int> dimension;
    std::optional<VoxelType> type;
    std::optional<std::vector<double>> sizes;
    std::optional<std::vector<double>> spacings;
    std::optional<std::vector<std::vector<double>>> directions;
    std::optional<std::vector<double>> origin;
    std::string space; // "", "LPS", "RAS", "LAS"
    bool bigEndian = false;
    bool endianGiven = false;
    DataEncoding encoding = DataEncoding::Raw;
    bool encodingGiven = false;
    std::string dataFile;
    std::uint64_t byteSkip = 0;
    std::string modality = "OT";
};

std::optional<VoxelType> nrrdType(const std::string& t)
{
    if (t == "signed char" || t == "int8" || t == "int8_t") return VoxelType::Int8;
    if (t == "uchar" || t == "unsigned char" || t == "uint8" || t == "uint8_t") return VoxelType::UInt8;
    if (t == "short" || t == "short int" || t == "signed short" || t == "signed short int" || t == "int16" ||
        t == "int16_t")
        return VoxelType::Int16;
    if (t == "ushort" || t == "unsigned short" || t == "unsigned short int" || t == "uint16" || t == "uint16_t")
        return VoxelType::UInt16;
    if (t == "int" || t == "signed int" || t == "int32" || t == "int32_t") return VoxelType::Int32;
    if (t == "uint" || t == "unsigned int" || t == "uint32" || t == "uint32_t") return VoxelType::UInt32;
    if (t == "float") return VoxelType::Float32;
    if (t == "double") return VoxelType::Float64;
    return std::nullopt;
}

std::optional<std::string> nrrdSpace(const std::string& s)
{
    if (s == "left-posterior-superior" || s == "lps") return "LPS";
    if (s == "right-anterior-superior" || s == "ras") return "RAS";
    if (s == "left-anterior-superior" || s == "las") return "LAS";
    return std::nullopt;
}

Status unsignedField(std::string_view value, const std::string& field, std::uint64_t hi, std::uint64_t& out)
{
    std::string reason;
    const auto v = parseUnsigned(value, 0, hi, &reason);
    if (!v) return Error{field, quoteToken(value) + " " + reason};
    out = *v;
    return {};
}

Status parseGeometryField(NrrdFields& f, const std::string& key, std::string_view value, const std::string& field)
{
    if (key == "sizes") {
        auto v = numbersIn(value, 0, field);
        if (!v) return v.error();
        f.sizes = *v;
    } else if (key == "spacings") {
        auto v = numbersIn(value, 0, field);
        if (!v) return v.error();
        f.spacings = *v;
    } else if (key == "space directions") {
        auto v = vectorsIn(value, field);
        if (!v) return v.error();
        f.directions = *v;
    } else if (key == "space origin") {
        auto v = vectorsIn(value, field);
        if (!v) return v.error();
        if (v->size() != 1 || v->front().size() != 3) return Error{field, "expected one vector of 3 numbers"};
        f.origin = v->front();
    } else if (key == "space") {
        const auto s = nrrdSpace(lowerAscii(value));
        if (!s) return Error{field, quoteToken(value) + " is not a supported space (LPS, RAS or LAS)"};
        f.space = *s;
    } else if (key == "space dimension") {
        if (trimBlanks(value) != "3") return Error{field, "only a 3-D space is supported"};
        if (f.space.empty()) f.space = "LPS";
    } else if (key == "space units") {
        for (std::string_view u = value; !trimBlanks(u).empty();) {
            const std::size_t q = u.find('"');
            if (q == std::string_view::npos) break;
            const std::size_t e = u.find('"', q + 1);
            if (e == std::string_view::npos) return Error{field, "an unterminated unit"};
            if (u.substr(q + 1, e - q - 1) != "mm") return Error{field, "only millimetres (\"mm\") are supported"};
            u.remove_prefix(e + 1);
        }
    }
    return {};
}

Status parseField(NrrdFields& f, const std::string& key, std::string_view value, const std::string& what)
{
    const std::string field = what + ": field '" + key + "'";
    if (key == "dimension") {
        std::uint64_t d = 0;
        if (auto s = unsignedField(value, field, 16, d); !s) return s;
        f.dimension = static_cast<int>(d);
    } else if (key == "type") {
        f.type = nrrdType(lowerAscii(value));
        if (!f.type) return Error{field, "unknown type " + quoteToken(value)};
    } else if (key == "endian") {
        const std::string e = lowerAscii(value);
        if (e != "little" && e != "big") return Error{field, quoteToken(value) + " is neither little nor big"};
        f.bigEndian = e == "big";
        f.endianGiven = true;
    } else if (key == "encoding") {
        const std::string e = lowerAscii(value);
        if (e == "raw")
            f.encoding = DataEncoding::Raw;
        else if (e == "gzip" || e == "gz")
            f.encoding = DataEncoding::Zlib;
        else
            return Error{field, "encoding " + quoteToken(value) + " is not supported (raw or gzip)"};
        f.encodingGiven = true;
    } else if (key == "data file" || key == "datafile") {
        if (value.substr(0, 5) == "LIST" || value.find('%') != std::string_view::npos)
            return Error{field, "lists of data files are not supported"};
        f.dataFile = std::string(value);
    } else if (key == "byte skip" || key == "byteskip") {
        if (auto s = unsignedField(value, field + " (only >= 0 is supported)", 1ull << 40, f.byteSkip); !s) return s;
    } else if (key == "line skip" || key == "lineskip") {
        if (trimBlanks(value) != "0") return Error{field, "only 0 is supported"};
    } else {
        return parseGeometryField(f, key, value, field);
    }
    return {};
}

Status fillGeometry(const NrrdFields& f, Volume& v, const std::string& what)
{
    if (auto s = setVolumeDimensions(*f.sizes, "sizes", voxelTypeSize(*f.type), what, v); !s) return s;
    if (f.directions) {
        if (f.directions->size() != 3) return Error{what, "'space directions' needs 3 vectors"};
        for (int a = 0; a < 3; ++a) {
            const auto& d = (*f.directions)[static_cast<std::size_t>(a)];
            if (d.size() != 3) return Error{what, "'space directions': each vector needs 3 numbers (no 'none')"};
            const Eigen::Vector3d col(d[0], d[1], d[2]);
            if (!(col.norm() > 0 && std::isfinite(col.norm())))
                return Error{what, "'space directions': a zero or too long vector"};
            v.spacing[a] = col.norm() * 1e-3;
            v.direction.col(a) = col.normalized();
        }
    } else if (f.spacings) {
        if (f.spacings->size() != 3) return Error{what, "'spacings' needs 3 numbers"};
        for (int a = 0; a < 3; ++a)
            v.spacing[a] = (*f.spacings)[static_cast<std::size_t>(a)] * 1e-3;
        if (!(v.spacing.minCoeff() > 0)) return Error{what, "'spacings' must be > 0"};
    }
    if (f.origin) v.origin = Eigen::Vector3d((*f.origin)[0], (*f.origin)[1], (*f.origin)[2]) * 1e-3;
    // RAS and LAS to LPS: x = R -> L and y = A -> P change sign.
    Eigen::Vector3d flip = Eigen::Vector3d::Ones();
    if (f.space == "RAS") flip = Eigen::Vector3d(-1, -1, 1);
    if (f.space == "LAS") flip = Eigen::Vector3d(1, -1, 1);
    v.origin = flip.asDiagonal() * v.origin;
    v.direction = flip.asDiagonal() * v.direction;
    const Eigen::Matrix3d gram = v.direction.transpose() * v.direction;
    if (!((gram - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= 1e-4))
        return Error{what, "'space directions' are not orthogonal (sheared volumes are not supported)"};
    return {};
}

Status checkRequired(const NrrdFields& f, const std::string& what)
{
    if (!f.dimension) return Error{what, "no 'dimension' field"};
    if (*f.dimension != 3) return Error{what, "dimension " + std::to_string(*f.dimension) + " (only 3 is supported)"};
    if (!f.type) return Error{what, "no 'type' field"};
    if (!f.sizes) return Error{what, "no 'sizes' field"};
    if (f.sizes->size() != 3) return Error{what, "'sizes' needs 3 numbers"};
    if (!f.encodingGiven) return Error{what, "no 'encoding' field"};
    if (!f.endianGiven && voxelTypeSize(*f.type) > 1 && f.encoding == DataEncoding::Raw)
        return Error{what, "no 'endian' field for a multi-byte type"};
    if ((f.directions || f.origin) && f.space.empty()) return Error{what, "space fields without a 'space'"};
    return {};
}

} // namespace

Result<VolumeHeader> parseNrrdHeader(std::string_view text, const std::string& what)
{
    if (text.substr(0, 7) != "NRRD000" || text.size() < 8 || text[7] < '1' || text[7] > '5')
        return Error{what, "not an NRRD file (no NRRD0001..NRRD0005 magic)"};
    NrrdFields f;
    std::size_t pos = text.find('\n');
    std::size_t headerEnd = std::string_view::npos;
    while (pos != std::string_view::npos) {
        const std::size_t start = pos + 1;
        const std::size_t nl = text.find('\n', start);
        std::string_view line = text.substr(start, nl == std::string_view::npos ? nl : nl - start);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        if (line.empty()) {
            headerEnd = nl == std::string_view::npos ? text.size() : nl + 1;
            break;
        }
        pos = nl;
        if (line.front() == '#') continue;
        if (const std::size_t kv = line.find(":="); kv != std::string_view::npos) {
            if (trimBlanks(line.substr(0, kv)) == "modality") f.modality = std::string(trimBlanks(line.substr(kv + 2)));
            continue;
        }
        const std::size_t colon = line.find(": ");
        if (colon == std::string_view::npos)
            return Error{what, "header line " + quoteToken(line) + " is not 'field: value'"};
        if (auto s =
                parseField(f, lowerAscii(trimBlanks(line.substr(0, colon))), trimBlanks(line.substr(colon + 2)), what);
            !s)
            return s.error();
        if (nl == std::string_view::npos) headerEnd = text.size();
    }
    if (auto s = checkRequired(f, what); !s) return s.error();
    if (f.dataFile.empty() && headerEnd == std::string_view::npos)
        return Error{what, "the header does not end (no blank line before the data)"};
    VolumeHeader h;
    if (auto s = fillGeometry(f, h.volume, what); !s) return s.error();
    h.volume.modality = f.modality.empty() ? "OT" : f.modality.substr(0, 16);
    h.layout.type = *f.type;
    h.layout.bigEndian = f.bigEndian;
    h.layout.encoding = f.encoding;
    h.layout.dataFile = f.dataFile;
    h.layout.dataOffset = (f.dataFile.empty() ? headerEnd : 0) + f.byteSkip;
    return h;
}

Result<Volume> readNrrd(const std::string& path)
{
    return readHeaderedVolume(path, &parseNrrdHeader);
}

Status writeNrrd(const Volume& volume, const std::string& path, bool gzip)
{
    if (auto s = checkVolume(volume, path); !s) return s;
    std::string h = "NRRD0004\n# written by needlesteer\ntype: int16\ndimension: 3\nspace: "
                    "left-posterior-superior\n";
    h += "sizes: " + std::to_string(volume.dims[0]) + " " + std::to_string(volume.dims[1]) + " " +
         std::to_string(volume.dims[2]) + "\nspace directions:";
    const auto mm = [](double m) { return formatDecimal(m * 1e3); };
    for (int a = 0; a < 3; ++a) {
        const Eigen::Vector3d d = volume.direction.col(a) * volume.spacing[a];
        h += " (" + mm(d[0]) + "," + mm(d[1]) + "," + mm(d[2]) + ")";
    }
    h += "\nkinds: domain domain domain\nendian: little\nencoding: " + std::string(gzip ? "gzip" : "raw") +
         "\nspace units: \"mm\" \"mm\" \"mm\"\nspace origin: (" + mm(volume.origin[0]) + "," + mm(volume.origin[1]) +
         "," + mm(volume.origin[2]) + ")\nmodality:=" + volume.modality + "\n\n";
    std::vector<std::uint8_t> raw(volume.voxels.size() * 2);
    for (std::size_t n = 0; n < volume.voxels.size(); ++n) {
        const auto u = static_cast<std::uint16_t>(volume.voxels[n]);
        raw[2 * n] = static_cast<std::uint8_t>(u & 0xff);
        raw[2 * n + 1] = static_cast<std::uint8_t>(u >> 8);
    }
    const std::vector<std::uint8_t> data = gzip ? deflateBytes(raw, true) : raw;
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (!out) return Error{path, "cannot be written"};
    out.write(h.data(), static_cast<std::streamsize>(h.size()));
    out.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size()));
    if (!out) return Error{path, "write error"};
    return {};
}

} // namespace ns::imaging
