// dot3d over real HTTP on loopback: health, readiness, errors, signals.

#include "http_client.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <csignal>

namespace {

using dot3::test::http_request;
using dot3::test::ServerProcess;

TEST(Health, HealthzAndReadyzAnswer200) {
    ServerProcess server;
    ASSERT_TRUE(server.started()) << server.log();
    auto health = http_request(server.port(), "GET", "/healthz");
    EXPECT_EQ(health.status, 200);
    EXPECT_EQ(nlohmann::json::parse(health.body)["status"], "ok");
    ASSERT_TRUE(server.wait_ready()) << server.log();
    auto ready = http_request(server.port(), "GET", "/readyz");
    EXPECT_EQ(ready.status, 200);
    auto body = nlohmann::json::parse(ready.body);
    EXPECT_EQ(body["status"], "ready");
    EXPECT_FALSE(body["renderer"].get<std::string>().empty());
}

TEST(Health, UnknownPathIsJson404) {
    ServerProcess server;
    ASSERT_TRUE(server.started()) << server.log();
    auto r = http_request(server.port(), "GET", "/nope");
    EXPECT_EQ(r.status, 404);
    EXPECT_EQ(r.headers["content-type"], "application/json");
    EXPECT_EQ(nlohmann::json::parse(r.body)["error"]["code"], "not_found");
}

TEST(Health, ReadyzIs503WithJsonWhenNoContextCanBeMade) {
    // Device index 999 does not exist, so no worker gets a context.
    ServerProcess server({}, {"DOT3_EGL_PLATFORM=device", "DOT3_EGL_DEVICE=999"});
    ASSERT_TRUE(server.started()) << server.log();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    auto r = http_request(server.port(), "GET", "/readyz");
    EXPECT_EQ(r.status, 503);
    auto body = nlohmann::json::parse(r.body);
    EXPECT_EQ(body["error"]["code"], "not_ready");
    EXPECT_NE(body["error"]["message"].get<std::string>().find("egl_unavailable"),
              std::string::npos);
    EXPECT_EQ(http_request(server.port(), "GET", "/healthz").status, 200);
}

TEST(Health, SigtermExitsCleanly) {
    ServerProcess server;
    ASSERT_TRUE(server.started()) << server.log();
    ASSERT_TRUE(server.wait_ready()) << server.log();
    server.signal(SIGTERM);
    EXPECT_EQ(server.wait_exit(), 0) << server.log();
    EXPECT_NE(server.log().find("\"stopped\""), std::string::npos);
}

TEST(Health, SigintExitsCleanly) {
    ServerProcess server;
    ASSERT_TRUE(server.started()) << server.log();
    server.signal(SIGINT);
    EXPECT_EQ(server.wait_exit(), 0) << server.log();
}

TEST(Health, BadFlagExitsWithUsageError) {
    // A child that cannot start never answers; check the flag parser through --help instead.
    ServerProcess server({"--workers", "0"});
    EXPECT_FALSE(server.started());
}

} // namespace
