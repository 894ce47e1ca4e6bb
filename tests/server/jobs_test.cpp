// dot3d's async jobs over real HTTP on loopback, with each job store: in-process, and Redis (a
// real redis-server per test). Job and request ids.

#include "http_client.hpp"
#include "mt19937_check.hpp"
#include "redis_server.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <memory>
#include <random>
#include <set>
#include <thread>

namespace {

using dot3::test::http_request;
using dot3::test::HttpResult;
using dot3::test::ServerProcess;
using nlohmann::json;

// A job that fails at once (an index out of range): ids without render time.
const std::string kFailingJob = R"({"mesh": {"positions": [0,0,0, 1,0,0, 0,1,0], "indices": [0,1,9]}})";

std::string job_id(const HttpResult &r) {
    auto j = json::parse(r.body, nullptr, false);
    return j.is_discarded() ? "" : j.value("id", "");
}

bool is_job_id(const std::string &id) {
    return id.size() == 32 && id.find_first_not_of("0123456789abcdef") == std::string::npos;
}

// Each test runs once per job store: "memory" (in-process) and "redis" (a redis-server of its own,
// so that no test's queue holds up another's).
class Jobs : public ::testing::TestWithParam<std::string> {
  protected:
    void SetUp() override {
        if (GetParam() == "redis") {
            redis_ = std::make_unique<dot3::test::RedisServer>();
            ASSERT_TRUE(redis_->started()) << "redis-server (scripts/deps.sh installs it) did not start:\n"
                                           << redis_->log();
        }
    }
    // dot3d with this test's job store and these flags, ready.
    std::unique_ptr<ServerProcess> start(std::vector<std::string> flags = {}, std::vector<std::string> env = {}) {
        if (redis_) {
            flags.insert(flags.end(), {"--jobs-redis", redis_->url(), "--jobs-visibility", "5"});
        }
        auto server = std::make_unique<ServerProcess>(flags, env);
        if (server->started()) {
            server->wait_ready();
        }
        return server;
    }
    std::unique_ptr<dot3::test::RedisServer> redis_;
};

// Issue 14: job ids were two std::mt19937_64 outputs (in-process) or its low bytes (Redis), so
// ids seen gave the generator's state and every later id. Each checker is first shown to find
// std::mt19937_64; then it must find nothing in dot3d's ids. (Two dot3d started at once never
// shared ids even before: std::random_device seeded each; what failed was predictability.)
TEST_P(Jobs, JobIdsAre128BitHexAndFollowNoMt19937) {
    const bool redis = GetParam() == "redis";
    // The Redis store's ids were byte by byte: the parity checks need 19937 bytes of one stream.
    const int count = redis ? 1300 : 170;
    auto server = start({"--queue", "2000", "--max-jobs", "5000"});
    ASSERT_TRUE(server->started()) << server->log();
    std::vector<std::string> ids;
    std::set<std::string> distinct;
    for (int i = 0; i < count; ++i) {
        auto r = http_request(server->port(), "POST", "/v1/jobs", kFailingJob, "application/json");
        ASSERT_EQ(r.status, 202) << r.body;
        ids.push_back(job_id(r));
        ASSERT_TRUE(is_job_id(ids.back())) << "'" << ids.back() << "' is not 32 lowercase hex digits";
        distinct.insert(ids.back());
    }
    EXPECT_EQ(distinct.size(), ids.size());

    std::mt19937_64 known{std::random_device{}()};
    std::vector<std::uint64_t> known_words(400);
    std::vector<std::uint8_t> known_bytes(21000);
    for (auto &w : known_words) w = known();
    for (auto &b : known_bytes) b = std::uint8_t(known());
    ASSERT_EQ(dot3::test::mt19937_64_windows_followed(known_words), 400 - 312);
    ASSERT_EQ(dot3::test::mt19937_64_low_byte_fit(known_bytes), 1.0);

    // Two 64-bit halves per id, in either order (the order of evaluation of a call's arguments
    // is unspecified).
    std::vector<std::uint64_t> high_first, low_first;
    std::vector<std::uint8_t> bytes;
    for (const auto &id : ids) {
        const std::uint64_t hi = std::stoull(id.substr(0, 16), nullptr, 16), lo = std::stoull(id.substr(16), nullptr, 16);
        high_first.insert(high_first.end(), {hi, lo});
        low_first.insert(low_first.end(), {lo, hi});
        for (std::size_t i = 0; i < 32; i += 2) bytes.push_back(std::uint8_t(std::stoi(id.substr(i, 2), nullptr, 16)));
    }
    EXPECT_EQ(dot3::test::mt19937_64_windows_followed(high_first), 0);
    EXPECT_EQ(dot3::test::mt19937_64_windows_followed(low_first), 0);
    if (redis) {
        // Random bytes pass about half of the checks; mt19937_64's low bytes all of them.
        EXPECT_LT(dot3::test::mt19937_64_low_byte_fit(bytes), 0.75);
    }
}

// Request ids were one std::mt19937_64 output each.
TEST(RequestIds, AreSixteenHexDigitsAndFollowNoMt19937) {
    ServerProcess server;
    ASSERT_TRUE(server.started()) << server.log();
    std::vector<std::uint64_t> words;
    for (int i = 0; i < 340; ++i) {
        auto r = http_request(server.port(), "GET", "/healthz");
        const std::string id = r.headers["x-request-id"];
        ASSERT_EQ(id.size(), 16u) << id;
        ASSERT_EQ(id.find_first_not_of("0123456789abcdef"), std::string::npos) << id;
        words.push_back(std::stoull(id, nullptr, 16));
    }
    std::mt19937_64 known{std::random_device{}()};
    std::vector<std::uint64_t> known_words(340);
    for (auto &w : known_words) w = known();
    ASSERT_EQ(dot3::test::mt19937_64_windows_followed(known_words), 340 - 312);
    EXPECT_EQ(dot3::test::mt19937_64_windows_followed(words), 0);
}

INSTANTIATE_TEST_SUITE_P(Stores, Jobs, ::testing::Values("memory", "redis"),
                         [](const ::testing::TestParamInfo<std::string> &store) { return store.param; });

} // namespace
