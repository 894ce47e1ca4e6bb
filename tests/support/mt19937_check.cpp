#include "mt19937_check.hpp"

#include <cstddef>
#include <random>

namespace dot3::test {

namespace {

// std::mt19937_64's parameters (C++ [rand.predef]).
constexpr int kN = 312, kM = 156;
constexpr std::uint64_t kA = 0xb5026f5aa96619e9ull;
constexpr std::uint64_t kUpper = ~0ull << 31, kLower = (1ull << 31) - 1;
constexpr int kDegree = 19937;

// A bit vector over GF(2).
struct Bits {
    std::vector<std::uint64_t> w;
    explicit Bits(std::size_t n = 0) : w((n + 63) / 64 + 1, 0) {}
    bool get(std::size_t i) const { return (w[i / 64] >> (i % 64)) & 1; }
    void set(std::size_t i) { w[i / 64] |= 1ull << (i % 64); }
    // 64 bits starting at bit `i` (bits past the end read 0).
    std::uint64_t word_at(std::size_t i) const {
        const std::size_t k = i / 64, b = i % 64;
        const std::uint64_t lo = k < w.size() ? w[k] >> b : 0;
        const std::uint64_t hi = b != 0 && k + 1 < w.size() ? w[k + 1] << (64 - b) : 0;
        return lo | hi;
    }
};

// The parity of sum_{i=0..degree} c[i] * r[offset + i].
bool dot(const Bits &c, std::size_t degree, const Bits &r, std::size_t offset) {
    std::uint64_t acc = 0;
    for (std::size_t i = 0; i <= degree; i += 64) {
        std::uint64_t m = c.w[i / 64];
        if (degree - i < 63) {
            m &= (2ull << (degree - i)) - 1;
        }
        acc ^= m & r.word_at(offset + i);
    }
    return __builtin_parityll(acc);
}

// Berlekamp-Massey over GF(2): the connection polynomial C (c[0] = 1) of the shortest linear
// recurrence s[n] = sum_{i=1..L} c[i] s[n-i] that generates s; returns L.
std::size_t berlekamp_massey(const std::vector<bool> &s, Bits &c) {
    const std::size_t n = s.size();
    // r holds s reversed, so that s[k - i] for i = 0.. is r[n - 1 - k + i], contiguous upwards.
    Bits r(n);
    for (std::size_t i = 0; i < n; ++i) {
        if (s[n - 1 - i])
            r.set(i);
    }
    c = Bits(n + 64);
    Bits b(n + 64);
    c.set(0);
    b.set(0);
    std::size_t l = 0, m = 1;
    for (std::size_t k = 0; k < n; ++k) {
        if (!dot(c, l, r, n - 1 - k)) {
            ++m;
            continue;
        }
        Bits t = c;
        // c += x^m b
        for (std::size_t i = 0; i + m < (n + 64); i += 64) {
            const std::uint64_t v = b.word_at(i);
            const std::size_t at = i + m, wk = at / 64, bit = at % 64;
            if (wk < c.w.size())
                c.w[wk] ^= v << bit;
            if (bit != 0 && wk + 1 < c.w.size())
                c.w[wk + 1] ^= v >> (64 - bit);
        }
        if (2 * l <= k) {
            l = k + 1 - l;
            b = std::move(t);
            m = 1;
        } else {
            ++m;
        }
    }
    return l;
}

// The characteristic polynomial shared by every bit stream of mt19937_64's outputs (they are all
// linear functions of one state stepped by one linear map), from bit 0 of a local generator.
const Bits &characteristic() {
    static const Bits kPoly = [] {
        std::mt19937_64 rng(12345);
        rng.discard(1000); // past the first twist: the state's unused low bits of x[0] are gone
        std::vector<bool> s(2 * kDegree + 200);
        for (std::size_t i = 0; i < s.size(); ++i) {
            s[i] = rng() & 1;
        }
        Bits c;
        const std::size_t l = berlekamp_massey(s, c);
        return l == std::size_t(kDegree) ? c : Bits();
    }();
    return kPoly;
}

} // namespace

std::uint64_t mt19937_64_temper(std::uint64_t y) {
    y ^= (y >> 29) & 0x5555555555555555ull;
    y ^= (y << 17) & 0x71d67fffeda60000ull;
    y ^= (y << 37) & 0xfff7eee000000000ull;
    y ^= y >> 43;
    return y;
}

std::uint64_t mt19937_64_untemper(std::uint64_t y) {
    y ^= y >> 43;                           // 2 * 43 > 64: its own inverse
    y ^= (y << 37) & 0xfff7eee000000000ull; // likewise
    std::uint64_t x = y;
    for (int i = 0; i < 4; ++i)
        x = y ^ ((x << 17) & 0x71d67fffeda60000ull);
    y = x;
    for (int i = 0; i < 3; ++i)
        x = y ^ ((x >> 29) & 0x5555555555555555ull);
    return x;
}

int mt19937_64_windows_followed(const std::vector<std::uint64_t> &outputs) {
    std::vector<std::uint64_t> x(outputs.size());
    for (std::size_t i = 0; i < x.size(); ++i)
        x[i] = mt19937_64_untemper(outputs[i]);
    int followed = 0;
    for (std::size_t k = 0; k + kN < x.size(); ++k) {
        const std::uint64_t y = (x[k] & kUpper) | (x[k + 1] & kLower);
        if (x[k + kN] == (x[k + kM] ^ (y >> 1) ^ ((y & 1) ? kA : 0)))
            ++followed;
    }
    return followed;
}

double mt19937_64_low_byte_fit(const std::vector<std::uint8_t> &bytes) {
    const Bits &c = characteristic();
    if (c.w.empty() || bytes.size() <= std::size_t(kDegree))
        return -1; // no polynomial, or too few
    std::size_t checks = 0, held = 0;
    for (int bit = 0; bit < 8; ++bit) {
        // s reversed: for the check ending at s[k], s[k - i] = r[n - 1 - k + i].
        const std::size_t n = bytes.size();
        Bits r(n);
        for (std::size_t i = 0; i < n; ++i) {
            if ((bytes[n - 1 - i] >> bit) & 1)
                r.set(i);
        }
        for (std::size_t k = kDegree; k < n; ++k) {
            ++checks;
            if (!dot(c, kDegree, r, n - 1 - k))
                ++held;
        }
    }
    return double(held) / double(checks);
}

} // namespace dot3::test
