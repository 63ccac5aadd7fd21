#include "core/config/pin_hash.hpp"

#include <cstring>

namespace ns {
namespace {

constexpr std::array<std::uint32_t, 64> kK = {
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
    0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
    0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
    0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
    0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
    0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
    0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};

constexpr std::uint32_t rotr(std::uint32_t x, int n)
{
    return (x >> n) | (x << (32 - n));
}

class Sha256 {
public:
    void update(const std::uint8_t* data, std::size_t size)
    {
        total_ += size;
        while (size > 0) {
            const std::size_t n = std::min(size, block_.size() - used_);
            std::memcpy(block_.data() + used_, data, n);
            used_ += n;
            data += n;
            size -= n;
            if (used_ == block_.size()) {
                compress();
                used_ = 0;
            }
        }
    }

    Sha256Digest finish()
    {
        const std::uint64_t bits = total_ * 8;
        const std::uint8_t one = 0x80;
        update(&one, 1);
        const std::uint8_t zero = 0;
        while (used_ != 56)
            update(&zero, 1);
        std::uint8_t len[8];
        for (int i = 0; i < 8; ++i)
            len[i] = static_cast<std::uint8_t>(bits >> (56 - 8 * i));
        update(len, 8);
        Sha256Digest out{};
        for (std::size_t i = 0; i < 8; ++i)
            for (std::size_t b = 0; b < 4; ++b)
                out[4 * i + b] = static_cast<std::uint8_t>(h_[i] >> (24 - 8 * b));
        return out;
    }

private:
    void compress()
    {
        std::array<std::uint32_t, 64> w{};
        for (std::size_t i = 0; i < 16; ++i)
            w[i] = (std::uint32_t{block_[4 * i]} << 24) | (std::uint32_t{block_[4 * i + 1]} << 16) |
                   (std::uint32_t{block_[4 * i + 2]} << 8) | std::uint32_t{block_[4 * i + 3]};
        for (std::size_t i = 16; i < 64; ++i) {
            const std::uint32_t s0 = rotr(w[i - 15], 7) ^ rotr(w[i - 15], 18) ^ (w[i - 15] >> 3);
            const std::uint32_t s1 = rotr(w[i - 2], 17) ^ rotr(w[i - 2], 19) ^ (w[i - 2] >> 10);
            w[i] = w[i - 16] + s0 + w[i - 7] + s1;
        }
        std::uint32_t a = h_[0], b = h_[1], c = h_[2], d = h_[3], e = h_[4], f = h_[5], g = h_[6], h = h_[7];
        for (std::size_t i = 0; i < 64; ++i) {
            const std::uint32_t s1 = rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25);
            const std::uint32_t ch = (e & f) ^ (~e & g);
            const std::uint32_t t1 = h + s1 + ch + kK[i] + w[i];
            const std::uint32_t s0 = rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22);
            const std::uint32_t maj = (a & b) ^ (a & c) ^ (b & c);
            const std::uint32_t t2 = s0 + maj;
            h = g;
            g = f;
            f = e;
            e = d + t1;
            d = c;
            c = b;
            b = a;
            a = t1 + t2;
        }
        h_[0] += a;
        h_[1] += b;
        h_[2] += c;
        h_[3] += d;
        h_[4] += e;
        h_[5] += f;
        h_[6] += g;
        h_[7] += h;
    }

    std::array<std::uint32_t, 8> h_ = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                                       0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
    std::array<std::uint8_t, 64> block_{};
    std::size_t used_ = 0;
    std::uint64_t total_ = 0;
};

