#include "http_client.hpp"

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include <chrono>
#include <cstdlib>
#include <random>
#include <thread>

namespace dot3::client {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;

namespace {

struct Url {
    std::string host, port, prefix;
};

Result<Url> parse_url(const std::string &server) {
    std::string s = server;
    if (s.rfind("http://", 0) == 0) {
        s = s.substr(7);
    } else if (s.find("://") != std::string::npos) {
        return Error{ErrorCode::invalid_argument,
                     "--server must be an http:// URL, not '" + server + "'"};
    }
    Url u;
    const auto slash = s.find('/');
    std::string authority = s.substr(0, slash);
    u.prefix = slash == std::string::npos ? "" : s.substr(slash);
    while (!u.prefix.empty() && u.prefix.back() == '/') {
        u.prefix.pop_back();
    }
    const auto colon = authority.rfind(':');
    u.host = colon == std::string::npos ? authority : authority.substr(0, colon);
    u.port = colon == std::string::npos ? "80" : authority.substr(colon + 1);
    if (u.host.empty()) {
        return Error{ErrorCode::invalid_argument, "--server has no host: '" + server + "'"};
    }
    return u;
}

std::string url_encode(const std::string &s) {
    std::string out;
    for (unsigned char c : s) {
        if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~' || c == ',') {
            out += char(c);
        } else {
            char buf[4];
            std::snprintf(buf, sizeof buf, "%%%02X", c);
            out += buf;
        }
    }
    return out;
}

} // namespace

Result<HttpReply> post_job(const std::string &server, const std::string &path, const JobInput &job,
                           int attempts) {
    auto url = parse_url(server);
    if (!url) {
        return url.error();
    }
    std::string target = url->prefix + path;
    char sep = '?';
    for (const auto &[k, v] : job.params) {
        target += sep + url_encode(k) + "=" + url_encode(v);
        sep = '&';
    }
    http::request<http::string_body> req{http::verb::post, target, 11};
    req.set(http::field::host, url->host + ":" + url->port);
    req.set(http::field::user_agent, "dot3-cli");
    if (const char *token = std::getenv("DOT3_TOKEN"); token != nullptr && *token) {
        req.set(http::field::authorization, std::string("Bearer ") + token);
    }
    const bool multipart =
        job.kind != JobInput::Kind::scene_document && (job.scene || !job.files.empty());
    if (multipart) {
        const std::string boundary = "dot3-boundary-7f3a9c1e5b2d";
        std::string body;
        const auto part = [&](const std::string &name, const std::string &filename,
                              const std::string &type, const std::string &data) {
            body += "--" + boundary + "\r\nContent-Disposition: form-data; name=\"" + name + "\"";
            if (!filename.empty()) {
                body += "; filename=\"" + filename + "\"";
            }
            body += "\r\nContent-Type: " + type + "\r\n\r\n" + data + "\r\n";
        };
        if (job.scene) {
            part("scene", "", "application/json", *job.scene);
        }
        part("model", job.kind == JobInput::Kind::glb ? "model.glb" : "model.gltf",
             job.kind == JobInput::Kind::glb ? "model/gltf-binary" : "model/gltf+json",
             std::string(job.body.begin(), job.body.end()));
        for (const auto &[name, data] : job.files) {
            part("file", name, "application/octet-stream", std::string(data.begin(), data.end()));
        }
        body += "--" + boundary + "--\r\n";
        req.set(http::field::content_type, "multipart/form-data; boundary=" + boundary);
        req.body() = std::move(body);
    } else {
        req.set(http::field::content_type, job.kind == JobInput::Kind::glb ? "model/gltf-binary"
                                           : job.kind == JobInput::Kind::gltf_json
                                               ? "model/gltf+json"
                                               : "application/json");
        req.body() = std::string(job.body.begin(), job.body.end());
    }
    req.prepare_payload();

    std::mt19937 rng(std::random_device{}());
    std::string last_error;
    for (int attempt = 1; attempt <= attempts; ++attempt) {
        try {
            asio::io_context ioc;
            asio::ip::tcp::resolver resolver(ioc);
            beast::tcp_stream stream(ioc);
            stream.expires_after(std::chrono::seconds(120));
            stream.connect(resolver.resolve(url->host, url->port));
            http::write(stream, req);
            beast::flat_buffer buffer;
            http::response_parser<http::string_body> parser;
            parser.body_limit(std::uint64_t(1) << 31);
            http::read(stream, buffer, parser);
            auto res = parser.release();
            beast::error_code ec;
            stream.socket().shutdown(asio::ip::tcp::socket::shutdown_both, ec);
            const int status = res.result_int();
            if ((status == 429 || status == 503) && attempt < attempts) {
                // Honour Retry-After (seconds), capped, with jitter so retries spread out.
                double wait = 0.5 * attempt;
                if (auto it = res.find(http::field::retry_after); it != res.end()) {
                    wait = std::atof(std::string(it->value()).c_str());
                }
                wait = std::min(std::max(wait, 0.05), 10.0);
                wait *= std::uniform_real_distribution<double>(0.8, 1.2)(rng);
                std::this_thread::sleep_for(std::chrono::duration<double>(wait));
                continue;
            }
            HttpReply reply;
            reply.status = status;
            reply.body = std::move(res.body());
            if (auto it = res.find(http::field::content_type); it != res.end()) {
                reply.content_type = std::string(it->value());
            }
            return reply;
        } catch (const std::exception &e) {
            last_error = e.what();
            if (attempt < attempts) {
                std::this_thread::sleep_for(std::chrono::milliseconds(200 * attempt));
            }
        }
    }
    return Error{ErrorCode::io_failed, "cannot reach dot3d at " + server + ": " + last_error};
}

} // namespace dot3::client
