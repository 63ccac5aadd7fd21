#pragma once
// Big-endian fields of OpenIGTLink (internal to hardware/igtl): writers append, the reader is
// bounds-checked (past the end it reads zeros and remembers it).
#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace ns::igtl {

inline void putU16(std::vector<std::uint8_t>& out, std::uint16_t v)
{
    out.push_back(static_cast<std::uint8_t>(v >> 8));
    out.push_back(static_cast<std::uint8_t>(v));
}

inline void putU32(std::vector<std::uint8_t>& out, std::uint32_t v)
{
    for (int shift = 24; shift >= 0; shift -= 8)
        out.push_back(static_cast<std::uint8_t>(v >> shift));
}

inline void putU64(std::vector<std::uint8_t>& out, std::uint64_t v)
{
    for (int shift = 56; shift >= 0; shift -= 8)
        out.push_back(static_cast<std::uint8_t>(v >> shift));
}

inline void putF32(std::vector<std::uint8_t>& out, float v)
{
    putU32(out, std::bit_cast<std::uint32_t>(v));
}

/// `text` cut to `size` bytes and NUL-padded to exactly `size`.
inline void putFixedText(std::vector<std::uint8_t>& out, std::string_view text, std::size_t size)
{
    const std::size_t n = std::min(text.size(), size);
    out.insert(out.end(), text.begin(), text.begin() + static_cast<std::ptrdiff_t>(n));
    out.insert(out.end(), size - n, 0);
}

class WireReader {
public:
    explicit WireReader(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}

    std::uint8_t u8() { return static_cast<std::uint8_t>(take(1)); }
    std::uint16_t u16() { return static_cast<std::uint16_t>(take(2)); }
    std::uint32_t u32() { return static_cast<std::uint32_t>(take(4)); }
    std::uint64_t u64() { return take(8); }
    double f32() { return static_cast<double>(std::bit_cast<float>(u32())); }
    /// A NUL-padded field of `size` bytes: the text before the first NUL (all of it without one).
    std::string fixedText(std::size_t size)
    {
        const std::size_t n = std::min(size, bytes_.size() - pos_);
        const char* p = reinterpret_cast<const char*>(bytes_.data() + pos_);
        const std::size_t len = static_cast<std::size_t>(std::find(p, p + n, '\0') - p);
        pos_ += n;
        overrun_ = overrun_ || n < size;
        return std::string(p, len);
    }
    std::size_t position() const { return pos_; }
    bool overrun() const { return overrun_; }

private:
    std::uint64_t take(std::size_t n)
    {
        if (bytes_.size() - pos_ < n) {
            overrun_ = true;
            pos_ = bytes_.size();
            return 0;
        }
        std::uint64_t v = 0;
        for (std::size_t i = 0; i < n; ++i)
            v = (v << 8) | bytes_[pos_ + i];
        pos_ += n;
        return v;
    }

    std::span<const std::uint8_t> bytes_;
    std::size_t pos_ = 0;
    bool overrun_ = false;
};

} // namespace ns::igtl
