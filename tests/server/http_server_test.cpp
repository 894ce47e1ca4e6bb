// dot3d's HTTP layer (server/http_server.cpp, server/request_checks.cpp) over real loopback
// connections: framing, HEAD, 100-continue, the in-flight body budget, Origin and Host, logs and
// metrics for the layer's own errors, and graceful shutdown under concurrent uploads.

#include "http_client.hpp"

#include "gltf_builder.hpp"
#include "meshes.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <functional>
#include <string_view>
#include <thread>

namespace {

using dot3::test::http_request;
using dot3::test::parse_response;
using dot3::test::RawConnection;
using dot3::test::RawResponse;
using dot3::test::ServerProcess;
using nlohmann::json;
using namespace std::chrono_literals;

// A small normal-mapped scene document, padded with trailing whitespace (still valid JSON) to
// `bytes` when given.
std::string scene_document(int size = 32, std::size_t bytes = 0) {
    const auto m = dot3::test::sphere(16, 8);
    json doc = {{"mesh",
                 {{"positions", m.positions},
                  {"normals", m.normals},
                  {"uvs", m.uvs},
                  {"indices", m.indices}}},
                {"textures",
                 {{"normal", "data:image/png;base64," +
                                 dot3::test::base64(dot3::test::solid_png(8, 8, 150, 128, 240))}}},
                {"output", {{"width", size}, {"height", size}}}};
    std::string text = doc.dump();
    if (text.size() < bytes) {
        text.append(bytes - text.size(), ' ');
    }
    return text;
}

// A request head (no body), each extra line "Name: value"; Host 127.0.0.1 unless a line gives one.
std::string head(const std::string &method, const std::string &target,
                 const std::vector<std::string> &lines = {},
                 const std::string &version = "HTTP/1.1") {
    std::string out = method + " " + target + " " + version + "\r\n";
    if (std::none_of(lines.begin(), lines.end(),
                     [](const std::string &l) { return l.rfind("Host:", 0) == 0; })) {
        out += "Host: 127.0.0.1\r\n";
    }
    for (const auto &l : lines) {
        out += l + "\r\n";
    }
    return out + "\r\n";
}

std::string error_code(const std::string &body) {
    auto j = json::parse(body, nullptr, false);
    return j.is_discarded() || !j.contains("error") ? "(no JSON error body)"
                                                    : j["error"]["code"].get<std::string>();
}

int count(const std::string &haystack, const std::string &needle) {
    int n = 0;
    for (auto at = haystack.find(needle); at != std::string::npos;
         at = haystack.find(needle, at + 1)) {
        ++n;
    }
    return n;
}

class Http : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        shared_server = new ServerProcess({"--body-limit", "100000", "--request-timeout", "1500"});
        ASSERT_TRUE(shared_server->started()) << shared_server->log();
        ASSERT_TRUE(shared_server->wait_ready()) << shared_server->log();
    }
    static void TearDownTestSuite() {
        delete shared_server;
        shared_server = nullptr;
    }
    unsigned short port() const { return shared_server->port(); }
    static ServerProcess *shared_server;
};
ServerProcess *Http::shared_server = nullptr;

// The answer to `bytes` sent on a fresh connection, and whether the server closed it afterwards.
struct Exchange {
    std::string bytes;
    bool closed = false;
};
Exchange exchange(unsigned short port, const std::string &bytes,
                  std::chrono::milliseconds wait = 3s) {
    RawConnection c(port);
    c.send(bytes);
    Exchange e;
    e.bytes = c.read_to_close(wait);
    e.closed = c.closed();
    return e;
}

