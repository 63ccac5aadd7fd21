#include "hardware/sim/object_dictionary.hpp"

#include "hardware/canopen/sdo_client.hpp"

namespace ns::sim {

std::int64_t odInterpret(std::uint32_t raw, std::uint8_t size, bool isSigned)
{
    const unsigned bits = 8u * size;
    const std::uint32_t masked = bits >= 32 ? raw : (raw & ((1u << bits) - 1u));
    if (!isSigned) return static_cast<std::int64_t>(masked);
    if (bits >= 32) return static_cast<std::int32_t>(masked);
    const std::uint32_t sign = 1u << (bits - 1);
    return static_cast<std::int64_t>(masked ^ sign) - static_cast<std::int64_t>(sign);
}

bool ObjectDictionary::add(const OdEntry& e)
{
    if (count_ == kCapacity || find(e.index, e.subIndex)) return false;
    entries_[count_++] = e;
    return true;
}

bool ObjectDictionary::add(std::uint16_t index, std::uint8_t sub, std::uint8_t size, OdAccess access,
                           std::uint32_t value, bool isSigned, bool communication)
{
    OdEntry e;
    e.index = index;
    e.subIndex = sub;
    e.size = size;
    e.access = access;
    e.isSigned = isSigned;
    e.communication = communication;
    const unsigned bits = 8u * size;
    if (isSigned) {
        e.min = -(std::int64_t{1} << (bits - 1));
        e.max = (std::int64_t{1} << (bits - 1)) - 1;
    } else {
        e.min = 0;
        e.max = (std::int64_t{1} << bits) - 1;
    }
    e.defaultValue = value;
    e.value = value;
    return add(e);
}

void ObjectDictionary::setRange(std::uint16_t index, std::uint8_t sub, std::int64_t min, std::int64_t max)
{
    if (OdEntry* e = find(index, sub)) {
        e->min = min;
        e->max = max;
    }
}

OdEntry* ObjectDictionary::find(std::uint16_t index, std::uint8_t sub)
{
    for (std::size_t i = 0; i < count_; ++i)
        if (entries_[i].index == index && entries_[i].subIndex == sub) return &entries_[i];
    return nullptr;
}

const OdEntry* ObjectDictionary::find(std::uint16_t index, std::uint8_t sub) const
{
    for (std::size_t i = 0; i < count_; ++i)
        if (entries_[i].index == index && entries_[i].subIndex == sub) return &entries_[i];
    return nullptr;
}

bool ObjectDictionary::indexExists(std::uint16_t index) const
{
    for (std::size_t i = 0; i < count_; ++i)
        if (entries_[i].index == index) return true;
    return false;
}

std::uint32_t ObjectDictionary::read(std::uint16_t index, std::uint8_t sub, std::uint32_t& value,
                                     std::uint8_t& size) const
{
    const OdEntry* e = find(index, sub);
    if (!e) return indexExists(index) ? canopen::kSdoAbortNoSubIndex : canopen::kSdoAbortNoObject;
    if (e->access == OdAccess::WriteOnly) return canopen::kSdoAbortWriteOnly;
    value = e->value;
    size = e->size;
    return 0;
}

std::uint32_t ObjectDictionary::write(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size)
{
    OdEntry* e = find(index, sub);
    if (!e) return indexExists(index) ? canopen::kSdoAbortNoSubIndex : canopen::kSdoAbortNoObject;
    if (e->access == OdAccess::ReadOnly) return canopen::kSdoAbortReadOnly;
    if (size != e->size) return canopen::kSdoAbortLength;
    const std::int64_t v = odInterpret(value, size, e->isSigned);
    if (v > e->max) return canopen::kSdoAbortValueTooHigh;
    if (v < e->min) return canopen::kSdoAbortValueTooLow;
    e->value = size >= 4 ? value : (value & ((1u << (8u * size)) - 1u));
    return 0;
}

std::uint32_t ObjectDictionary::get(std::uint16_t index, std::uint8_t sub) const
{
    const OdEntry* e = find(index, sub);
    return e ? e->value : 0;
}

std::int32_t ObjectDictionary::getSigned(std::uint16_t index, std::uint8_t sub) const
{
    const OdEntry* e = find(index, sub);
    return e ? static_cast<std::int32_t>(odInterpret(e->value, e->size, e->isSigned)) : 0;
}

void ObjectDictionary::set(std::uint16_t index, std::uint8_t sub, std::uint32_t value)
{
    if (OdEntry* e = find(index, sub)) e->value = e->size >= 4 ? value : (value & ((1u << (8u * e->size)) - 1u));
}

bool ObjectDictionary::has(std::uint16_t index, std::uint8_t sub) const
{
    return find(index, sub) != nullptr;
}

void ObjectDictionary::resetCommunication()
{
    for (std::size_t i = 0; i < count_; ++i)
        if (entries_[i].communication) entries_[i].value = entries_[i].defaultValue;
}

void ObjectDictionary::resetAll()
{
    for (std::size_t i = 0; i < count_; ++i)
        entries_[i].value = entries_[i].defaultValue;
}

} // namespace ns::sim
