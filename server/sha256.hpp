#pragma once
// SHA-256 (FIPS 180-4), for fingerprinting requests (Idempotency-Key scoping). Small and
// dependency-free: dot3d links no crypto library, and this needs no secret, only collision
// resistance.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace dot3::server {

/// An incremental SHA-256: update() with the message in any number of pieces, then digest() once.
class Sha256 {
  public:
    Sha256();
    void update(std::string_view bytes);
    /// The 32-byte digest; the object is spent afterwards (precondition: called once).
    std::array<std::uint8_t, 32> digest();
    /// The digest as 64 lowercase hex digits.
    std::string hex_digest();

  private:
    void compress(const std::uint8_t *block);
    std::array<std::uint32_t, 8> h_;
    std::array<std::uint8_t, 64> block_{};
    std::size_t used_ = 0;     ///< bytes in block_
    std::uint64_t length_ = 0; ///< message bytes so far
    bool done_ = false;
};

/// SHA-256 of `bytes` as 64 lowercase hex digits.
std::string sha256_hex(std::string_view bytes);

} // namespace dot3::server