TEST_F(Http, TransferEncodingNotEndingInChunkedIs400AndClosesSoNothingIsSmuggled) {
    const std::string smuggled = head("GET", "/smuggled");
    for (const char *coding :
         {"xchunked", "chunked, identity", "gzip", "identity", "gzip, chunked"}) {
        const auto e = exchange(port(), head("POST", "/v1/lint",
                                             {"Content-Type: application/json",
                                              std::string("Transfer-Encoding: ") + coding}) +
                                            smuggled);
        const RawResponse r = parse_response(e.bytes);
        EXPECT_EQ(r.status, 400) << coding << "\n" << e.bytes;
        EXPECT_EQ(error_code(r.body), "bad_transfer_encoding") << coding;
        EXPECT_EQ(r.header("connection"), "close") << coding;
        EXPECT_EQ(count(e.bytes, "HTTP/1.1 "), 1)
            << coding << ": the bytes after the header ran as a request\n"
            << e.bytes;
        EXPECT_TRUE(e.closed) << coding;
    }
    // Chunked alone is read as the body, and only it.
    const std::string doc = scene_document(16);
    char size[32];
    std::snprintf(size, sizeof size, "%zx\r\n", doc.size());
    RawConnection c(port());
    c.send(
        head("POST", "/v1/lint", {"Content-Type: application/json", "Transfer-Encoding: chunked"}) +
        size + doc + "\r\n0\r\n\r\n" + head("GET", "/healthz", {"Connection: close"}));
    const std::string bytes = c.read_to_close(10s);
    const RawResponse lint = parse_response(bytes);
    EXPECT_EQ(lint.status, 200) << bytes;
    EXPECT_EQ(parse_response(bytes.substr(lint.size)).status, 200) << bytes;
}

TEST_F(Http, ContentLengthBesideTransferEncodingIs400AndCloses) {
    const std::string smuggled = head("GET", "/smuggled");
    const std::vector<std::vector<std::string>> cases = {
        {"Transfer-Encoding: gzip", "Content-Length: 5"},
        {"Transfer-Encoding: chunked", "Content-Length: 5"},
        {"Content-Length: 5", "Transfer-Encoding: chunked"},
    };
    for (auto lines : cases) {
        lines.push_back("Content-Type: application/json");
        const auto e = exchange(port(), head("POST", "/v1/lint", lines) + "{}   " + smuggled);
        const RawResponse r = parse_response(e.bytes);
        EXPECT_EQ(r.status, 400) << lines[0] << " + " << lines[1] << "\n" << e.bytes;
        EXPECT_EQ(count(e.bytes, "HTTP/1.1 "), 1) << e.bytes;
        EXPECT_TRUE(e.closed);
    }
    // HTTP/1.0 has no Transfer-Encoding (RFC 9112 §6.1).
    const auto e = exchange(
        port(), head("POST", "/v1/lint",
                     {"Content-Type: application/json", "Transfer-Encoding: chunked"}, "HTTP/1.0") +
                    "2\r\n{}\r\n0\r\n\r\n");
    EXPECT_EQ(parse_response(e.bytes).status, 400) << e.bytes;
    EXPECT_EQ(error_code(parse_response(e.bytes).body), "bad_transfer_encoding");
}

TEST_F(Http, HeadAnswersCarryTheGetHeadersAndNoBody) {
    for (const char *path : {"/healthz", "/", "/openapi.json", "/v1/samples"}) {
        const auto get = http_request(port(), "GET", path);
        ASSERT_EQ(get.status, 200) << path;
        RawConnection c(port());
        // HEAD, then a GET on the same connection: the GET's answer must come right after the
        // HEAD's header.
        c.send(head("HEAD", path) + head("GET", "/healthz", {"Connection: close"}));
        const std::string bytes = c.read_to_close(5s);
        const RawResponse h = parse_response(bytes, true);
        EXPECT_EQ(h.status, 200) << path << "\n" << bytes.substr(0, 300);
        EXPECT_EQ(h.header("content-length"), std::to_string(get.body.size())) << path;
        EXPECT_EQ(h.header("content-type"), get.headers.at("content-type")) << path;
        const RawResponse next = parse_response(bytes.substr(h.size));
        EXPECT_EQ(next.status, 200) << path << ": a body followed the HEAD answer\n"
                                    << bytes.substr(h.size, 200);
        EXPECT_EQ(next.body, "{\"status\":\"ok\"}\n");
    }
    // An error answer to HEAD has no body either.
    const auto e = exchange(port(), head("HEAD", "/v1/render") +
                                        head("GET", "/healthz", {"Connection: close"}));
    const RawResponse h = parse_response(e.bytes, true);
    EXPECT_EQ(h.status, 405);
    EXPECT_NE(h.header("content-length"), "0");
    EXPECT_EQ(parse_response(e.bytes.substr(h.size)).status, 200) << e.bytes;
}

