#pragma once
// A small CANopen object dictionary for the simulated nodes: fixed capacity, values up to
// 32 bits, access rights, value ranges, and which objects a reset communication restores.
// read()/write() return 0 or the CiA 301 abort code the SDO server sends back.
#include <array>
#include <cstddef>
#include <cstdint>

namespace ns::sim {

enum class OdAccess : std::uint8_t { ReadOnly, ReadWrite, WriteOnly };

struct OdEntry {
    std::uint16_t index = 0;
    std::uint8_t subIndex = 0;
    std::uint8_t size = 4; ///< bytes: 1, 2 or 4
    OdAccess access = OdAccess::ReadWrite;
    bool isSigned = false;
    bool communication = false;               ///< restored to its default by reset communication
    std::int64_t min = 0, max = 0xFFFFFFFFLL; ///< valid range of the value (signed or unsigned as the type)
    std::uint32_t defaultValue = 0;
    std::uint32_t value = 0;
};

class ObjectDictionary {
public:
    static constexpr std::size_t kCapacity = 40;

    /// Adds an object (construction time); returns false when full or already present.
    bool add(const OdEntry& e);
    bool add(std::uint16_t index, std::uint8_t sub, std::uint8_t size, OdAccess access, std::uint32_t value,
             bool isSigned = false, bool communication = false);
    /// Restricts the accepted range of an object (min/max as the object's signedness).
    void setRange(std::uint16_t index, std::uint8_t sub, std::int64_t min, std::int64_t max);

    /// SDO upload: 0 or an abort code (no object, no sub-index, write-only).
    std::uint32_t read(std::uint16_t index, std::uint8_t sub, std::uint32_t& value, std::uint8_t& size) const;
    /// SDO download with the size the client indicated: 0 or an abort code (no object, no
    /// sub-index, read-only, length mismatch, value too high / too low).
    std::uint32_t write(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size);

    /// Device-internal access (no rights checked). get of a missing object returns 0.
    std::uint32_t get(std::uint16_t index, std::uint8_t sub = 0) const;
    std::int32_t getSigned(std::uint16_t index, std::uint8_t sub = 0) const;
    void set(std::uint16_t index, std::uint8_t sub, std::uint32_t value);
    bool has(std::uint16_t index, std::uint8_t sub = 0) const;

    void resetCommunication(); ///< communication objects back to their defaults
    void resetAll();           ///< every object back to its default

    std::size_t size() const { return count_; }

private:
    OdEntry* find(std::uint16_t index, std::uint8_t sub);
    const OdEntry* find(std::uint16_t index, std::uint8_t sub) const;
    bool indexExists(std::uint16_t index) const;

    std::array<OdEntry, kCapacity> entries_{};
    std::size_t count_ = 0;
};

/// Value of `size` bytes interpreted as the object's type.
std::int64_t odInterpret(std::uint32_t raw, std::uint8_t size, bool isSigned);

} // namespace ns::sim