/// HMAC with the key's inner and outer pads prepared once (PBKDF2 runs it many times).
class Hmac {
public:
    Hmac(const std::uint8_t* key, std::size_t keySize)
    {
        std::array<std::uint8_t, 64> k{};
        if (keySize > k.size()) {
            const Sha256Digest d = sha256(key, keySize);
            std::memcpy(k.data(), d.data(), d.size());
        } else if (keySize > 0) {
            std::memcpy(k.data(), key, keySize);
        }
        std::array<std::uint8_t, 64> pad{};
        for (std::size_t i = 0; i < 64; ++i)
            pad[i] = static_cast<std::uint8_t>(k[i] ^ 0x36);
        inner_.update(pad.data(), pad.size());
        for (std::size_t i = 0; i < 64; ++i)
            pad[i] = static_cast<std::uint8_t>(k[i] ^ 0x5c);
        outer_.update(pad.data(), pad.size());
    }

    Sha256Digest mac(const std::uint8_t* a, std::size_t aSize, const std::uint8_t* b = nullptr,
                     std::size_t bSize = 0) const
    {
        Sha256 in = inner_;
        in.update(a, aSize);
        if (bSize > 0) in.update(b, bSize);
        const Sha256Digest innerDigest = in.finish();
        Sha256 out = outer_;
        out.update(innerDigest.data(), innerDigest.size());
        return out.finish();
    }

private:
    Sha256 inner_;
    Sha256 outer_;
};

} // namespace

Sha256Digest sha256(const std::uint8_t* data, std::size_t size)
{
    Sha256 s;
    s.update(data, size);
    return s.finish();
}

Sha256Digest hmacSha256(const std::uint8_t* key, std::size_t keySize, const std::uint8_t* data, std::size_t size)
{
    return Hmac(key, keySize).mac(data, size);
}

Bytes pbkdf2HmacSha256(std::string_view password, const Bytes& salt, std::uint32_t iterations, std::size_t length)
{
    const Hmac prf(reinterpret_cast<const std::uint8_t*>(password.data()), password.size());
    Bytes out;
    out.reserve(length);
    for (std::uint32_t block = 1; out.size() < length; ++block) {
        const std::uint8_t index[4] = {static_cast<std::uint8_t>(block >> 24), static_cast<std::uint8_t>(block >> 16),
                                       static_cast<std::uint8_t>(block >> 8), static_cast<std::uint8_t>(block)};
        Sha256Digest u = prf.mac(salt.data(), salt.size(), index, 4);
        Sha256Digest t = u;
        for (std::uint32_t i = 1; i < iterations; ++i) {
            u = prf.mac(u.data(), u.size());
            for (std::size_t k = 0; k < t.size(); ++k)
                t[k] ^= u[k];
        }
        const std::size_t n = std::min(t.size(), length - out.size());
        out.insert(out.end(), t.begin(), t.begin() + static_cast<std::ptrdiff_t>(n));
    }
    return out;
}

bool constantTimeEqual(const Bytes& a, const Bytes& b)
{
    if (a.size() != b.size()) return false;
    std::uint8_t diff = 0;
    for (std::size_t i = 0; i < a.size(); ++i)
        diff = static_cast<std::uint8_t>(diff | (a[i] ^ b[i]));
    return diff == 0;
}

std::string toHex(const std::uint8_t* data, std::size_t size)
{
    static constexpr char kDigits[] = "0123456789abcdef";
    std::string s;
    s.reserve(2 * size);
    for (std::size_t i = 0; i < size; ++i) {
        s.push_back(kDigits[data[i] >> 4]);
        s.push_back(kDigits[data[i] & 0xF]);
    }
    return s;
}

std::optional<Bytes> fromHex(std::string_view hex)
{
    if (hex.size() % 2 != 0) return std::nullopt;
    const auto nibble = [](char c) -> int {
        if (c >= '0' && c <= '9') return c - '0';
        if (c >= 'a' && c <= 'f') return c - 'a' + 10;
        if (c >= 'A' && c <= 'F') return c - 'A' + 10;
        return -1;
    };
    Bytes out(hex.size() / 2);
    for (std::size_t i = 0; i < out.size(); ++i) {
        const int hi = nibble(hex[2 * i]), lo = nibble(hex[2 * i + 1]);
        if (hi < 0 || lo < 0) return std::nullopt;
        out[i] = static_cast<std::uint8_t>(hi * 16 + lo);
    }
    return out;
}

} // namespace ns