TEST_F(Http, ExpectContinueGets100BeforeTheBody) {
    const std::string doc = scene_document(16, 50000);
    RawConnection c(port());
    c.send(head("POST", "/v1/lint",
                {"Content-Type: application/json", "Content-Length: " + std::to_string(doc.size()),
                 "Expect: 100-continue"}));
    const std::string interim = c.read_until("\r\n\r\n", 2s);
    ASSERT_EQ(interim.rfind("HTTP/1.1 100 Continue\r\n\r\n", 0), 0u)
        << "no 100 Continue within 2 s: '" << interim << "'";
    c.take(interim.size());
    c.send(doc);
    const RawResponse r = parse_response(c.read_until("}\n", 10s));
    EXPECT_EQ(r.status, 200) << r.body;
    EXPECT_NE(r.body.find("\"issues\""), std::string::npos) << r.body;
}

TEST(HttpExpect, HeaderOnlyRefusalsComeAtOnceInsteadOf100AndClose) {
    ServerProcess server({"--body-limit", "100000"}, {"DOT3_TOKEN=s3cret"});
    ASSERT_TRUE(server.started()) << server.log();
    struct Case {
        std::string request;
        int status;
        const char *code;
    };
    const std::string json_body = "Content-Type: application/json",
                      auth = "Authorization: Bearer s3cret";
    const std::string expect = "Expect: 100-continue", length = "Content-Length: 50000";
    const std::vector<Case> cases = {
        {head("POST", "/v1/render", {json_body, length, expect}), 401, "unauthorized"},
        {head("POST", "/v1/nope", {json_body, length, expect}), 401, "unauthorized"},
        {head("POST", "/v1/nope", {auth, json_body, length, expect}), 404, "not_found"},
        {head("POST", "/nope", {json_body, length, expect}), 404, "not_found"},
        {head("PUT", "/v1/render", {auth, json_body, length, expect}), 405, "method_not_allowed"},
        {head("POST", "/v1/render", {auth, "Content-Type: text/plain", length, expect}), 415,
         "unsupported_format"},
        {head("POST", "/v1/render", {auth, "Content-Type: multipart/form-data", length, expect}),
         400, "malformed"},
        {head("POST", "/v1/render", {auth, json_body, "Content-Length: 200000", expect}), 413,
         "body_too_large"},
        {head("POST", "/v1/render",
              {auth, json_body, length, expect, "Origin: http://evil.example"}),
         403, "forbidden_origin"},
    };
    for (const Case &k : cases) {
        RawConnection c(server.port());
        c.send(k.request);
        // Within 2 s, not after the request timeout (curl sends the body after waiting 1 s).
        const std::string bytes = c.read_until("}\n", 2s);
        const RawResponse r = parse_response(bytes);
        EXPECT_EQ(r.status, k.status) << k.request << "\n" << bytes;
        EXPECT_EQ(error_code(r.body), k.code) << k.request;
        EXPECT_EQ(r.header("connection"), "close") << k.request;
        c.read_to_close(3s);
        EXPECT_TRUE(c.closed()) << k.request;
    }
    // The 401 and 405 carry their headers.
    auto r = parse_response(exchange(server.port(), cases[0].request).bytes);
    EXPECT_EQ(r.header("www-authenticate"), "Bearer realm=\"dot3\"");
    r = parse_response(exchange(server.port(), cases[4].request).bytes);
    EXPECT_EQ(r.header("allow"), "POST");
}

