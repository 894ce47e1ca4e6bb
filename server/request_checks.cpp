#include "request_checks.hpp"

#include "body.hpp"

#include <boost/asio/ip/address.hpp>

#include <algorithm>
#include <cctype>

namespace dot3::server {

namespace {

std::string lower(std::string_view s) {
    std::string out(s);
    std::transform(out.begin(), out.end(), out.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    return out;
}

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t'))
        s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t'))
        s.remove_suffix(1);
    return s;
}

std::string_view field(const RequestHeader &header, http::field name) {
    const auto it = header.find(name);
    return it == header.end() ? std::string_view()
                              : std::string_view(it->value().data(), it->value().size());
}

bool listed(const std::vector<std::string> &list, std::string_view value) {
    return std::any_of(list.begin(), list.end(),
                       [&](const std::string &entry) { return entry == "*" || entry == value; });
}

bool constant_time_equal(std::string_view a, std::string_view b) {
    // Compare every byte whatever the first difference, so timing does not reveal the token.
    unsigned char diff = a.size() == b.size() ? 0 : 1;
    for (std::size_t i = 0; i < a.size(); ++i) {
        diff |= static_cast<unsigned char>(a[i] ^ (i < b.size() ? b[i] : 0));
    }
    return diff == 0;
}

// What message::keep_alive() says, from the header alone (RFC 9112 §9.3).
bool keep_alive(const RequestHeader &header) {
    const auto it = header.find(http::field::connection);
    if (it == header.end()) {
        return header.version() >= 11;
    }
    bool close = false, keep = false;
    for (const auto token : http::token_list{it->value()}) {
        close = close || boost::beast::iequals(token, "close");
        keep = keep || boost::beast::iequals(token, "keep-alive");
    }
    return header.version() >= 11 ? !close : keep;
}

Response refuse(const RequestHeader &header, const HttpError &error) {
    return error_response(error, header.version(), keep_alive(header));
}

} // namespace

std::optional<Response> check_framing(const RequestHeader &header, bool parsed_chunked) {
    const auto range = header.equal_range(http::field::transfer_encoding);
    if (range.first == range.second) {
        return std::nullopt;
    }
    const auto bad = [&](const std::string &message) {
        return refuse(header, {ServerCode::bad_transfer_encoding, message});
    };
    if (header.version() < 11) {
        return bad("an HTTP/1.0 request cannot use Transfer-Encoding");
    }
    if (header.find(http::field::content_length) != header.end()) {
        return bad("a request cannot carry both Content-Length and Transfer-Encoding");
    }
    // The codings of every Transfer-Encoding line, in order; empty list elements do not count
    // (RFC 9110 §5.6.1).
    std::string all;
    int codings = 0;
    bool only_chunked = true;
    for (auto it = range.first; it != range.second; ++it) {
        std::string_view rest(it->value().data(), it->value().size());
        while (true) {
            const auto comma = rest.find(',');
            const std::string_view coding = trim(rest.substr(0, comma));
            if (!coding.empty()) {
                all += (all.empty() ? "" : ", ") + std::string(coding);
                ++codings;
                only_chunked = only_chunked && lower(coding) == "chunked";
            }
            if (comma == std::string_view::npos) {
                break;
            }
            rest.remove_prefix(comma + 1);
        }
    }
    if (codings != 1 || !only_chunked || !parsed_chunked) {
        return bad(
            "Transfer-Encoding must be chunked alone (dot3d decodes no other coding), not '" + all +
            "'");
    }
    return std::nullopt;
}

std::optional<Response> check_host(const RequestHeader &header, const Config &config,
                                   bool loopback) {
    const auto hosts = header.equal_range(http::field::host);
    if (hosts.first != hosts.second && std::next(hosts.first) != hosts.second) {
        return refuse(header, {ServerCode::malformed_http,
                               "a request has one Host header at most (RFC 9112 §3.2)"});
    }
    if (!loopback || hosts.first == hosts.second) {
        return std::nullopt;
    }
    const std::string host = lower(trim(field(header, http::field::host)));
    // host = name [":" port]; an IPv6 literal is bracketed.
    std::string name = host, port;
    if (!host.empty() && host.front() == '[') {
        const auto close = host.find(']');
        name = close == std::string::npos ? host : host.substr(0, close + 1);
        port = close == std::string::npos ? "" : host.substr(close + 1);
    } else if (const auto colon = host.find(':'); colon != std::string::npos) {
        name = host.substr(0, colon);
        port = host.substr(colon);
    }
    const bool port_ok = port.empty() || (port.size() > 1 && port.size() <= 6 && port[0] == ':' &&
                                          std::all_of(port.begin() + 1, port.end(),
                                                      [](char c) { return c >= '0' && c <= '9'; }));
    boost::system::error_code ec;
    bool ip = false;
    if (name.size() > 2 && name.front() == '[' && name.back() == ']') {
        boost::asio::ip::make_address_v6(name.substr(1, name.size() - 2), ec);
        ip = !ec;
    } else if (!name.empty()) {
        boost::asio::ip::make_address_v4(name, ec);
        ip = !ec;
    }
    if (port_ok && (name == "localhost" || ip || listed(config.allowed_hosts, name) ||
                    listed(config.allowed_hosts, host))) {
        return std::nullopt;
    }
    return refuse(header, {ServerCode::forbidden_host,
                           "Host '" + std::string(field(header, http::field::host)) +
                               "' is not localhost, an IP address or a name in --allowed-hosts "
                               "(dot3d listens on loopback; this guards against DNS rebinding)"});
}

std::optional<Response> check_origin(const RequestHeader &header, const Config &config) {
    if (header.find(http::field::origin) == header.end()) {
        return std::nullopt;
    }
    std::string origin = lower(trim(field(header, http::field::origin)));
    while (!origin.empty() && origin.back() == '/') {
        origin.pop_back();
    }
    const std::string host = lower(trim(field(header, http::field::host)));
    if (!host.empty() && (origin == "http://" + host || origin == "https://" + host)) {
        return std::nullopt;
    }
    for (const std::string &allowed : config.allowed_origins) {
        if (allowed == "*" || lower(allowed) == origin) {
            return std::nullopt;
        }
    }
    return refuse(header, {ServerCode::forbidden_origin,
                           "Origin '" + std::string(field(header, http::field::origin)) +
                               "' is neither this server's own (http://" + host +
                               ") nor listed in --allowed-origins"});
}

namespace {

// Whether the request has a body that is not empty (chunked counts: its length is unknown).
bool has_body(const RequestHeader &header) {
    if (header.find(http::field::transfer_encoding) != header.end()) {
        return true;
    }
    const std::string_view length = trim(field(header, http::field::content_length));
    return !length.empty() && length.find_first_not_of('0') != std::string_view::npos;
}

// /v1/assets (POST an upload), /v1/assets/{id} (GET, HEAD, PUT, DELETE) and
// /v1/assets/{id}/render (GET): the token, the method and an upload's Content-Type.
std::optional<Response> check_asset_route(const RequestHeader &header, const Config &config) {
    if (!bearer_authorized(header, config.token)) {
        return unauthorized(header.version(), keep_alive(header));
    }
    const std::string_view path = path_of(header);
    const http::verb m = header.method();
    const bool upload = path == "/v1/assets" || m == http::verb::put;
    if (path == "/v1/assets" && m != http::verb::post) {
        return method_not_allowed(http::verb::post, path, header.version(), keep_alive(header));
    }
    if (route_label(path) == "/v1/assets/{id}/render" && m != http::verb::get &&
        m != http::verb::head) {
        return method_not_allowed(http::verb::get, path, header.version(), keep_alive(header));
    }
    if (route_label(path) == "/v1/assets/{id}" && m != http::verb::get && m != http::verb::head &&
        m != http::verb::put && m != http::verb::delete_) {
        Response res = error_response(
            {ServerCode::method_not_allowed, "use GET, PUT or DELETE for " + std::string(path)},
            header.version(), keep_alive(header));
        res.set(http::field::allow, "GET, HEAD, PUT, DELETE");
        return res;
    }
    if (upload) {
        if (auto type = check_content_type(field(header, http::field::content_type)); !type) {
            return error_response(type.error(), header.version(), keep_alive(header));
        }
    }
    return std::nullopt;
}

} // namespace

std::optional<Response> check_route(const RequestHeader &header, const Config &config) {
    const std::string_view path = path_of(header);
    const bool v1 = path.rfind("/v1/", 0) == 0;
    if (route_label(path) == "other") {
        if (v1 && !bearer_authorized(header, config.token)) {
            return unauthorized(header.version(), keep_alive(header));
        }
        return refuse(header, {ServerCode::not_found, "no such endpoint: " + std::string(path)});
    }
    const bool body_route =
        path == "/v1/render" || path == "/v1/tangents" || path == "/v1/lint" || path == "/v1/jobs";
    if (path.rfind("/v1/assets", 0) == 0) {
        return check_asset_route(header, config);
    }
    if (!body_route) {
        return std::nullopt;
    }
    if (!bearer_authorized(header, config.token)) {
        return unauthorized(header.version(), keep_alive(header));
    }
    if (header.method() != http::verb::post) {
        return method_not_allowed(http::verb::post, path, header.version(), keep_alive(header));
    }
    const std::string_view target(header.target().data(), header.target().size());
    const auto q = target.find('?');
    if (q != std::string_view::npos && split_asset(target.substr(q + 1)).asset) {
        // The stored asset is the model: a body would be a second one.
        if (has_body(header)) {
            return refuse(header, {ErrorCode::invalid_argument,
                                   "asset=ID names a stored model: send no body with it (or "
                                   "drop asset= to send the model)"});
        }
        return std::nullopt;
    }
    if (auto type = check_content_type(field(header, http::field::content_type)); !type) {
        return error_response(type.error(), header.version(), keep_alive(header));
    }
    return std::nullopt;
}

std::optional<Response> check_request_header(const RequestHeader &header, const Config &config,
                                             HeaderContext context) {
    if (auto r = check_framing(header, context.chunked)) {
        return r;
    }
    if (auto r = check_host(header, config, context.loopback)) {
        return r;
    }
    if (auto r = check_origin(header, config)) {
        return r;
    }
    return check_route(header, config);
}

bool bearer_authorized(const RequestHeader &header, std::string_view token) {
    if (token.empty()) {
        return true;
    }
    const std::string_view value = field(header, http::field::authorization);
    constexpr std::string_view kBearer = "Bearer ";
    if (value.size() < kBearer.size() || value.substr(0, kBearer.size()) != kBearer) {
        return false;
    }
    return constant_time_equal(value.substr(kBearer.size()), token);
}

Response method_not_allowed(http::verb allowed, std::string_view path, unsigned version,
                            bool keep_alive) {
    Response res = error_response(
        {ServerCode::method_not_allowed,
         "use " + std::string(http::to_string(allowed)) + " for " + std::string(path)},
        version, keep_alive);
    res.set(http::field::allow, std::string(http::to_string(allowed)));
    return res;
}

Response unauthorized(unsigned version, bool keep_alive) {
    Response res = error_response({ServerCode::unauthorized, "a valid bearer token is required"},
                                  version, keep_alive);
    res.set(http::field::www_authenticate, "Bearer realm=\"dot3\"");
    return res;
}

std::string_view path_of(const RequestHeader &header) {
    std::string_view target(header.target().data(), header.target().size());
    return target.substr(0, target.find('?'));
}

std::string route_label(std::string_view path) {
    if (path.rfind("/v1/jobs/", 0) == 0) {
        return path.size() > 7 && path.substr(path.size() - 7) == "/result" ? "/v1/jobs/{id}/result"
                                                                            : "/v1/jobs/{id}";
    }
    if (path.rfind("/static/", 0) == 0) {
        return "/static/{file}";
    }
    if (path.rfind("/v1/samples/", 0) == 0) {
        return "/v1/samples/{name}";
    }
    if (path.rfind("/v1/assets/", 0) == 0 && path.size() > 11) {
        const std::string_view rest = path.substr(11);
        const auto slash = rest.find('/');
        if (slash == std::string_view::npos) {
            return "/v1/assets/{id}";
        }
        return rest.substr(slash) == "/render" ? "/v1/assets/{id}/render" : "other";
    }
    static const char *known[] = {
        "/healthz",     "/readyz",  "/metrics", "/openapi.json", "/v1/render",
        "/v1/tangents", "/v1/lint", "/v1/jobs", "/v1/samples",   "/",
        "/v1/assets"};
    for (const char *k : known) {
        if (path == k) {
            return k;
        }
    }
    return "other";
}

} // namespace dot3::server
