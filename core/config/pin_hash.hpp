#pragma once
// SHA-256 (FIPS 180-4), HMAC-SHA256 (RFC 2104) and PBKDF2-HMAC-SHA256 (RFC 8018) for the
// engineer PIN stored hashed in the rig configuration; a constant-time comparison; hex text.
// Edge code (allocates), never on the control loop. No Qt: the CLI without the UI uses it too.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ns {

using Bytes = std::vector<std::uint8_t>;
using Sha256Digest = std::array<std::uint8_t, 32>;

Sha256Digest sha256(const std::uint8_t* data, std::size_t size);
Sha256Digest hmacSha256(const std::uint8_t* key, std::size_t keySize, const std::uint8_t* data, std::size_t size);
/// PBKDF2 with HMAC-SHA256 as the PRF; `length` bytes of derived key; iterations >= 1.
Bytes pbkdf2HmacSha256(std::string_view password, const Bytes& salt, std::uint32_t iterations, std::size_t length);

/// Equal sizes and bytes, in a time that depends only on the sizes.
bool constantTimeEqual(const Bytes& a, const Bytes& b);

std::string toHex(const std::uint8_t* data, std::size_t size);
inline std::string toHex(const Bytes& b)
{
    return toHex(b.data(), b.size());
}
/// Lower- or upper-case hex, even length; nullopt otherwise.
std::optional<Bytes> fromHex(std::string_view hex);

} // namespace ns
