#include "errors.hpp"

#include <nlohmann/json.hpp>

namespace dot3::server {

http::status status_for(ErrorCode code) {
    switch (code) {
    case ErrorCode::malformed: return http::status::bad_request;
    case ErrorCode::invalid_argument: return http::status::bad_request;
    case ErrorCode::invalid_scene: return http::status::bad_request;
    case ErrorCode::too_large: return http::status::payload_too_large;
    case ErrorCode::unsupported_format: return http::status::unsupported_media_type;
    case ErrorCode::unusable: return http::status::unprocessable_entity;
    case ErrorCode::forbidden_uri: return http::status::unprocessable_entity;
    case ErrorCode::missing_file: return http::status::unprocessable_entity;
    case ErrorCode::egl_unavailable: return http::status::service_unavailable;
    case ErrorCode::egl_failed: return http::status::service_unavailable;
    case ErrorCode::self_test_failed: return http::status::service_unavailable;
    case ErrorCode::gl_failed: return http::status::internal_server_error;
    case ErrorCode::io_failed: return http::status::internal_server_error;
    case ErrorCode::render_deadline: return http::status::service_unavailable;
    case ErrorCode::internal: return http::status::internal_server_error;
    }
    return http::status::internal_server_error;
}

Response error_response(http::status status, std::string_view code, std::string_view message, unsigned version,
                        bool keep_alive) {
    Response res{status, version};
    res.set(http::field::content_type, "application/json");
    res.set(http::field::cache_control, "no-store");
    nlohmann::json body = {{"error", {{"code", code}, {"message", message}}}};
    res.body() = body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
    res.keep_alive(keep_alive);
    res.prepare_payload();
    return res;
}

Response error_response(const Error &error, unsigned version, bool keep_alive) {
    return error_response(status_for(error.code), to_string(error.code), error.message, version, keep_alive);
}

} // namespace dot3::server
