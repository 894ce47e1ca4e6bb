#pragma once
// The one table that turns dot3 error codes into HTTP statuses, and the JSON error body.

#include "dot3/result.hpp"

#include <boost/beast/http.hpp>

#include <string>
#include <string_view>

namespace dot3::server {

namespace http = boost::beast::http;
using Request = http::request<http::string_body>;
using RequestHeader = http::request_header<>; ///< a Request's header alone (Request derives from it)
using Response = http::response<http::string_body>;

/// The HTTP status for a renderer error code (CONTRACT.md: 400, 413, 415, 422, 500, 503).
http::status status_for(ErrorCode code);

/// A JSON error response: {"error": {"code", "message"}} with the given status.
Response error_response(http::status status, std::string_view code, std::string_view message,
                        unsigned version = 11, bool keep_alive = true);

/// An error response for a renderer Error, its status from status_for().
Response error_response(const Error &error, unsigned version = 11, bool keep_alive = true);

} // namespace dot3::server
