// libFuzzer target: dot3d's request path up to the render queue, without sockets. Bytes go
// through Beast's request parser with dot3d's limits, header first as HttpSession reads it; the
// header checks and routing decisions (server/request_checks.cpp) run on each header, then the
// body is read and decoded (server/body.cpp), request after request as on a kept-alive
// connection. A crash, a sanitizer report, an uncaught exception or a broken invariant (trap) is
// a bug; refusals are expected.

#include "body.hpp"
#include "request_checks.hpp"

#include <boost/beast/core/buffers_prefix.hpp>
#include <boost/beast/http.hpp>
#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>

namespace {

namespace http = boost::beast::http;
using dot3::server::Config;

const Config &fuzz_config() {
    static const Config config = [] {
        Config c;
        c.body_limit = 1 << 16;
        c.inflight_body_limit = 1 << 20;
        c.token = "s3cret";
        c.allowed_origins = {"http://app.example:3000"};
        c.allowed_hosts = {"dot3.internal"};
        return c;
    }();
    return config;
}

// Parses one request from `in`; returns the bytes it used, or 0 when the connection would close.
std::size_t one_request(std::string_view in, bool loopback) {
    const Config &config = fuzz_config();
    http::request_parser<http::string_body> parser;
    parser.body_limit(config.body_limit);
    parser.header_limit(static_cast<std::uint32_t>(config.header_limit));
    parser.eager(false); // stop after the header, as async_read_header does
    boost::beast::error_code ec;
    std::size_t used = 0;
    while (!parser.is_header_done()) {
        const std::size_t n =
            parser.put(boost::asio::buffer(in.data() + used, in.size() - used), ec);
        used += n;
        if (ec || n == 0) {
            return 0; // malformed, over a limit, or incomplete: answered (or not) and closed
        }
    }
    const dot3::server::RequestHeader &header = parser.get();
    auto refusal = dot3::server::check_request_header(header, config, {loopback, parser.chunked()});
    if (refusal) {
        // A refusal is an error status with a JSON error body.
        if (refusal->result_int() < 400 || refusal->result_int() > 599)
            __builtin_trap();
        const auto body = nlohmann::json::parse(refusal->body(), nullptr, false);
        if (body.is_discarded() || !body.contains("error"))
            __builtin_trap();
        return 0;
    }
    // What passed the checks has a framing Beast and dot3d agree on: no Transfer-Encoding that
    // Beast does not read as chunked, no Content-Length beside one.
    const bool has_te = header.find(http::field::transfer_encoding) != header.end();
    if (has_te && (!parser.chunked() || header.find(http::field::content_length) != header.end()))
        __builtin_trap();
    parser.eager(true);
    while (!parser.is_done()) {
        const std::size_t n =
            parser.put(boost::asio::buffer(in.data() + used, in.size() - used), ec);
        used += n;
        if (ec || n == 0) {
            return 0; // malformed, over the limit, or not all here
        }
    }
    if (!parser.chunked() && !parser.content_length() && !parser.get().body().empty())
        __builtin_trap();
    const std::string_view path = dot3::server::path_of(header);
    const std::string_view target(header.target().data(), header.target().size());
    const auto q = target.find('?');
    const std::string_view query = q == std::string_view::npos ? "" : target.substr(q + 1);
    const bool model_route =
        path == "/v1/render" || path == "/v1/lint" || path == "/v1/tangents" || path == "/v1/jobs";
    const bool upload = (path == "/v1/assets" && header.method() == http::verb::post) ||
                        (dot3::server::route_label(path) == "/v1/assets/{id}" &&
                         header.method() == http::verb::put);
    if (model_route && dot3::server::split_asset(query).asset) {
        // asset=ID names a stored model: check_route() refused any body, and none is decoded.
        if (!parser.get().body().empty())
            __builtin_trap();
    } else if (model_route || upload) {
        const auto type = header.find(http::field::content_type);
        // check_route() passed the Content-Type: decode_body() must not call it unsupported.
        auto job = dot3::server::decode_body(
            type == header.end() ? ""
                                 : std::string_view(type->value().data(), type->value().size()),
            parser.get().body());
        if (!job && job.error().code == dot3::ErrorCode::unsupported_format)
            __builtin_trap();
        (void)dot3::server::parse_query(query);
    }
    return parser.get().keep_alive() ? used : 0;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    if (size == 0) {
        return 0;
    }
    // The first byte says whether dot3d listens on loopback (the Host check applies).
    const bool loopback = (data[0] & 1) != 0;
    std::string_view in(reinterpret_cast<const char *>(data) + 1, size - 1);
    for (int i = 0; i < 8 && !in.empty(); ++i) {
        const std::size_t used = one_request(in, loopback);
        if (used == 0) {
            break;
        }
        in.remove_prefix(used);
    }
    return 0;
}
