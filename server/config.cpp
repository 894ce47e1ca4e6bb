#include "config.hpp"

#include "redis.hpp"

#include <charconv>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>

namespace dot3::server {

namespace {

struct Option {
    const char *flag; // without the leading "--"
    const char *env;
    const char *value; // metavariable for --help
    const char *help;
    std::function<Status(Config &, const std::string &)> set;
};

Status parse_int(const std::string &text, long long lo, long long hi, long long &out,
                 const char *flag) {
    long long v = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
    if (ec != std::errc() || end != text.data() + text.size() || v < lo || v > hi) {
        return Error{ErrorCode::invalid_argument,
                     std::string("--") + flag + " must be an integer from " + std::to_string(lo) +
                         " to " + std::to_string(hi) + ", not '" + text + "'"};
    }
    out = v;
    return Ok{};
}

template <typename T> auto integer(T Config::*field, long long lo, long long hi, const char *flag) {
    return [=](Config &c, const std::string &v) -> Status {
        long long n = 0;
        if (auto s = parse_int(v, lo, hi, n, flag); !s) {
            return s;
        }
        c.*field = static_cast<T>(n);
        return Ok{};
    };
}

auto millis(std::chrono::milliseconds Config::*field, const char *flag) {
    return [=](Config &c, const std::string &v) -> Status {
        long long n = 0;
        if (auto s = parse_int(v, 1, 3600000, n, flag); !s) {
            return s;
        }
        c.*field = std::chrono::milliseconds(n);
        return Ok{};
    };
}

// A comma-separated list, each item trimmed, empty items dropped.
auto list(std::vector<std::string> Config::*field) {
    return [=](Config &c, const std::string &v) -> Status {
        (c.*field).clear();
        std::stringstream ss(v);
        std::string item;
        while (std::getline(ss, item, ',')) {
            const auto first = item.find_first_not_of(" \t"), last = item.find_last_not_of(" \t");
            if (first != std::string::npos) {
                (c.*field).push_back(item.substr(first, last - first + 1));
            }
        }
        return Ok{};
    };
}

// --listen HOST:PORT (an IPv6 host in brackets).
Status set_listen(Config &c, const std::string &v) {
    const auto colon = v.rfind(':');
    if (colon == std::string::npos || colon == 0) {
        return Error{ErrorCode::invalid_argument, "--listen must be HOST:PORT, not '" + v + "'"};
    }
    long long port = 0;
    if (auto s = parse_int(v.substr(colon + 1), 0, 65535, port, "listen (port)"); !s) {
        return s;
    }
    std::string host = v.substr(0, colon);
    if (host.size() > 2 && host.front() == '[' && host.back() == ']') {
        host = host.substr(1, host.size() - 2);
    }
    c.host = host;
    c.port = static_cast<unsigned short>(port);
    return Ok{};
}

// --jobs-redis URL, checked now so that a bad one stops dot3d at start; empty keeps jobs here.
Status set_jobs_redis(Config &c, const std::string &v) {
    if (!v.empty()) {
        if (auto a = parse_redis_url(v); !a) {
            return Error{ErrorCode::invalid_argument, "--jobs-redis: " + a.error().message};
        }
    }
    c.jobs_redis = v;
    return Ok{};
}

// Every flag, in --help's order.
const std::vector<Option> &options() {
    static const std::vector<Option> kTable = {
        {"listen", "DOT3_LISTEN", "HOST:PORT", "address to listen on (default 127.0.0.1:8080)",
         set_listen},
        {"workers", "DOT3_WORKERS", "N",
         "render workers, each with its own EGL context (default 1)",
         integer(&Config::workers, 1, 64, "workers")},
        {"queue", "DOT3_QUEUE", "N",
         "render jobs that may wait for a worker; past it, 429 (default 16)",
         integer(&Config::queue, 0, 100000, "queue")},
        {"io-threads", "DOT3_IO_THREADS", "N", "threads serving HTTP connections (default 1)",
         integer(&Config::io_threads, 1, 64, "io-threads")},
        {"body-limit", "DOT3_BODY_LIMIT", "BYTES",
         "largest request body; larger gets 413 (default 67108864)",
         integer(&Config::body_limit, 1024, 1ll << 34, "body-limit")},
        {"header-limit", "DOT3_HEADER_LIMIT", "BYTES",
         "largest request header; larger gets 431 (default 8192)",
         integer(&Config::header_limit, 512, 1 << 20, "header-limit")},
        {"inflight-body-limit", "DOT3_INFLIGHT_BODY_LIMIT", "BYTES",
         "request bodies held at once over all connections; a body past what is left gets 503 busy "
         "with "
         "Retry-After (default 268435456; at least --body-limit)",
         integer(&Config::inflight_body_limit, 1024, 1ll << 40, "inflight-body-limit")},
        {"allowed-origins", "DOT3_ALLOWED_ORIGINS", "LIST",
         "comma-separated Origins (scheme://host[:port]) accepted besides dot3d's own; * accepts "
         "any "
         "(default none: a request from another site's page gets 403)",
         list(&Config::allowed_origins)},
        {"allowed-hosts", "DOT3_ALLOWED_HOSTS", "LIST",
         "listening on loopback: comma-separated Host names accepted besides localhost and IP "
         "addresses; * "
         "accepts any (default none: another name gets 403, against DNS rebinding)",
         list(&Config::allowed_hosts)},
        {"request-timeout", "DOT3_REQUEST_TIMEOUT_MS", "MS",
         "time to read a request or write a response; slower clients get 408 (default 10000)",
         millis(&Config::request_timeout, "request-timeout")},
        {"idle-timeout", "DOT3_IDLE_TIMEOUT_MS", "MS",
         "keep-alive wait for the next request (default 30000)",
         millis(&Config::idle_timeout, "idle-timeout")},
        {"drain-timeout", "DOT3_DRAIN_TIMEOUT_MS", "MS",
         "on SIGTERM/SIGINT, time allowed to finish in-flight and queued work (default 20000)",
         millis(&Config::drain_timeout, "drain-timeout")},
        {"render-deadline", "DOT3_RENDER_DEADLINE_MS", "MS",
         "a render not finished by then gets 503 (default 30000)",
         millis(&Config::render_deadline, "render-deadline")},
        {"max-connections", "DOT3_MAX_CONNECTIONS", "N",
         "open connections at most; more are closed (default 256)",
         integer(&Config::max_connections, 1, 100000, "max-connections")},
        {"job-keep", "DOT3_JOB_KEEP_SECONDS", "SECONDS",
         "finished async jobs are kept this long (default 600)",
         integer(&Config::job_keep_seconds, 1, 86400 * 7, "job-keep")},
        {"max-jobs", "DOT3_MAX_JOBS", "N",
         "async jobs held at most; oldest finished dropped first (default 1000)",
         integer(&Config::max_jobs, 1, 1000000, "max-jobs")},
        {"max-job-bytes", "DOT3_MAX_JOB_BYTES", "BYTES",
         "bytes of finished job results held in this process, oldest finished dropped first; with "
         "either job "
         "store a larger single result fails its job with 413 too_large (default 268435456)",
         integer(&Config::max_job_bytes, 1, 1ll << 40, "max-job-bytes")},
        {"scene-cache-mb", "DOT3_SCENE_CACHE_MB", "MB",
         "memory for loaded scenes and their bases kept between requests for one asset; 0 disables "
         "(default 256)",
         integer(&Config::scene_cache_mb, 0, 1 << 20, "scene-cache-mb")},
        {"asset-store-mb", "DOT3_ASSET_STORE_MB", "MB",
         "stored assets (/v1/assets) this replica holds, least recently used out first; a larger "
         "upload gets 413 too_large (default 256)",
         integer(&Config::asset_store_mb, 0, 1 << 20, "asset-store-mb")},
        {"asset-store-entries", "DOT3_ASSET_STORE_ENTRIES", "N",
         "stored assets held at most, least recently used out first (default 1000)",
         integer(&Config::asset_store_entries, 0, 1000000, "asset-store-entries")},
        {"asset-store-dir", "DOT3_ASSET_STORE_DIR", "DIR",
         "keep stored assets as files in DIR, read back at start, instead of in memory "
         "(default: memory)",
         [](Config &c, const std::string &v) -> Status {
             c.asset_store_dir = v;
             return Ok{};
         }},
        {"request-memory-mb", "DOT3_REQUEST_MEMORY_MB", "MB",
         "memory one request may use: its geometry, images, GPU buffers, framebuffers and answer, "
         "estimated from "
         "declared sizes before any is allocated; more is 413 too_large (default 256)",
         integer(&Config::request_memory_mb, 16, 1 << 20, "request-memory-mb")},
        {"jobs-redis", "DOT3_JOBS_REDIS", "URL",
         "redis://[:PASSWORD@]HOST[:PORT][/DB]: keep the async job queue, status and results in "
         "Redis, shared by "
         "every replica (default: in this process)",
         set_jobs_redis},
        {"jobs-visibility", "DOT3_JOBS_VISIBILITY_SECONDS", "SECONDS",
         "Redis jobs: a job whose replica stopped refreshing it (it died) is taken again after "
         "this (default 60)",
         integer(&Config::jobs_visibility_seconds, 1, 86400, "jobs-visibility")},
        {"jobs-max-attempts", "DOT3_JOBS_MAX_ATTEMPTS", "N",
         "Redis jobs: deliveries before a job that keeps losing its replica is failed (default 3)",
         integer(&Config::jobs_max_attempts, 1, 100, "jobs-max-attempts")},
        {"replica", "DOT3_REPLICA", "NAME",
         "this replica's name among the Redis consumers (default HOST:PID:RANDOM)",
         [](Config &c, const std::string &v) -> Status {
             c.replica = v;
             return Ok{};
         }},
        {"token-file", "DOT3_TOKEN_FILE", "FILE",
         "file holding a bearer token that /v1/* requires (DOT3_TOKEN gives the token directly)",
         [](Config &c, const std::string &v) -> Status {
             c.token_file = v;
             return Ok{};
         }},
    };
    return kTable;
}

std::string trim(std::string s) {
    const auto is_space = [](char ch) {
        return ch == ' ' || ch == '\n' || ch == '\r' || ch == '\t';
    };
    while (!s.empty() && is_space(s.back())) {
        s.pop_back();
    }
    std::size_t i = 0;
    while (i < s.size() && is_space(s[i])) {
        ++i;
    }
    return s.substr(i);
}

} // namespace

Result<ParsedConfig> parse_config(const std::vector<std::string> &args) {
    ParsedConfig parsed;
    Config &c = parsed.config;
    for (const Option &o : options()) {
        if (const char *v = std::getenv(o.env); v != nullptr && *v != '\0') {
            if (auto s = o.set(c, v); !s) {
                return Error{ErrorCode::invalid_argument,
                             std::string(o.env) + ": " + s.error().message};
            }
        }
    }
    for (std::size_t i = 0; i < args.size(); ++i) {
        const std::string &a = args[i];
        if (a == "--help" || a == "-h") {
            parsed.help_requested = true;
            return parsed;
        }
        if (a.rfind("--", 0) != 0) {
            return Error{ErrorCode::invalid_argument,
                         "unexpected argument '" + a + "' (see dot3d --help)"};
        }
        std::string name = a.substr(2), value;
        bool has_value = false;
        if (const auto eq = name.find('='); eq != std::string::npos) {
            value = name.substr(eq + 1);
            name = name.substr(0, eq);
            has_value = true;
        }
        const Option *option = nullptr;
        for (const Option &o : options()) {
            if (name == o.flag) {
                option = &o;
            }
        }
        if (option == nullptr) {
            return Error{ErrorCode::invalid_argument,
                         "unknown flag '--" + name + "' (see dot3d --help)"};
        }
        if (!has_value) {
            if (i + 1 >= args.size()) {
                return Error{ErrorCode::invalid_argument, "--" + name + " needs a value"};
            }
            value = args[++i];
        }
        if (auto s = option->set(c, value); !s) {
            return s.error();
        }
    }
    if (const char *t = std::getenv("DOT3_TOKEN"); t != nullptr) {
        // Set but blank would silently mean "no auth": refuse to start instead.
        c.token = trim(t);
        if (c.token.empty()) {
            return Error{ErrorCode::invalid_argument,
                         "DOT3_TOKEN is set but empty or blank (unset it to run without a token)"};
        }
    }
    if (!c.token_file.empty()) {
        std::ifstream in(c.token_file, std::ios::binary);
        if (!in) {
            return Error{ErrorCode::invalid_argument,
                         "cannot read --token-file '" + c.token_file + "'"};
        }
        std::stringstream ss;
        ss << in.rdbuf();
        c.token = trim(ss.str());
        if (c.token.empty()) {
            return Error{ErrorCode::invalid_argument,
                         "--token-file '" + c.token_file + "' is empty or blank"};
        }
    }
    if (c.inflight_body_limit < c.body_limit) {
        return Error{ErrorCode::invalid_argument,
                     "--inflight-body-limit (" + std::to_string(c.inflight_body_limit) +
                         ") must be at least --body-limit (" + std::to_string(c.body_limit) + ")"};
    }
    return parsed;
}

std::string config_help() {
    std::ostringstream out;
    out << "dot3d: the dot3 rendering service (HTTP).\n\n"
           "Usage: dot3d [FLAGS]\n\n"
           "Every flag may also be given as its environment variable; flags win.\n\n";
    for (const Option &o : options()) {
        std::string left = std::string("  --") + o.flag + " " + o.value;
        out << left << std::string(left.size() < 28 ? 28 - left.size() : 1, ' ') << o.help << "\n"
            << std::string(28, ' ') << "env " << o.env << "\n";
    }
    out << "  DOT3_TOKEN                bearer token for /v1/* (instead of --token-file)\n"
           "  DOT3_EGL_PLATFORM         auto | device | surfaceless (default auto: a GPU first)\n"
           "  DOT3_EGL_DEVICE           index of the EGL device to render on\n"
           "  DOT3_MALLOC_TUNING        0 to keep glibc malloc's defaults\n\n"
           "Example:\n  dot3d --listen 127.0.0.1:8080 --workers 1 --queue 16\n";
    return out.str();
}

} // namespace dot3::server
