// server/random_id.cpp: ids from the kernel's CSPRNG, as lowercase hex.

#include "random_id.hpp"

#include "mt19937_check.hpp"

#include <gtest/gtest.h>

#include <random>
#include <set>

namespace {

using dot3::server::random_hex;

TEST(RandomId, IsLowercaseHexTwiceTheBytesLong) {
    EXPECT_EQ(random_hex(0), "");
    for (const std::size_t bytes : {1u, 8u, 16u, 255u, 256u, 257u, 4096u}) {
        const std::string id = random_hex(bytes);
        EXPECT_EQ(id.size(), 2 * bytes);
        EXPECT_EQ(id.find_first_not_of("0123456789abcdef"), std::string::npos) << id;
    }
    EXPECT_EQ(random_hex(dot3::server::kJobIdBytes).size(), 32u);
}

TEST(RandomId, IsDistinctAndUsesEveryDigit) {
    std::set<std::string> seen;
    std::set<char> digits;
    for (int i = 0; i < 20000; ++i) {
        const std::string id = random_hex(dot3::server::kJobIdBytes);
        EXPECT_TRUE(seen.insert(id).second) << "repeated " << id;
        digits.insert(id.begin(), id.end());
    }
    EXPECT_EQ(digits.size(), 16u);
}

// The attack this guards against: 157 ids made from two mt19937_64 outputs each give its state. The
// checker finds a seeded std::mt19937_64 (so it would find one behind random_hex) and finds
// nothing in random_hex's words.
TEST(RandomId, OutputsDoNotFollowMt19937) {
    std::mt19937_64 seeded{std::random_device{}()};
    std::vector<std::uint64_t> known(400);
    for (auto &v : known)
        v = seeded();
    ASSERT_EQ(dot3::test::mt19937_64_windows_followed(known), 400 - 312);

    std::vector<std::uint64_t> words;
    for (int i = 0; i < 200; ++i) {
        const std::string id = random_hex(dot3::server::kJobIdBytes);
        words.push_back(std::stoull(id.substr(0, 16), nullptr, 16));
        words.push_back(std::stoull(id.substr(16), nullptr, 16));
    }
    EXPECT_EQ(dot3::test::mt19937_64_windows_followed(words), 0);
}

} // namespace
