#pragma once
// dot3d's configuration: every setting is a flag and a DOT3_* environment variable.

#include "dot3/result.hpp"

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

namespace dot3::server {

struct Config {
    std::string host = "127.0.0.1";
    unsigned short port = 8080;
    int workers = 1;                     ///< render workers, each owning one EGL context
    int queue = 16;                      ///< jobs waiting for a worker before requests get 429
    int io_threads = 1;                  ///< threads running the HTTP sessions
    std::size_t body_limit = 64u << 20;  ///< bytes; larger bodies get 413
    std::size_t header_limit = 8u << 10; ///< bytes; larger headers get 431
    std::size_t inflight_body_limit =
        256u << 20; ///< bytes of request bodies held at once; past it, 503 busy
    std::chrono::milliseconds request_timeout{10000}; ///< to read a request or write a response
    std::chrono::milliseconds idle_timeout{30000};    ///< keep-alive wait for the next request
    std::chrono::milliseconds drain_timeout{20000};   ///< on SIGTERM, time to finish queued work
    std::chrono::milliseconds render_deadline{30000}; ///< a render not done by then gets 503
    int max_connections = 256;
    int job_keep_seconds = 600; ///< finished async jobs are kept this long
    int max_jobs = 1000;        ///< async jobs held at most (oldest finished dropped first)
    std::size_t max_job_bytes =
        256u
        << 20; ///< bytes of in-process job results held at most (oldest finished dropped first)
    int scene_cache_mb = 256;       ///< loaded scenes and geometry kept between requests (0: none)
    int asset_store_mb = 256;       ///< bytes of stored assets (/v1/assets) held at most, in MB
    int asset_store_entries = 1000; ///< stored assets held at most
    std::string asset_store_dir;    ///< "" keeps stored assets in memory; else files in this dir
    int request_memory_mb =
        256; ///< one request's memory budget (dot3::Budget), estimated before it is spent
    std::string
        jobs_redis; ///< redis://[:PASSWORD@]HOST[:PORT][/DB]: async jobs in Redis ("" = in-process)
    int jobs_visibility_seconds =
        60; ///< a Redis job a replica took and stopped refreshing is retaken after this
    int jobs_max_attempts = 3; ///< deliveries before a job that keeps killing replicas fails
    std::string replica;       ///< this replica's consumer name in Redis (default host:pid:random)
    std::string token_file;    ///< bearer token file for /v1/* (DOT3_TOKEN gives the token itself)
    std::string token;         ///< the token, loaded from token_file or DOT3_TOKEN
    std::vector<std::string>
        allowed_origins; ///< Origins accepted besides the server's own ("*": any)
    std::vector<std::string>
        allowed_hosts; ///< on loopback, Host names accepted besides localhost and IPs ("*": any)
};

/// Parses flags (argv) over environment variables over defaults. `--help` sets help_requested.
/// Errors are invalid_argument with a message naming the flag.
struct ParsedConfig {
    Config config;
    bool help_requested = false;
};
Result<ParsedConfig> parse_config(const std::vector<std::string> &args);

/// dot3d --help text, listing every flag with its environment variable and default.
std::string config_help();

} // namespace dot3::server
