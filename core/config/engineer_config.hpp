#pragma once
// The "engineer" section of the rig configuration: the engineer PIN, stored only as its
// PBKDF2-HMAC-SHA256 hash with its salt and iteration count:
//   "engineer": {"pin_pbkdf2_sha256": "<64 hex>", "salt_hex": "<hex, 8..64 bytes>", "iterations": N}
// Without the section the engineer role cannot be entered. Edge code (allocates); fromRoot and
// forPin return an Error naming the field and the reason, fromJson (the section reader) throws
// ConfigError inside the configuration implementation (rig::validateRigConfig, fromRoot).
#include "core/config/json_reader.hpp"
#include "core/config/pin_hash.hpp"

#include <optional>
#include <string>
#include <string_view>

namespace ns {

struct EngineerConfig {
    static constexpr std::uint32_t kMinIterations = 1000;
    static constexpr std::uint32_t kMaxIterations = 10'000'000;
    static constexpr std::uint32_t kDefaultIterations = 50'000;
    static constexpr std::size_t kHashBytes = 32;
    static constexpr std::size_t kMinSaltBytes = 8, kMaxSaltBytes = 64;
    static constexpr std::size_t kMinPinDigits = 4, kMaxPinDigits = 12;

    Bytes pinHash; ///< PBKDF2-HMAC-SHA256(pin, salt, iterations), kHashBytes
    Bytes salt;    ///< kMinSaltBytes..kMaxSaltBytes
    std::uint32_t iterations = kDefaultIterations;

    /// Reads and checks the section (unknown keys refused).
    static EngineerConfig fromJson(const JsonReader& section);
    /// The root's "engineer" section; nullopt when the configuration has none; an Error when it is invalid.
    static Result<std::optional<EngineerConfig>> fromRoot(const Json& root);
    /// A new entry for `pin` with the given salt; an Error when the PIN fails pinProblem(), the
    /// salt or the iteration count is out of range.
    static Result<EngineerConfig> forPin(std::string_view pin, Bytes salt,
                                         std::uint32_t iterations = kDefaultIterations);

    /// Hashes `pin` and compares with the stored hash in constant time.
    bool verifyPin(std::string_view pin) const;
    Json toJson() const;
};

/// Why `pin` cannot be an engineer PIN ("" when it can): digits only, kMinPinDigits..kMaxPinDigits.
std::string pinProblem(std::string_view pin);

/// `size` bytes from the operating system's random source (std::random_device).
Bytes randomSalt(std::size_t size = 16);

} // namespace ns
