#include "core/config/engineer_config.hpp"

#include <random>

namespace ns {

EngineerConfig EngineerConfig::fromJson(const JsonReader& section)
{
    for (auto it = section.json().begin(); it != section.json().end(); ++it) {
        const std::string& k = it.key();
        if (k != "pin_pbkdf2_sha256" && k != "salt_hex" && k != "iterations") {
            section.fail(k, "unknown key (the engineer section has pin_pbkdf2_sha256, salt_hex, iterations)");
        }
    }
    EngineerConfig c;
    const auto hexField = [&](const char* key, std::size_t minBytes, std::size_t maxBytes) {
        const std::string text = section.string(key);
        const std::optional<Bytes> bytes = fromHex(text);
        if (!bytes) section.fail(key, "\"" + text + "\" is not hexadecimal text of whole bytes");
        if (bytes->size() < minBytes || bytes->size() > maxBytes) {
            section.fail(key, std::to_string(bytes->size()) + " bytes, expected " +
                                  (minBytes == maxBytes ? std::to_string(minBytes)
                                                        : std::to_string(minBytes) + ".." + std::to_string(maxBytes)));
        }
        return *bytes;
    };
    c.pinHash = hexField("pin_pbkdf2_sha256", kHashBytes, kHashBytes);
    c.salt = hexField("salt_hex", kMinSaltBytes, kMaxSaltBytes);
    c.iterations = static_cast<std::uint32_t>(section.integer("iterations", kMinIterations, kMaxIterations));
    return c;
}

Result<std::optional<EngineerConfig>> EngineerConfig::fromRoot(const Json& root)
{
    return configResult([&]() -> std::optional<EngineerConfig> {
        const JsonReader r(root, "");
        if (!r.has("engineer")) return std::nullopt;
        return fromJson(r.object("engineer"));
    });
}

Result<EngineerConfig> EngineerConfig::forPin(std::string_view pin, Bytes salt, std::uint32_t iterations)
{
    if (const std::string p = pinProblem(pin); !p.empty()) return Error{"engineer.pin", p};
    if (salt.size() < kMinSaltBytes || salt.size() > kMaxSaltBytes)
        return Error{"engineer.salt_hex", "the salt must have 8..64 bytes"};
    if (iterations < kMinIterations || iterations > kMaxIterations)
        return Error{"engineer.iterations", "iterations out of range [1000, 10000000]"};
    EngineerConfig c;
    c.salt = std::move(salt);
    c.iterations = iterations;
    c.pinHash = pbkdf2HmacSha256(pin, c.salt, c.iterations, kHashBytes);
    return c;
}

bool EngineerConfig::verifyPin(std::string_view pin) const
{
    return constantTimeEqual(pbkdf2HmacSha256(pin, salt, iterations, kHashBytes), pinHash);
}

Json EngineerConfig::toJson() const
{
    return Json{{"pin_pbkdf2_sha256", toHex(pinHash)}, {"salt_hex", toHex(salt)}, {"iterations", iterations}};
}

std::string pinProblem(std::string_view pin)
{
    for (char ch : pin)
        if (ch < '0' || ch > '9') return "the PIN must consist of digits only";
    if (pin.size() < EngineerConfig::kMinPinDigits) return "the PIN must have at least 4 digits";
    if (pin.size() > EngineerConfig::kMaxPinDigits) return "the PIN must have at most 12 digits";
    return {};
}

Bytes randomSalt(std::size_t size)
{
    std::random_device rd;
    Bytes salt(size);
    for (auto& b : salt)
        b = static_cast<std::uint8_t>(rd() & 0xFF);
    return salt;
}

} // namespace ns
