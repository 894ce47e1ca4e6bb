// server/sha256.cpp against FIPS 180-4's examples and coreutils' sha256sum.

#include "sha256.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <unistd.h>

namespace {

using dot3::server::Sha256;
using dot3::server::sha256_hex;

TEST(Sha256, MatchesTheFipsExamples) {
    EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    EXPECT_EQ(sha256_hex("abc"),
              "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
              "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
    // A million 'a's, fed in uneven pieces across block boundaries.
    Sha256 h;
    const std::string piece(997, 'a');
    std::size_t left = 1000000;
    while (left > 0) {
        const std::size_t n = std::min(left, piece.size());
        h.update(std::string_view(piece).substr(0, n));
        left -= n;
    }
    EXPECT_EQ(h.hex_digest(), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

// Every length around the padding boundaries (55, 56, 63, 64 bytes ...), binary bytes included,
// against an independent implementation.
TEST(Sha256, MatchesSha256sumAtEveryLengthToThreeBlocks) {
    std::mt19937 rng(7);
    char path[] = "/tmp/dot3-sha256-XXXXXX";
    const int fd = mkstemp(path);
    ASSERT_GE(fd, 0);
    close(fd);
    for (std::size_t n = 0; n <= 200; ++n) {
        std::string bytes(n, '\0');
        for (auto &c : bytes)
            c = char(rng());
        std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(n));
        FILE *p = popen((std::string("sha256sum ") + path).c_str(), "r");
        ASSERT_NE(p, nullptr);
        char out[65] = {};
        ASSERT_EQ(std::fread(out, 1, 64, p), 64u);
        pclose(p);
        EXPECT_EQ(sha256_hex(bytes), std::string(out, 64)) << n << " bytes";
    }
    std::remove(path);
}

} // namespace
