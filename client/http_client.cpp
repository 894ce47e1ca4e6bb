#include "http_client.hpp"

#include "asset_id.hpp"

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <nlohmann/json.hpp>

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

namespace {

// The job's model as a request body: a JSON document, a GLB, a glTF, or multipart for a glTF
// with files or a separate scene document. Returns the Content-Type.
std::string encode_model(const JobInput &job, std::string &body) {
    const bool multipart =
        !job.environment.empty() ||
        (job.kind != JobInput::Kind::scene_document && (job.scene || !job.files.empty()));
    if (!multipart) {
        body.assign(job.body.begin(), job.body.end());
        return job.kind == JobInput::Kind::glb         ? "model/gltf-binary"
               : job.kind == JobInput::Kind::gltf_json ? "model/gltf+json"
                                                       : "application/json";
    }
    const std::string boundary = "dot3-boundary-7f3a9c1e5b2d";
    const auto part = [&](const std::string &name, const std::string &filename,
                          const std::string &type, const std::string &data) {
        body += "--" + boundary + "\r\nContent-Disposition: form-data; name=\"" + name + "\"";
        if (!filename.empty()) {
            body += "; filename=\"" + filename + "\"";
        }
        body += "\r\nContent-Type: " + type + "\r\n\r\n" + data + "\r\n";
    };
    if (!job.environment.empty()) {
        // Labelled as what it is (dot3d itself tells the formats apart by their first bytes).
        const auto &e = job.environment;
        const bool exr =
            e.size() >= 4 && e[0] == 0x76 && e[1] == 0x2f && e[2] == 0x31 && e[3] == 0x01;
        part("environment", exr ? "environment.exr" : "environment.hdr",
             exr ? "image/x-exr" : "image/vnd.radiance", std::string(e.begin(), e.end()));
    }
    if (job.kind == JobInput::Kind::scene_document) {
        // A scene document with an environment: the document as the scene part, alone.
        part("scene", "", "application/json", std::string(job.body.begin(), job.body.end()));
        body += "--" + boundary + "--\r\n";
        return "multipart/form-data; boundary=" + boundary;
    }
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
    return "multipart/form-data; boundary=" + boundary;
}

// The job's params as a query string, after `first` ('?' or '&').
std::string query_of(const JobInput &job, char first) {
    std::string q;
    char sep = first;
    for (const auto &[k, v] : job.params) {
        q += sep + url_encode(k) + "=" + url_encode(v);
        sep = '&';
    }
    return q;
}

// One request (target under the server's prefix), retrying 429 and 503 as Retry-After says and
// a failed connection after a pause, up to `attempts` times.
Result<HttpReply> send(const std::string &server, http::verb verb, const std::string &target,
                       const std::string &content_type, std::string body, int attempts) {
    auto url = parse_url(server);
    if (!url) {
        return url.error();
    }
    http::request<http::string_body> req{verb, url->prefix + target, 11};
    req.set(http::field::host, url->host + ":" + url->port);
    req.set(http::field::user_agent, "dot3-cli");
    if (const char *token = std::getenv("DOT3_TOKEN"); token != nullptr && *token) {
        req.set(http::field::authorization, std::string("Bearer ") + token);
    }
    if (!content_type.empty()) {
        req.set(http::field::content_type, content_type);
    }
    req.body() = std::move(body);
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
            parser.skip(verb == http::verb::head);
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
            if (auto it = res.find("X-Dot3-Notes"); it != res.end()) {
                const auto notes = nlohmann::json::parse(std::string(it->value()), nullptr, false);
                for (const auto &n : notes.is_array() ? notes : nlohmann::json::array()) {
                    if (n.is_string()) {
                        reply.notes.push_back(n.get<std::string>());
                    }
                }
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

// Whether a reply is dot3d's 404 asset_unknown.
bool asset_unknown(const HttpReply &reply) {
    if (reply.status != 404) {
        return false;
    }
    auto j = nlohmann::json::parse(reply.body, nullptr, false);
    return !j.is_discarded() && j.contains("error") && j["error"].is_object() &&
           j["error"].value("code", nlohmann::json()) == "asset_unknown";
}

} // namespace

Result<HttpReply> post_job(const std::string &server, const std::string &path, const JobInput &job,
                           int attempts) {
    std::string body;
    const std::string type = encode_model(job, body);
    return send(server, http::verb::post, path + query_of(job, '?'), type, std::move(body),
                attempts);
}

Result<HttpReply> post_job_by_asset(const std::string &server, const std::string &path,
                                    const JobInput &job, StoredAssetTrace *trace, int attempts) {
    if (job.kind == JobInput::Kind::scene_document && (job.scene || !job.files.empty())) {
        // post_job sends a scene document alone: its id would not be this job's. An environment
        // is stored with the model (it is part of the asset's id), so it goes up once too.
        return post_job(server, path, job, attempts);
    }
    const std::string id = server::asset_id(job);
    const auto upload = [&]() -> Result<HttpReply> {
        std::string body;
        const std::string type = encode_model(job, body);
        if (trace != nullptr) {
            ++trace->uploads;
        }
        return send(server, http::verb::put, "/v1/assets/" + id, type, std::move(body), attempts);
    };
    const auto render = [&] {
        return send(server, http::verb::post, path + "?asset=" + id + query_of(job, '&'), "", "",
                    attempts);
    };
    auto held = send(server, http::verb::head, "/v1/assets/" + id, "", "", attempts);
    if (!held) {
        return held.error();
    }
    if (held->status == 404) {
        auto put = upload();
        if (!put || (put->status != 200 && put->status != 201)) {
            return put;
        }
    } else if (held->status != 200) {
        // A dot3d without the asset store (or refusing this client): send the model itself.
        return post_job(server, path, job, attempts);
    }
    auto reply = render();
    if (reply && asset_unknown(*reply)) {
        // The replica lost it (evicted, restarted, or another replica answered): once more.
        auto put = upload();
        if (!put || (put->status != 200 && put->status != 201)) {
            return put;
        }
        reply = render();
    }
    return reply;
}

} // namespace dot3::client
