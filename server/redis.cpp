#include "redis.hpp"

#include <hiredis/hiredis.h>

#include <charconv>

namespace dot3::server {

namespace {

timeval to_timeval(std::chrono::milliseconds ms) {
    timeval tv;
    tv.tv_sec = static_cast<decltype(tv.tv_sec)>(ms.count() / 1000);
    tv.tv_usec = static_cast<decltype(tv.tv_usec)>((ms.count() % 1000) * 1000);
    return tv;
}

RedisReply convert(const redisReply *r) {
    RedisReply out;
    switch (r->type) {
    case REDIS_REPLY_INTEGER:
        out.type = RedisReply::Type::integer;
        out.integer = r->integer;
        break;
    case REDIS_REPLY_STRING:
    case REDIS_REPLY_STATUS:
    case REDIS_REPLY_ERROR:
        out.type = r->type == REDIS_REPLY_STRING   ? RedisReply::Type::string
                   : r->type == REDIS_REPLY_STATUS ? RedisReply::Type::status
                                                   : RedisReply::Type::error;
        out.str.assign(r->str, r->len);
        break;
    case REDIS_REPLY_ARRAY:
        out.type = RedisReply::Type::array;
        for (std::size_t i = 0; i < r->elements; ++i) {
            out.elements.push_back(convert(r->element[i]));
        }
        break;
    default: break;
    }
    return out;
}

bool parse_number(std::string_view text, int &out) {
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
    return ec == std::errc() && end == text.data() + text.size();
}

} // namespace

Result<RedisAddress> parse_redis_url(const std::string &url) {
    const std::string scheme = "redis://";
    if (url.rfind(scheme, 0) != 0) {
        return Error{ErrorCode::invalid_argument,
                     "a Redis URL starts with redis://, not '" + url + "'"};
    }
    RedisAddress a;
    std::string rest = url.substr(scheme.size());
    if (const auto at = rest.rfind('@'); at != std::string::npos) {
        std::string auth = rest.substr(0, at);
        rest = rest.substr(at + 1);
        a.password = auth.rfind(':', 0) == 0 ? auth.substr(1) : auth.substr(auth.find(':') + 1);
    }
    if (const auto slash = rest.find('/'); slash != std::string::npos) {
        const std::string db = rest.substr(slash + 1);
        rest = rest.substr(0, slash);
        if (!db.empty() && (!parse_number(db, a.db) || a.db < 0)) {
            return Error{ErrorCode::invalid_argument,
                         "the Redis URL's database must be a number: '" + url + "'"};
        }
    }
    if (const auto colon = rest.rfind(':'); colon != std::string::npos) {
        if (!parse_number(rest.substr(colon + 1), a.port) || a.port <= 0 || a.port > 65535) {
            return Error{ErrorCode::invalid_argument,
                         "the Redis URL's port is not a port: '" + url + "'"};
        }
        rest = rest.substr(0, colon);
    }
    if (!rest.empty()) {
        a.host = rest;
    }
    return a;
}

RedisConnection::RedisConnection(RedisAddress address, std::chrono::milliseconds timeout)
    : address_(std::move(address)), timeout_(timeout) {}

RedisConnection::~RedisConnection() {
    drop();
}

void RedisConnection::drop() {
    if (context_ != nullptr) {
        redisFree(context_);
        context_ = nullptr;
    }
}

Status RedisConnection::connect() {
    drop();
    context_ = redisConnectWithTimeout(address_.host.c_str(), address_.port, to_timeval(timeout_));
    if (context_ == nullptr || context_->err) {
        const std::string why = context_ ? context_->errstr : "out of memory";
        drop();
        return Error{ErrorCode::io_failed, "Redis at " + address_.host + ":" +
                                               std::to_string(address_.port) +
                                               " cannot be reached: " + why};
    }
    redisSetTimeout(context_, to_timeval(timeout_));
    const auto setup = [&](const std::vector<std::string> &args) -> Status {
        auto r = command(args);
        if (!r)
            return r.error();
        if (r->is_error())
            return Error{ErrorCode::io_failed, "Redis refused " + args[0] + ": " + r->str};
        return Ok{};
    };
    if (!address_.password.empty()) {
        if (auto s = setup({"AUTH", address_.password}); !s) {
            drop();
            return s;
        }
    }
    if (address_.db != 0) {
        if (auto s = setup({"SELECT", std::to_string(address_.db)}); !s) {
            drop();
            return s;
        }
    }
    return Ok{};
}

Result<RedisReply> RedisConnection::command(const std::vector<std::string> &args,
                                            std::chrono::milliseconds timeout) {
    if (context_ == nullptr) {
        if (auto s = connect(); !s) {
            return s.error();
        }
    }
    redisSetTimeout(context_, to_timeval(timeout));
    auto r = command(args);
    if (context_ != nullptr) {
        redisSetTimeout(context_, to_timeval(timeout_));
    }
    return r;
}

Result<RedisReply> RedisConnection::command(const std::vector<std::string> &args) {
    if (context_ == nullptr) {
        if (auto s = connect(); !s) {
            return s.error();
        }
    }
    std::vector<const char *> argv;
    std::vector<std::size_t> lengths;
    for (const auto &a : args) {
        argv.push_back(a.data());
        lengths.push_back(a.size());
    }
    auto *reply = static_cast<redisReply *>(
        redisCommandArgv(context_, int(argv.size()), argv.data(), lengths.data()));
    if (reply == nullptr) {
        const std::string why = context_->errstr;
        drop();
        return Error{ErrorCode::io_failed, "Redis connection lost: " + why};
    }
    RedisReply out = convert(reply);
    freeReplyObject(reply);
    return out;
}

} // namespace dot3::server