TEST_F(Http, ErrorsOfTheHttpLayerAreLoggedAndCounted) {
    auto metric = [&](const std::string &route, int status) {
        const std::string text = http_request(port(), "GET", "/metrics").body;
        const std::string key = "dot3_requests_total{route=\"" + route + "\",status=\"" +
                                std::to_string(status) + "\"} ";
        const auto at = text.find(key);
        return at == std::string::npos ? 0 : std::atoi(text.c_str() + at + key.size());
    };
    struct Case {
        std::string request, route;
        int status;
    };
    const std::vector<Case> cases = {
        {"NOT HTTP AT ALL\r\n\r\n", "other", 400},
        {head("GET", "/healthz", {"X-Big: " + std::string(10000, 'a')}), "/healthz", 431},
        {head("POST", "/v1/render", {"Content-Type: application/json", "Content-Length: 200000"}),
         "/v1/render", 413},
        {head("POST", "/v1/lint", {"Content-Type: application/json", "Transfer-Encoding: gzip"}),
         "/v1/lint", 400},
        {head("GET", "/healthz", {"Host: rebound.example"}), "/healthz", 403},
        {"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n", "/healthz", 408}, // never finished
    };
    for (const Case &k : cases) {
        const int before = metric(k.route, k.status);
        RawConnection c(port());
        c.send(k.request);
        const std::string bytes = c.read_until("}\n", 5s);
        const RawResponse r = parse_response(bytes);
        EXPECT_EQ(r.status, k.status) << k.request.substr(0, 80) << "\n" << bytes;
        ASSERT_FALSE(r.header("x-request-id").empty()) << bytes;
        EXPECT_EQ(metric(k.route, k.status), before + 1) << k.route << " " << k.status;
        const std::string log = shared_server->log();
        const auto line = log.find("\"request_id\":\"" + r.header("x-request-id") + "\"");
        ASSERT_NE(line, std::string::npos) << "no log line for the " << k.status << "\n"
                                           << log.substr(log.size() > 2000 ? log.size() - 2000 : 0);
        const std::string text =
            log.substr(log.rfind('\n', line) + 1, log.find('\n', line) - log.rfind('\n', line) - 1);
        EXPECT_EQ(json::parse(text)["status"], k.status) << text;
    }
}

TEST(HttpBudget, BodiesPastTheInflightBudgetGet503BusyUntilOthersAreDone) {
    ServerProcess server({"--body-limit", "2000000", "--inflight-body-limit", "3000000"});
    ASSERT_TRUE(server.started() && server.wait_ready()) << server.log();
    const auto upload = [&](RawConnection &c, std::size_t length) {
        c.send(head("POST", "/v1/lint",
                    {"Content-Type: application/json", "Content-Length: " + std::to_string(length),
                     "Expect: 100-continue"}));
        std::string bytes = c.read_until("\r\n\r\n", 3s);
        c.take(bytes.find("\r\n\r\n") == std::string::npos ? bytes.size()
                                                           : bytes.find("\r\n\r\n") + 4);
        return bytes;
    };
    const auto is_busy = [](const std::string &bytes) {
        const RawResponse r = parse_response(bytes);
        return r.status == 503 && error_code(r.body) == "busy" && r.header("retry-after") == "1" &&
               r.header("connection") == "close";
    };
    // A holds 2 MB of the 3 MB budget while its body arrives.
    RawConnection a(server.port());
    ASSERT_EQ(upload(a, 2000000).rfind("HTTP/1.1 100", 0), 0u);
    // 1.5 MB more does not fit: refused before its body is sent.
    {
        RawConnection b(server.port());
        std::string bytes = upload(b, 1500000);
        bytes += b.read_to_close(3s);
        EXPECT_TRUE(is_busy(bytes)) << bytes;
        EXPECT_TRUE(b.closed());
    }
    // 0.9 MB fits; dropping that connection gives its share back.
    {
        RawConnection c(server.port());
        ASSERT_EQ(upload(c, 900000).rfind("HTTP/1.1 100", 0), 0u);
    }
    // A chunked body counts as it grows: refused once past what is left (1 MB).
    {
        RawConnection d(server.port());
        d.send(head("POST", "/v1/lint",
                    {"Content-Type: application/json", "Transfer-Encoding: chunked"}));
        const std::string chunk(250000, ' ');
        char size[32];
        std::snprintf(size, sizeof size, "%zx\r\n", chunk.size());
        for (int i = 0; i < 6 && d.send(size + chunk + "\r\n"); ++i) {
        }
        const std::string bytes = d.read_to_close(5s);
        EXPECT_TRUE(is_busy(bytes)) << bytes.substr(0, 400);
    }
    // A's body completes and is served; its reservation is then released.
    a.send(scene_document(16, 2000000));
    const RawResponse done = parse_response(a.read_until("}\n", 20s));
    EXPECT_EQ(done.status, 200) << done.body.substr(0, 300);
    RawConnection e(server.port());
    EXPECT_EQ(upload(e, 1500000).rfind("HTTP/1.1 100", 0), 0u);
    RawConnection f(server.port());
    EXPECT_EQ(upload(f, 1400000).rfind("HTTP/1.1 100", 0), 0u) << "the budget was not released";
}

