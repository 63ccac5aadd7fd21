#include "core/imaging/voxel_data.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <zlib.h>

namespace ns::imaging {

namespace {

template <class T> T loadElement(const std::uint8_t* p, bool bigEndian)
{
    std::uint8_t b[sizeof(T)];
    std::memcpy(b, p, sizeof(T));
    const bool swap = bigEndian != (std::endian::native == std::endian::big);
    if (swap) {
        for (std::size_t i = 0; i < sizeof(T) / 2; ++i)
            std::swap(b[i], b[sizeof(T) - 1 - i]);
    }
    T v;
    std::memcpy(&v, b, sizeof(T));
    return v;
}

double elementValue(const std::uint8_t* p, const DataLayout& l)
{
    switch (l.type) {
    case VoxelType::Int8: return static_cast<double>(static_cast<std::int8_t>(*p));
    case VoxelType::UInt8: return static_cast<double>(*p);
    case VoxelType::Int16: return loadElement<std::int16_t>(p, l.bigEndian);
    case VoxelType::UInt16: return loadElement<std::uint16_t>(p, l.bigEndian);
    case VoxelType::Int32: return loadElement<std::int32_t>(p, l.bigEndian);
    case VoxelType::UInt32: return loadElement<std::uint32_t>(p, l.bigEndian);
    case VoxelType::Float32: return loadElement<float>(p, l.bigEndian);
    case VoxelType::Float64: return loadElement<double>(p, l.bigEndian);
    }
    return 0;
}

} // namespace

Result<std::string> readFilePrefix(const std::string& path, std::size_t maxBytes)
{
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) return Error{path, "is a folder, not a file"};
    std::ifstream in(path, std::ios::binary);
    if (!in) return Error{path, "cannot be opened"};
    std::string text(maxBytes, '\0');
    in.read(text.data(), static_cast<std::streamsize>(maxBytes));
    text.resize(static_cast<std::size_t>(in.gcount()));
    return text;
}

Result<std::vector<std::int16_t>> convertVoxels(std::span<const std::uint8_t> bytes, const DataLayout& layout,
                                                std::size_t count, const std::string& what)
{
    const std::size_t size = voxelTypeSize(layout.type);
    if (bytes.size() < count * size)
        return Error{what, "truncated data: " + std::to_string(bytes.size()) + " bytes, the header needs " +
                               std::to_string(count * size)};
    std::vector<std::int16_t> out(count);
    for (std::size_t n = 0; n < count; ++n) {
        const double v = elementValue(bytes.data() + n * size, layout);
        if (!std::isfinite(v)) return Error{what, "voxel " + std::to_string(n) + " is not a finite number"};
        const double r = std::round(v);
        if (r < std::numeric_limits<std::int16_t>::min() || r > std::numeric_limits<std::int16_t>::max())
            return Error{what, "voxel " + std::to_string(n) + " value " + std::to_string(r) +
                                   " does not fit a 16-bit signed voxel"};
        out[n] = static_cast<std::int16_t>(r);
    }
    return out;
}

Result<std::vector<std::uint8_t>> inflateExactly(std::span<const std::uint8_t> compressed, std::size_t expected,
                                                 const std::string& what)
{
    std::vector<std::uint8_t> out(expected);
    z_stream z{};
    if (inflateInit2(&z, 15 + 32) != Z_OK) return Error{what, "zlib cannot start"};
    z.next_in = const_cast<Bytef*>(compressed.data());
    z.avail_in = static_cast<uInt>(std::min<std::size_t>(compressed.size(), std::numeric_limits<uInt>::max()));
    z.next_out = out.data();
    z.avail_out = static_cast<uInt>(expected);
    const int rc = inflate(&z, Z_FINISH);
    const std::size_t produced = expected - z.avail_out;
    inflateEnd(&z);
    if (rc == Z_STREAM_END && produced == expected) return out;
    if (rc == Z_BUF_ERROR && z.avail_out == 0)
        return Error{what,
                     "the compressed data hold more than the " + std::to_string(expected) + " bytes the header gives"};
    if (rc == Z_BUF_ERROR || (rc == Z_STREAM_END && produced < expected))
        return Error{what, "truncated data: the compressed stream gives " + std::to_string(produced) +
                               " bytes, the header needs " + std::to_string(expected)};
    return Error{what, std::string("corrupt compressed data (zlib: ") + (z.msg ? z.msg : "error") + ")"};
}

