#pragma once
// The HTTP side of dot3's errors: dot3d's own error codes (DOT3_SERVER_ERROR_CODES), the status
// of every code (these and the renderer's DOT3_ERROR_CODES, dot3/result.hpp) and the JSON error
// body. Nothing else decides an error's status: call sites name a code.

#include "dot3/result.hpp"

#include <boost/beast/http.hpp>

#include <string>
#include <string_view>

namespace dot3::server {

namespace http = boost::beast::http;
using Request = http::request<http::string_body>;
using RequestHeader =
    http::request_header<>; ///< a Request's header alone (Request derives from it)
using Response = http::response<http::string_body>;

// clang-format off
/// dot3d's own error codes, which the renderer never returns: the HTTP layer's, the render
/// queue's and the job stores'. One row each: X(name, status, retry, meaning). `name` is the
/// enumerator and the `error.code` of the body; `status` the HTTP status; `retry` the seconds of
/// the Retry-After header it carries (0: none); `meaning` documents the value. A dot3 CLI talking
/// to dot3d exits 3 for a 5xx answer and 2 for another (client/commands.cpp).
#define DOT3_SERVER_ERROR_CODES(X)                                                                 \
    X(malformed_http, 400, 0,                                                                      \
      "The request is not HTTP/1.1 dot3d can parse, or has two Host headers.")                     \
    X(bad_transfer_encoding, 400, 0,                                                               \
      "A Transfer-Encoding other than chunked alone, or one beside Content-Length.")               \
    X(unauthorized, 401, 0,                                                                        \
      "A /v1/ request without the bearer token (DOT3_TOKEN, --token-file).")                       \
    X(forbidden_origin, 403, 0,                                                                    \
      "An Origin that is neither dot3d's own nor in --allowed-origins.")                           \
    X(forbidden_host, 403, 0,                                                                      \
      "On a loopback listener, a Host not localhost, an IP or in --allowed-hosts.")                \
    X(not_found, 404, 0,                                                                           \
      "No such endpoint, static file or sample.")                                                  \
    X(job_not_found, 404, 0,                                                                       \
      "No such job: never submitted, expired (--job-keep) or dropped for room.")                   \
    X(method_not_allowed, 405, 0,                                                                  \
      "The path takes another method, which the Allow header names.")                              \
    X(not_acceptable, 406, 0,                                                                      \
      "A render's Accept allows none of PNG, JPEG and WebP, and the query names no format.")       \
    X(request_timeout, 408, 0,                                                                     \
      "The request did not arrive within --request-timeout.")                                      \
    X(job_not_done, 409, 0,                                                                        \
      "A job's result was asked for before the job finished.")                                     \
    X(body_too_large, 413, 0,                                                                      \
      "The request body is over --body-limit.")                                                    \
    X(idempotency_conflict, 422, 0,                                                                \
      "An Idempotency-Key reused with a different request.")                                       \
    X(queue_full, 429, 1,                                                                          \
      "Every render worker is busy and the queue (--queue) is full.")                              \
    X(header_too_large, 431, 0,                                                                    \
      "The request header is over --header-limit.")                                                \
    X(job_abandoned, 500, 0,                                                                       \
      "Replicas kept stopping before finishing the job (--jobs-max-attempts).")                    \
    X(job_lost, 500, 0,                                                                            \
      "The job's input expired or is unreadable in the job store.")                                \
    X(not_ready, 503, 0,                                                                           \
      "No render worker is ready, or the job store is unreachable.")                               \
    X(shutting_down, 503, 0,                                                                       \
      "dot3d is shutting down.")                                                                   \
    X(busy, 503, 1,                                                                                \
      "Request bodies in flight are at --inflight-body-limit.")                                    \
    X(jobs_unavailable, 503, 0,                                                                    \
      "The job store (Redis, --jobs-redis) cannot be reached.")
// clang-format on

/// One of dot3d's own error codes: one enumerator per row of DOT3_SERVER_ERROR_CODES.
enum class ServerCode {
#define DOT3_SERVER_ERROR_ENUMERATOR(name, status_code, retry_seconds, meaning) name,
    DOT3_SERVER_ERROR_CODES(DOT3_SERVER_ERROR_ENUMERATOR)
#undef DOT3_SERVER_ERROR_ENUMERATOR
};

/// The snake_case name of a code, e.g. "queue_full".
std::string_view to_string(ServerCode code) noexcept;

/// The HTTP status of a renderer error code (DOT3_ERROR_CODES' status column).
http::status status_for(ErrorCode code) noexcept;
/// The HTTP status of one of dot3d's own codes (DOT3_SERVER_ERROR_CODES' status column).
http::status status_for(ServerCode code) noexcept;

/// A failure as dot3d answers it: a status, the code's name and a message a person can act on.
/// Made from a renderer Error or code, or from a ServerCode, the tables deciding the status and
/// Retry-After; a job store keeps a failed job's HttpError as it is (the Redis store as strings)
/// and answers the job's result with it.
struct HttpError {
    HttpError() = default;
    /// A renderer error: its code's name and status, its message. Implicit, so that a function
    /// answering an HttpError takes any Error.
    HttpError(const Error &error);
    HttpError(ErrorCode error_code, std::string text)
        : HttpError(Error{error_code, std::move(text)}) {}
    HttpError(ServerCode server_code, std::string text);

    http::status status = http::status::internal_server_error;
    std::string code = "internal";
    std::string message;
    /// Seconds for a Retry-After header; 0 for none.
    int retry_after = 0;
};

/// The JSON error response {"error": {"code", "message"}} with the error's status (and its
/// Retry-After, when it has one).
Response error_response(const HttpError &error, unsigned version = 11, bool keep_alive = true);

} // namespace dot3::server
