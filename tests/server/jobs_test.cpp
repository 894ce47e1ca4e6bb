// dot3d's async jobs over real HTTP on loopback, with each job store: in-process, and Redis (a
// real redis-server per test binary). Job and request ids, Idempotency-Key scoping, and the byte
// bound on results held.

#include "hdr_writer.hpp"
#include "http_client.hpp"
#include "meshes.hpp"
#include "mt19937_check.hpp"
#include "redis_server.hpp"

#include "dot3/image.hpp"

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

// A small sphere, rendered `size` pixels square.
std::string scene_document(int size = 16) {
    const auto m = dot3::test::sphere(12, 6);
    return json{{"mesh",
                 {{"positions", m.positions},
                  {"normals", m.normals},
                  {"uvs", m.uvs},
                  {"indices", m.indices}}},
                {"output", {{"width", size}, {"height", size}}}}
        .dump();
}

// A job that fails at once (an index out of range): ids without render time.
const std::string kFailingJob =
    R"({"mesh": {"positions": [0,0,0, 1,0,0, 0,1,0], "indices": [0,1,9]}})";

std::string error_code(const HttpResult &r) {
    auto j = json::parse(r.body, nullptr, false);
    return j.is_discarded() || !j.contains("error") ? "(no JSON error body)"
                                                    : j["error"]["code"].get<std::string>();
}

std::string job_id(const HttpResult &r) {
    auto j = json::parse(r.body, nullptr, false);
    return j.is_discarded() ? "" : j.value("id", "");
}

bool is_job_id(const std::string &id) {
    return id.size() == 32 && id.find_first_not_of("0123456789abcdef") == std::string::npos;
}

