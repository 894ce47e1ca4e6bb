#pragma once
// A small synchronous Redis client over hiredis (Debian's libhiredis): one connection, binary-safe
// commands, reconnecting on the next command after any I/O error. Not thread-safe: one owner, or
// a mutex around it.

#include "dot3/result.hpp"

#include <chrono>
#include <memory>
#include <string>
#include <vector>

struct redisContext;

namespace dot3::server {

/// Where Redis is, from redis://[:PASSWORD@]HOST[:PORT][/DB].
struct RedisAddress {
    std::string host = "127.0.0.1";
    int port = 6379;
    std::string password;
    int db = 0;
};
Result<RedisAddress> parse_redis_url(const std::string &url);

/// A reply, converted from hiredis's: nil, an integer, a string (also status and error text), or
/// an array of replies.
struct RedisReply {
    enum class Type { nil, integer, string, status, error, array };
    Type type = Type::nil;
    long long integer = 0;
    std::string str;
    std::vector<RedisReply> elements;
    bool is_nil() const { return type == Type::nil; }
    bool is_error() const { return type == Type::error; }
};

class RedisConnection {
  public:
    RedisConnection(RedisAddress address, std::chrono::milliseconds timeout);
    ~RedisConnection();
    RedisConnection(const RedisConnection &) = delete;
    RedisConnection &operator=(const RedisConnection &) = delete;

    /// Runs one command (each argument binary-safe). io_failed when Redis cannot be reached or the
    /// connection broke (the next command reconnects); a Redis error reply is returned as a reply.
    Result<RedisReply> command(const std::vector<std::string> &args);
    /// The same with a socket timeout of its own (for blocking commands such as XREADGROUP BLOCK).
    Result<RedisReply> command(const std::vector<std::string> &args,
                               std::chrono::milliseconds timeout);

  private:
    Status connect();
    void drop();
    RedisAddress address_;
    std::chrono::milliseconds timeout_;
    redisContext *context_ = nullptr;
};

} // namespace dot3::server
