#pragma once
// What dot3d decides from a request's header alone, before it reads a byte of the body: the
// framing (Transfer-Encoding, Content-Length), where the request comes from (Origin, Host) and
// the route's own header checks (path, method, bearer token, Content-Type). Plain functions over
// a parsed header and the configuration, so the HTTP session and the fuzz target
// (tests/fuzz/http_fuzz.cpp) run the same code.

#include "config.hpp"
#include "errors.hpp"

#include <optional>
#include <string>
#include <string_view>

namespace dot3::server {

/// What the session knows beside the header itself.
struct HeaderContext {
    bool loopback = false; ///< dot3d listens on a loopback address: the Host header is checked
    bool chunked = false;  ///< Beast's parser reads the body as chunked (parser.chunked())
};

/// The answer to a request whose header alone decides it, or nothing when the body should be
/// read and the request served. The checks, in order: check_framing, check_host, check_origin,
/// check_route. The response keeps the request's version and keep-alive; a caller that does not
/// read the body must close the connection after it.
std::optional<Response> check_request_header(const RequestHeader &header, const Config &config,
                                             HeaderContext context);

/// RFC 9112 §6.1, §6.3: a Transfer-Encoding other than exactly `chunked` (`gzip`,
/// `chunked, identity`, `xchunked`), one beside a Content-Length, one in an HTTP/1.0 request, or
/// one the parser did not take as chunked is a 400 `bad_transfer_encoding`: the body's end
/// cannot be known, and guessing it lets the bytes after run as a second request (smuggling).
std::optional<Response> check_framing(const RequestHeader &header, bool parsed_chunked);

/// On a loopback listener, a Host other than `localhost`, an IP literal (either with any port) or
/// a name in --allowed-hosts is a 403 `forbidden_host`: a page whose name was rebound to
/// 127.0.0.1 (DNS rebinding) reaches dot3d with its own name as Host. A request without Host
/// passes (no browser sends one). Two Host headers are a 400 `malformed_http` wherever dot3d
/// listens.
std::optional<Response> check_host(const RequestHeader &header, const Config &config,
                                   bool loopback);

/// An Origin header that is not this server's own origin (http:// or https:// followed by the
/// request's Host, as a page dot3d served sends) nor in --allowed-origins is a 403
/// `forbidden_origin`: a cross-site form or fetch must not drive an unauthenticated dot3d.
std::optional<Response> check_origin(const RequestHeader &header, const Config &config);

/// The routing decisions that need no body: an unknown path is a 404 (a 401 first under /v1/
/// when a token is set, as route() answers); for the body routes (POST /v1/render, /v1/tangents,
/// /v1/lint, /v1/jobs) another method is a 405 with Allow, a missing or wrong token a 401 with
/// WWW-Authenticate, and a Content-Type decode_body() does not take a 415. Known paths served
/// by GET pass: route() answers them once the (small) body is read.
std::optional<Response> check_route(const RequestHeader &header, const Config &config);

/// Whether the header carries `Authorization: Bearer TOKEN` (compared in constant time); always
/// true when `token` is empty (auth off).
bool bearer_authorized(const RequestHeader &header, std::string_view token);

/// The 405 for `path` when it takes only `allowed`, with its Allow header.
Response method_not_allowed(http::verb allowed, std::string_view path, unsigned version,
                            bool keep_alive);

/// The 401 for a missing or wrong bearer token, with its WWW-Authenticate header.
Response unauthorized(unsigned version, bool keep_alive);

/// The request target's path (before '?').
std::string_view path_of(const RequestHeader &header);

/// The metrics label of a path ("/v1/jobs/{id}", "/static/{file}", ...), "other" for a path no
/// route serves. Every route Service::route() serves must have its label here: check_route()
/// answers 404 for "other" before reading the body.
std::string route_label(std::string_view path);

} // namespace dot3::server