Result<Volume> readHeaderedVolume(const std::string& path, HeaderParser parse)
{
    constexpr std::size_t kMaxHeaderBytes = 64 * 1024;
    auto text = readFilePrefix(path, kMaxHeaderBytes);
    if (!text) return text.error();
    auto header = parse(*text, path);
    if (!header) return header.error();
    std::string dataPath = path;
    if (!header->layout.dataFile.empty()) {
        std::filesystem::path p(header->layout.dataFile);
        dataPath = p.is_absolute() ? p.string() : (std::filesystem::path(path).parent_path() / p).string();
    }
    Volume v = std::move(header->volume);
    auto voxels = loadVoxels(dataPath, header->layout, v.voxelCount());
    if (!voxels) return voxels.error();
    v.voxels = std::move(*voxels);
    if (auto s = checkVolume(v, path); !s) return s.error();
    return v;
}

Result<std::vector<std::int16_t>> loadVoxels(const std::string& path, const DataLayout& layout, std::size_t count)
{
    std::error_code ec;
    const auto fileSize = std::filesystem::file_size(path, ec);
    if (ec) return Error{path, "cannot be read (" + ec.message() + ")"};
    if (layout.dataOffset > fileSize)
        return Error{path, "truncated data: the data start at byte " + std::to_string(layout.dataOffset) + " of a " +
                               std::to_string(fileSize) + "-byte file"};
    const std::uint64_t available = fileSize - layout.dataOffset;
    const std::size_t rawBytes = count * voxelTypeSize(layout.type);
    std::uint64_t toRead = rawBytes;
    if (layout.encoding == DataEncoding::Zlib) toRead = layout.compressedSize > 0 ? layout.compressedSize : available;
    if (toRead > available)
        return Error{path, "truncated data: " + std::to_string(available) + " bytes after the header, " +
                               std::to_string(toRead) + " needed"};
    if (toRead > kMaxVolumeBytes) return Error{path, "the data are larger than 2 GiB (refused)"};
    std::vector<std::uint8_t> bytes(static_cast<std::size_t>(toRead));
    std::ifstream in(path, std::ios::binary);
    in.seekg(static_cast<std::streamoff>(layout.dataOffset));
    in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(toRead));
    if (!in) return Error{path, "read error in the data"};
    if (layout.encoding == DataEncoding::Zlib) {
        auto raw = inflateExactly(bytes, rawBytes, path);
        if (!raw) return raw.error();
        return convertVoxels(*raw, layout, count, path);
    }
    return convertVoxels(bytes, layout, count, path);
}

std::vector<std::uint8_t> deflateBytes(std::span<const std::uint8_t> bytes, bool gzip)
{
    z_stream z{};
    deflateInit2(&z, 6, Z_DEFLATED, gzip ? 15 + 16 : 15, 8, Z_DEFAULT_STRATEGY);
    std::vector<std::uint8_t> out(deflateBound(&z, static_cast<uLong>(bytes.size())) + 32);
    z.next_in = const_cast<Bytef*>(bytes.data());
    z.avail_in = static_cast<uInt>(bytes.size());
    z.next_out = out.data();
    z.avail_out = static_cast<uInt>(out.size());
    deflate(&z, Z_FINISH);
    out.resize(z.total_out);
    deflateEnd(&z);
    return out;
}

} // namespace ns::imaging