TEST(HttpOrigin, ForeignOriginsAre403UnlessAllowed) {
    ServerProcess server({"--allowed-origins", "http://app.example:3000, https://tools.example"});
    ASSERT_TRUE(server.started() && server.wait_ready()) << server.log();
    const std::string doc = scene_document(8);
    const std::string own = "127.0.0.1:" + std::to_string(server.port());
    const auto lint = [&](const std::map<std::string, std::string> &headers) {
        return http_request(server.port(), "POST", "/v1/lint", doc, "application/json", headers);
    };
    const auto foreign = lint({{"Origin", "http://evil.example"}});
    EXPECT_EQ(foreign.status, 403);
    EXPECT_EQ(error_code(foreign.body), "forbidden_origin");
    EXPECT_EQ(lint({{"Origin", "null"}}).status, 403);
    EXPECT_EQ(lint({{"Origin", "http://127.0.0.1"}, {"Host", own}}).status, 403)
        << "another port is another origin";
    // The page dot3d serves posts with its own origin.
    EXPECT_EQ(lint({{"Origin", "http://" + own}, {"Host", own}}).status, 200);
    EXPECT_EQ(lint({{"Origin", "http://localhost:8080"}, {"Host", "localhost:8080"}}).status, 200);
    EXPECT_EQ(lint({{"Origin", "http://app.example:3000"}}).status, 200);
    EXPECT_EQ(lint({{"Origin", "https://tools.example"}}).status, 200);
    EXPECT_EQ(lint({}).status, 200);
    ServerProcess any({}, {"DOT3_ALLOWED_ORIGINS=*"});
    ASSERT_TRUE(any.started() && any.wait_ready()) << any.log();
    EXPECT_EQ(http_request(any.port(), "POST", "/v1/lint", doc, "application/json",
                           {{"Origin", "http://evil.example"}})
                  .status,
              200);
}

TEST(HttpHost, OnLoopbackOnlyLocalNamesAndAddressesAreServed) {
    ServerProcess server({"--allowed-hosts", "dot3.internal"});
    ASSERT_TRUE(server.started()) << server.log();
    const auto get = [&](const std::string &host) {
        return http_request(server.port(), "GET", "/healthz", "", "", {{"Host", host}});
    };
    const auto rebound = get("evil.example:" + std::to_string(server.port()));
    EXPECT_EQ(rebound.status, 403);
    EXPECT_EQ(error_code(rebound.body), "forbidden_host");
    EXPECT_EQ(get("evil.example").status, 403);
    EXPECT_EQ(get("localhost.evil.example").status, 403);
    EXPECT_EQ(get("localhost:abc").status, 403);
    for (const char *ok :
         {"localhost", "localhost:8080", "LOCALHOST:1", "127.0.0.1", "127.0.0.1:9", "[::1]:8080",
          "[::1]", "10.1.2.3:80", "dot3.internal", "dot3.internal:8443"}) {
        EXPECT_EQ(get(ok).status, 200) << ok;
    }
    const auto twice = exchange(
        server.port(),
        head("GET", "/healthz", {"Host: localhost", "Host: evil.example", "Connection: close"}));
    EXPECT_EQ(parse_response(twice.bytes).status, 400) << twice.bytes;
    // Not on loopback, any Host is served (a load balancer or orchestrator names the service).
    ServerProcess open({"--listen", "0.0.0.0:{port}"});
    ASSERT_TRUE(open.started()) << open.log();
    EXPECT_EQ(
        http_request(open.port(), "GET", "/healthz", "", "", {{"Host", "dot3.example.com"}}).status,
        200);
}

