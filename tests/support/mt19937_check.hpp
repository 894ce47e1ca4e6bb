#pragma once
// Test support: does a sequence of "random" numbers follow std::mt19937_64? Its outputs are a
// linear recurrence over GF(2) (Matsumoto and Nishimura, "Mersenne Twister", 1998): 312
// consecutive outputs give the state, and every later output follows from three earlier ones. Ids
// made from it can be predicted from ids seen before; ids from a CSPRNG cannot.

#include <cstdint>
#include <vector>

namespace dot3::test {

/// For 64-bit outputs y[0..n): how many of the n - 312 windows satisfy mt19937_64's recurrence
/// x[k+312] = x[k+156] ^ twist(x[k], x[k+1]) on the untempered values. A seeded std::mt19937_64
/// satisfies every window; independent random words one with probability 2^-64.
int mt19937_64_windows_followed(const std::vector<std::uint64_t> &outputs);

/// For a stream of bytes each the low 8 bits of one output: the fraction of parity checks of
/// the characteristic polynomial of mt19937_64's bit streams (degree 19937, found with
/// Berlekamp-Massey from a local generator) that hold, over each of the 8 bit positions. Needs
/// more than 19937 bytes. std::mt19937_64's low bytes give 1 (every check holds); random bytes
/// about 0.5.
double mt19937_64_low_byte_fit(const std::vector<std::uint8_t> &bytes);

/// The same over the tempering: temper(untemper(y)) == y for every y (a self-check).
std::uint64_t mt19937_64_untemper(std::uint64_t y);
std::uint64_t mt19937_64_temper(std::uint64_t x);

} // namespace dot3::test