// The job's status once it is no longer queued or running (or the last seen after 30 s).
json wait_finished(unsigned short port, const std::string &id) {
    json st;
    for (int i = 0; i < 3000; ++i) {
        st = json::parse(http_request(port, "GET", "/v1/jobs/" + id).body, nullptr, false);
        if (st.is_discarded() || (st["status"] != "queued" && st["status"] != "running"))
            break;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return st;
}

// Each test runs once per job store: "memory" (in-process) and "redis" (a redis-server of its own,
// so that no test's queue holds up another's).
class Jobs : public ::testing::TestWithParam<std::string> {
  protected:
    void SetUp() override {
        if (GetParam() == "redis") {
            redis_ = std::make_unique<dot3::test::RedisServer>();
            ASSERT_TRUE(redis_->started())
                << "redis-server (scripts/deps.sh installs it) did not start:\n"
                << redis_->log();
        }
    }
    // dot3d with this test's job store and these flags, ready.
    std::unique_ptr<ServerProcess> start(std::vector<std::string> flags = {},
                                         const std::vector<std::string> &env = {}) {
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

// Fixed: job ids were two std::mt19937_64 outputs (in-process) or its low bytes (Redis), so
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
        ASSERT_TRUE(is_job_id(ids.back()))
            << "'" << ids.back() << "' is not 32 lowercase hex digits";
        distinct.insert(ids.back());
    }
    EXPECT_EQ(distinct.size(), ids.size());

    std::mt19937_64 known{std::random_device{}()};
    std::vector<std::uint64_t> known_words(400);
    std::vector<std::uint8_t> known_bytes(21000);
    for (auto &w : known_words)
        w = known();
    for (auto &b : known_bytes)
        b = std::uint8_t(known());
    ASSERT_EQ(dot3::test::mt19937_64_windows_followed(known_words), 400 - 312);
    ASSERT_EQ(dot3::test::mt19937_64_low_byte_fit(known_bytes), 1.0);

    // Two 64-bit halves per id, in either order (the order of evaluation of a call's arguments
    // is unspecified).
    std::vector<std::uint64_t> high_first, low_first;
    std::vector<std::uint8_t> bytes;
    for (const auto &id : ids) {
        const std::uint64_t hi = std::stoull(id.substr(0, 16), nullptr, 16),
                            lo = std::stoull(id.substr(16), nullptr, 16);
        high_first.insert(high_first.end(), {hi, lo});
        low_first.insert(low_first.end(), {lo, hi});
        for (std::size_t i = 0; i < 32; i += 2)
            bytes.push_back(std::uint8_t(std::stoi(id.substr(i, 2), nullptr, 16)));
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
    for (auto &w : known_words)
        w = known();
    ASSERT_EQ(dot3::test::mt19937_64_windows_followed(known_words), 340 - 312);
    EXPECT_EQ(dot3::test::mt19937_64_windows_followed(words), 0);
}

// Fixed: a second client sending the first one's key got the first client's job, read it and
// deleted it. A key now names its job to the same request only.
TEST_P(Jobs, AnIdempotencyKeyReplaysOnlyTheRequestItWasFirstSentWith) {
    auto server = start();
    ASSERT_TRUE(server->started()) << server->log();
    const unsigned short port = server->port();
    const std::string k = "thumb-42.v1";
    const std::map<std::string, std::string> with_key = {{"Idempotency-Key", k}};
    const std::string doc = scene_document(16);
    auto first = http_request(port, "POST", "/v1/jobs?yaw=10", doc, "application/json", with_key);
    ASSERT_EQ(first.status, 202) << first.body;
    const std::string id = job_id(first);
    auto again = http_request(port, "POST", "/v1/jobs?yaw=10", doc, "application/json", with_key);
    ASSERT_EQ(again.status, 202) << again.body;
    EXPECT_EQ(job_id(again), id);
    EXPECT_EQ(again.headers["idempotent-replayed"], "true");

    // The same key with anything that decides the result changed: 422, naming the key, not the job.
    const std::vector<std::pair<std::string, HttpResult>> others = {
        {"another body", http_request(port, "POST", "/v1/jobs?yaw=10", scene_document(24),
                                      "application/json", with_key)},
        {"another query",
         http_request(port, "POST", "/v1/jobs?yaw=11", doc, "application/json", with_key)},
        {"no query", http_request(port, "POST", "/v1/jobs", doc, "application/json", with_key)},
        {"another Content-Type", http_request(port, "POST", "/v1/jobs?yaw=10", doc,
                                              "application/json; charset=utf-8", with_key)},
    };
    for (const auto &[what, r] : others) {
        EXPECT_EQ(r.status, 422) << what << ": " << r.body;
        EXPECT_EQ(error_code(r), "idempotency_conflict") << what;
        EXPECT_NE(r.body.find(k), std::string::npos)
            << what << ": the message names the key: " << r.body;
        EXPECT_EQ(r.body.find(id), std::string::npos)
            << what << ": a conflict must not reveal the job: " << r.body;
    }
    // The first client's job is untouched, and once it is deleted the key is free again.
    EXPECT_EQ(wait_finished(port, id)["status"], "done");
    ASSERT_EQ(http_request(port, "DELETE", "/v1/jobs/" + id).status, 200);
    auto fresh =
        http_request(port, "POST", "/v1/jobs", scene_document(24), "application/json", with_key);
    EXPECT_EQ(fresh.status, 202) << fresh.body;
    EXPECT_NE(job_id(fresh), id);
    EXPECT_EQ(fresh.headers.count("idempotent-replayed"), 0u);
}

// Keys live in a namespace per Authorization header: behind a proxy that authenticates users with
// their own tokens, one user's key never names another's job, even for the same request.
TEST_P(Jobs, IdempotencyKeysAreScopedByAuthorization) {
    auto server = start();
    ASSERT_TRUE(server->started()) << server->log();
    const unsigned short port = server->port();
    const std::string k = "thumb-42.v1";
    const std::string doc = scene_document(16);
    const auto submit = [&](const std::string &authorization) {
        std::map<std::string, std::string> headers = {{"Idempotency-Key", k}};
        if (!authorization.empty())
            headers["Authorization"] = authorization;
        return http_request(port, "POST", "/v1/jobs", doc, "application/json", headers);
    };
    auto alice = submit("Bearer alice"), bob = submit("Bearer bob"), nobody = submit("");
    ASSERT_EQ(alice.status, 202) << alice.body;
    ASSERT_EQ(bob.status, 202) << bob.body;
    ASSERT_EQ(nobody.status, 202) << nobody.body;
    EXPECT_EQ(std::set<std::string>({job_id(alice), job_id(bob), job_id(nobody)}).size(), 3u);
    EXPECT_EQ(bob.headers.count("idempotent-replayed"), 0u);
    auto alice_again = submit("Bearer alice");
    EXPECT_EQ(job_id(alice_again), job_id(alice));
    EXPECT_EQ(alice_again.headers["idempotent-replayed"], "true");

    // With dot3d's own token the key works as before.
    auto guarded = start({}, {"DOT3_TOKEN=s3cret"});
    ASSERT_TRUE(guarded->started()) << guarded->log();
    const std::map<std::string, std::string> authorized = {{"Idempotency-Key", "guarded"},
                                                           {"Authorization", "Bearer s3cret"}};
    auto a = http_request(guarded->port(), "POST", "/v1/jobs", doc, "application/json", authorized);
    auto b = http_request(guarded->port(), "POST", "/v1/jobs", doc, "application/json", authorized);
    ASSERT_EQ(a.status, 202) << a.body;
    EXPECT_EQ(job_id(b), job_id(a));
}

// Claiming a key is atomic (one lock in-process, one Lua script in Redis): of simultaneous
// submissions under one key with different requests, one makes the job and the others get 422.
TEST_P(Jobs, SimultaneousSubmissionsUnderOneKeyMakeOneJob) {
    auto server = start({"--io-threads", "4", "--queue", "64"});
    ASSERT_TRUE(server->started()) << server->log();
    const std::string k = "race";
    const std::string doc = scene_document(16);
    std::vector<HttpResult> results(8);
    std::vector<std::thread> threads;
    threads.reserve(8);
    for (int i = 0; i < 8; ++i) {
        threads.emplace_back([&, i] {
            results[std::size_t(i)] =
                http_request(server->port(), "POST", "/v1/jobs?yaw=" + std::to_string(i), doc,
                             "application/json", {{"Idempotency-Key", k}});
        });
    }
    for (auto &t : threads)
        t.join();
    int created = 0, conflicts = 0;
    for (const auto &r : results) {
        created += r.status == 202;
        conflicts += r.status == 422 && error_code(r) == "idempotency_conflict";
    }
    EXPECT_EQ(created, 1);
    EXPECT_EQ(conflicts, 7);
}

// A single result larger than --max-job-bytes (here from DOT3_MAX_JOB_BYTES) fails its job with
// 413 too_large rather than pushing every other result out.
TEST_P(Jobs, AResultLargerThanMaxJobBytesFailsTheJobWith413) {
    auto server = start({}, {"DOT3_MAX_JOB_BYTES=100"});
    ASSERT_TRUE(server->started()) << server->log();
    auto r =
        http_request(server->port(), "POST", "/v1/jobs", scene_document(64), "application/json");
    ASSERT_EQ(r.status, 202) << r.body;
    const json st = wait_finished(server->port(), job_id(r));
    ASSERT_EQ(st["status"], "failed") << st.dump();
    EXPECT_EQ(st["error"]["code"], "too_large");
    EXPECT_EQ(st["error"]["status"], 413);
    EXPECT_NE(st["error"]["message"].get<std::string>().find("100"), std::string::npos)
        << st.dump();
    auto result = http_request(server->port(), "GET", "/v1/jobs/" + job_id(r) + "/result");
    EXPECT_EQ(result.status, 413);
    EXPECT_EQ(error_code(result), "too_large");
}

TEST_P(Jobs, AnEnvironmentPartTravelsWithTheJob) {
    // A mirror sphere under an .hdr red above and blue below, as an async job: the environment
    // reaches the worker (through Redis too) and the result's top is red, its bottom blue.
    auto server = start();
    ASSERT_TRUE(server->started()) << server->log();
    const std::string doc = dot3::test::mirror_sphere_document();
    const float red[3] = {0.8f, 0, 0}, blue[3] = {0, 0, 0.8f};
    const auto hdr = dot3::test::two_tone_hdr(128, red, blue);
    const std::string b = "JoB7";
    const std::string body = "--" + b +
                             "\r\nContent-Disposition: form-data; name=\"scene\"\r\n\r\n" + doc +
                             "\r\n--" + b +
                             "\r\nContent-Disposition: form-data; name=\"environment\"; "
                             "filename=\"e.hdr\"\r\n\r\n" +
                             std::string(hdr.begin(), hdr.end()) + "\r\n--" + b + "--\r\n";
    auto r = http_request(server->port(), "POST", "/v1/jobs", body,
                          "multipart/form-data; boundary=" + b);
    ASSERT_EQ(r.status, 202) << r.body;
    EXPECT_EQ(wait_finished(server->port(), job_id(r))["status"], "done");
    auto result = http_request(server->port(), "GET", "/v1/jobs/" + job_id(r) + "/result");
    ASSERT_EQ(result.status, 200) << result.body.substr(0, 200);
    auto image =
        dot3::decode_image(std::vector<std::uint8_t>(result.body.begin(), result.body.end()));
    ASSERT_TRUE(image) << image.error().message;
    EXPECT_NEAR(image->at(32, 18)[0], 231, 30);
    EXPECT_LT(image->at(32, 18)[2], 30);
    EXPECT_NEAR(image->at(32, 46)[2], 231, 30);
    EXPECT_LT(image->at(32, 46)[0], 30);
}

INSTANTIATE_TEST_SUITE_P(Stores, Jobs, ::testing::Values("memory", "redis"),
                         [](const ::testing::TestParamInfo<std::string> &store) {
                             return store.param;
                         });

// Fixed: results were bounded in count only (20 finished 4096² jobs took 850 MB). With
// --max-job-bytes the oldest finished results go first while the count is far under --max-jobs;
// jobs holding no bytes (a failed one) stay.
TEST(JobsInProcess, ResultsAreBoundedInBytesOldestFinishedFirst) {
    const std::string doc = scene_document(32);
    std::string png;
    {
        ServerProcess probe;
        ASSERT_TRUE(probe.started() && probe.wait_ready()) << probe.log();
        auto r = http_request(probe.port(), "POST", "/v1/render", doc, "application/json");
        ASSERT_EQ(r.status, 200) << r.body;
        png = r.body;
    }
    const std::size_t budget = 3 * png.size() + png.size() / 2; // three results fit, four do not
    ServerProcess server({"--max-job-bytes", std::to_string(budget), "--max-jobs", "100"});
    ASSERT_TRUE(server.started() && server.wait_ready()) << server.log();
    const unsigned short port = server.port();
    auto failing = http_request(port, "POST", "/v1/jobs", kFailingJob, "application/json");
    ASSERT_EQ(wait_finished(port, job_id(failing))["status"], "failed");
    std::vector<std::string> ids;
    for (int i = 0; i < 6; ++i) {
        auto r = http_request(port, "POST", "/v1/jobs", doc, "application/json");
        ASSERT_EQ(r.status, 202) << r.body;
        ids.push_back(job_id(r));
        ASSERT_EQ(wait_finished(port, ids.back())["status"], "done");
    }
    for (int i = 0; i < 3; ++i) {
        auto r = http_request(port, "GET", "/v1/jobs/" + ids[std::size_t(i)]);
        EXPECT_EQ(r.status, 404) << "job " << i << " should have made room: " << r.body;
        EXPECT_EQ(error_code(r), "job_not_found");
    }
    for (int i = 3; i < 6; ++i) {
        auto r = http_request(port, "GET", "/v1/jobs/" + ids[std::size_t(i)] + "/result");
        EXPECT_EQ(r.status, 200) << "job " << i;
        EXPECT_EQ(r.body, png) << "job " << i << " gives the synchronous render's bytes";
    }
    EXPECT_EQ(json::parse(http_request(port, "GET", "/v1/jobs/" + job_id(failing)).body)["status"],
              "failed");
    EXPECT_NE(http_request(port, "GET", "/metrics").body.find("\ndot3_jobs_stored 4\n"),
              std::string::npos);
}

} // namespace
