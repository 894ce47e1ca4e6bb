#include "random_id.hpp"

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sys/random.h>
#include <vector>

namespace dot3::server {

namespace {

// Fills `out` from the kernel's CSPRNG. getrandom blocks only until the pool is first seeded
// (early boot); requests up to 256 bytes are never cut short, longer ones may be, and a signal
// can interrupt it: so loop.
void fill_random(std::uint8_t *out, std::size_t size) {
    while (size > 0) {
        const ssize_t n = getrandom(out, size, 0);
        if (n < 0) {
            if (errno == EINTR) {
                continue;
            }
            std::perror("dot3d: getrandom");
            std::abort(); // without randomness no id is safe to hand out
        }
        out += n;
        size -= std::size_t(n);
    }
}

} // namespace

std::string random_hex(std::size_t bytes) {
    static constexpr char kHex[] = "0123456789abcdef";
    std::vector<std::uint8_t> raw(bytes);
    fill_random(raw.data(), raw.size());
    std::string s;
    s.reserve(2 * bytes);
    for (const std::uint8_t b : raw) {
        s += kHex[b >> 4];
        s += kHex[b & 15];
    }
    return s;
}

} // namespace dot3::server
