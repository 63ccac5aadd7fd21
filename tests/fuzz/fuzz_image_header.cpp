// The NRRD and MetaImage header parsers (core/imaging), from memory: byte 0 chooses the parser
// (bit 0 clear: NRRD, set: MetaImage), the rest is the file's first bytes. A refusal must say
// why; an accepted header must describe a volume the loader can allocate (dims >= 1 and under
// 2 GiB, spacing positive and finite, origin finite, direction orthonormal, data offset inside
// the text for MetaImage's attached data).
#include "core/imaging/metaimage_io.hpp"
#include "core/imaging/nrrd_io.hpp"
#include "fuzz_support.hpp"

#include <cmath>
#include <cstdint>
#include <string_view>

using namespace ns;
using namespace ns::imaging;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    if (size < 1) return 0;
    const std::string_view text(reinterpret_cast<const char*>(data + 1), size - 1);
    const bool meta = (data[0] & 1) != 0;
    auto header = meta ? parseMetaImageHeader(text, "fuzz.mha") : parseNrrdHeader(text, "fuzz.nrrd");
    if (!header) {
        NS_FUZZ_CHECK(!header.error().why.empty());
        NS_FUZZ_CHECK(header.error().message().find("fuzz.") == 0);
        return 0;
    }
    const Volume& v = header->volume;
    std::uint64_t count = 1;
    for (int a = 0; a < 3; ++a) {
        NS_FUZZ_CHECK(v.dims[static_cast<std::size_t>(a)] >= 1);
        count *= static_cast<std::uint64_t>(v.dims[static_cast<std::size_t>(a)]);
        NS_FUZZ_CHECK(std::isfinite(v.spacing[a]) && v.spacing[a] > 0);
    }
    NS_FUZZ_CHECK(count * voxelTypeSize(header->layout.type) <= kMaxVolumeBytes);
    NS_FUZZ_CHECK(count * 2 <= kMaxVolumeBytes);
    NS_FUZZ_CHECK(v.origin.allFinite());
    NS_FUZZ_CHECK(((v.direction.transpose() * v.direction) - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-3);
    // A MetaImage's LOCAL data start right after its last header line (NRRD's may skip bytes).
    if (header->layout.dataFile.empty() && meta) NS_FUZZ_CHECK(header->layout.dataOffset <= text.size());
    NS_FUZZ_CHECK(!v.patientOrientation().empty());
    return 0;
}
