#include "errors.hpp"

#include <nlohmann/json.hpp>

namespace dot3::server {

std::string_view to_string(ServerCode code) noexcept {
    switch (code) {
#define DOT3_SERVER_ERROR_NAME(name, status_code, retry_seconds, meaning)                          \
    case ServerCode::name: return #name;
        DOT3_SERVER_ERROR_CODES(DOT3_SERVER_ERROR_NAME)
#undef DOT3_SERVER_ERROR_NAME
    }
    return "internal";
}

http::status status_for(ErrorCode code) noexcept {
    switch (code) {
#define DOT3_ERROR_STATUS(name, status_code, exit_code, meaning)                                   \
    case ErrorCode::name: return http::status(status_code);
        DOT3_ERROR_CODES(DOT3_ERROR_STATUS)
#undef DOT3_ERROR_STATUS
    }
    return http::status::internal_server_error;
}

http::status status_for(ServerCode code) noexcept {
    switch (code) {
#define DOT3_SERVER_ERROR_STATUS(name, status_code, retry_seconds, meaning)                        \
    case ServerCode::name: return http::status(status_code);
        DOT3_SERVER_ERROR_CODES(DOT3_SERVER_ERROR_STATUS)
#undef DOT3_SERVER_ERROR_STATUS
    }
    return http::status::internal_server_error;
}

namespace {

int retry_after_of(ServerCode code) noexcept {
    switch (code) {
#define DOT3_SERVER_ERROR_RETRY(name, status_code, retry_seconds, meaning)                         \
    case ServerCode::name: return retry_seconds;
        DOT3_SERVER_ERROR_CODES(DOT3_SERVER_ERROR_RETRY)
#undef DOT3_SERVER_ERROR_RETRY
    }
    return 0;
}

} // namespace

HttpError::HttpError(const Error &error)
    : status(status_for(error.code)), code(to_string(error.code)), message(error.message) {}

HttpError::HttpError(ServerCode server_code, std::string text)
    : status(status_for(server_code)), code(to_string(server_code)), message(std::move(text)),
      retry_after(retry_after_of(server_code)) {}

Response error_response(const HttpError &error, unsigned version, bool keep_alive) {
    Response res{error.status, version};
    res.set(http::field::content_type, "application/json");
    res.set(http::field::cache_control, "no-store");
    nlohmann::json body = {{"error", {{"code", error.code}, {"message", error.message}}}};
    res.body() = body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
    res.keep_alive(keep_alive);
    res.prepare_payload();
    if (error.retry_after > 0) {
        res.set(http::field::retry_after, std::to_string(error.retry_after));
    }
    return res;
}

} // namespace dot3::server