// Eight concurrent 3 MB uploads and SIGTERM at `moment`: every one is answered with its PNG, the
// idle kept-alive connection is closed, and dot3d exits 0. `moment` returns how many requests were
// certainly not answered yet when it returned (still uploading or queued): at least those answers
// carry Connection: close. One answered before the signal was kept alive, as it should be, and was
// closed by the drain.
void sigterm_during_uploads(const std::function<int(ServerProcess &)> &moment,
                            std::chrono::milliseconds pause) {
    ServerProcess server({"--workers", "1", "--queue", "16"});
    ASSERT_TRUE(server.started() && server.wait_ready()) << server.log();
    RawConnection idle(server.port());
    idle.send(head("GET", "/healthz"));
    ASSERT_EQ(parse_response(idle.read_until("}\n", 5s)).status, 200);
    const std::string doc = scene_document(256, 3u << 20);
    std::vector<std::string> answers(8);
    std::vector<std::thread> clients;
    for (std::size_t i = 0; i < answers.size(); ++i) {
        clients.emplace_back([&, i] {
            RawConnection c(server.port());
            c.send(head("POST", "/v1/render?yaw=" + std::to_string(10 * i),
                        {"Content-Type: application/json",
                         "Content-Length: " + std::to_string(doc.size())}) +
                   doc.substr(0, doc.size() / 2));
            std::this_thread::sleep_for(pause);
            c.send(doc.substr(doc.size() / 2));
            answers[i] = c.read_to_close(60s);
        });
    }
    const int pending = moment(server);
    server.signal(SIGTERM);
    idle.read_to_close(3s);
    EXPECT_TRUE(idle.closed()) << "an idle kept-alive connection stays open while draining";
    for (auto &t : clients) {
        t.join();
    }
    int closed = 0;
    for (const std::string &bytes : answers) {
        const RawResponse r = parse_response(bytes);
        EXPECT_EQ(r.status, 200) << bytes.substr(0, 300);
        EXPECT_EQ(r.header("content-type"), "image/png");
        closed += r.header("connection") == "close" ? 1 : 0;
        EXPECT_EQ(r.body.rfind("\x89PNG", 0), 0u);
    }
    EXPECT_GE(closed, pending) << "answers after the signal must say Connection: close";
    EXPECT_EQ(server.wait_exit(60s), 0) << server.log();
    if (::testing::Test::HasFailure()) {
        std::printf("%s\n", server.log().c_str());
    }
}

TEST(HttpShutdown, SigtermWhileBodiesAreArrivingAnswersEveryUpload) {
    // Every body is still half sent when the signal comes.
    sigterm_during_uploads(
        [](ServerProcess &) {
            std::this_thread::sleep_for(300ms);
            return 8;
        },
        1500ms);
}

TEST(HttpShutdown, SigtermWhileUploadsAreQueuedAndRenderingAnswersEveryOne) {
    sigterm_during_uploads(
        [](ServerProcess &server) {
            // Wait until one renders and others wait for the worker: those queued then are
            // answered after the signal (the one rendering may just finish before it).
            for (int i = 0; i < 400; ++i) {
                const std::string m = http_request(server.port(), "GET", "/metrics").body;
                constexpr std::string_view kDepth = "\ndot3_queue_depth ";
                const auto depth = m.find(kDepth);
                if (m.find("dot3_in_flight 1") != std::string::npos && depth != std::string::npos) {
                    const int queued = std::atoi(m.c_str() + depth + kDepth.size());
                    if (queued > 0) {
                        return queued;
                    }
                }
                std::this_thread::sleep_for(5ms);
            }
            ADD_FAILURE() << "the renders never queued";
            return 0;
        },
        0ms);
}

} // namespace
