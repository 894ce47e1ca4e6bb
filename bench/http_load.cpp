// HTTP load: thumbnails per second and p50/p99 latency of POST /v1/render at concurrency 1, 2,
// 4 and 8, for a 100k-triangle GLB with a 1024^2 normal map at 256^2 and 512^2, against the same
// job rendered in-process (the HTTP overhead). Loopback only; bounded in count and time.
//   build/bin/http_load build/bin/dot3d [REQUESTS_PER_POINT]

#include "dot3/process.hpp"
#include "dot3/render.hpp"

#include "gltf_builder.hpp"
#include "meshes.hpp"

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <exception>
#include <fcntl.h>
#include <map>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using Clock = std::chrono::steady_clock;

namespace {

std::vector<std::uint8_t> make_asset() {
    int segments = 1;
    while (segments * (segments / 2) * 2 < 100000) {
        ++segments;
    }
    auto a = dot3::test::asset_from_mesh(dot3::test::torus(segments, segments / 2));
    dot3::Image map;
    map.width = map.height = 1024;
    map.rgba.resize(1024 * 1024 * 4);
    for (int y = 0; y < 1024; ++y) {
        for (int x = 0; x < 1024; ++x) {
            std::uint8_t *p = map.rgba.data() + (std::size_t(y) * 1024 + x) * 4;
            p[0] = std::uint8_t(128 + 80 * std::sin(x * 0.05));
            p[1] = std::uint8_t(128 + 80 * std::cos(y * 0.07));
            p[2] = 220;
            p[3] = 255;
        }
    }
    const int tex = a.add_texture(*dot3::encode_png(map));
    a.json["materials"] = {{{"normalTexture", {{"index", tex}}}}};
    a.json["meshes"][0]["primitives"][0]["material"] = 0;
    return a.glb();
}

double post(asio::io_context &ioc, unsigned short port, const std::string &target,
            const std::string &body) {
    const auto t0 = Clock::now();
    beast::tcp_stream stream(ioc);
    stream.expires_after(std::chrono::seconds(60));
    stream.connect(asio::ip::tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
    http::request<http::string_body> req{http::verb::post, target, 11};
    req.set(http::field::host, "127.0.0.1");
    req.set(http::field::content_type, "model/gltf-binary");
    req.body() = body;
    req.prepare_payload();
    http::write(stream, req);
    beast::flat_buffer buffer;
    http::response_parser<http::string_body> parser;
    parser.body_limit(1u << 30);
    http::read(stream, buffer, parser);
    if (parser.get().result_int() != 200) {
        std::fprintf(stderr, "status %d: %s\n", parser.get().result_int(),
                     parser.get().body().substr(0, 200).c_str());
    }
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

double percentile(std::vector<double> v, double p) {
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, std::size_t(std::ceil(p * double(v.size()))) - 1)];
}

} // namespace

static int run(int argc, char **argv) {
    dot3::configure_process_allocator();
    if (argc < 2) {
        std::fprintf(stderr, "usage: http_load PATH/TO/dot3d [REQUESTS_PER_POINT]\n");
        return 2;
    }
    const int per_point = argc > 2 ? std::atoi(argv[2]) : 24;
    const auto glb = make_asset();
    const std::string body(glb.begin(), glb.end());
    std::printf("asset: %zu-byte GLB, 100k triangles, 1024^2 normal map\n", glb.size());

    // In-process, the same job (loader, bases, render, encode), median of 9 warm runs.
    std::map<int, double> in_process, in_process_cached;
    {
        auto context = dot3::RenderContext::create().value();
        for (int size : {256, 512}) {
            // As dot3d's scene cache does: the scene loaded and the geometry prepared once.
            dot3::JobInput once;
            once.kind = dot3::JobInput::Kind::glb;
            once.body = glb;
            once.params = {{"size", std::to_string(size)}};
            auto cached_doc = dot3::load_job(once);
            auto geometry =
                dot3::prepare_geometry(cached_doc->scene, cached_doc->options.basis, false).value();
            std::vector<double> c;
            for (int i = 0; i < 10; ++i) {
                const auto t0 = Clock::now();
                auto image = dot3::render(*context, cached_doc->scene, cached_doc->options, nullptr,
                                          geometry.get());
                auto png = dot3::encode_png(*image);
                if (i > 0) {
                    c.push_back(
                        std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
                }
            }
            in_process_cached[size] = percentile(c, 0.5);
            std::vector<double> t;
            for (int i = 0; i < 10; ++i) {
                dot3::JobInput job;
                job.kind = dot3::JobInput::Kind::glb;
                job.body = glb;
                job.params = {{"size", std::to_string(size)}};
                const auto t0 = Clock::now();
                auto doc = dot3::load_job(job);
                auto image = dot3::render(*context, doc->scene, doc->options);
                auto png = dot3::encode_png(*image);
                if (i > 0) {
                    t.push_back(
                        std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
                }
            }
            in_process[size] = percentile(t, 0.5);
        }
    }

    const unsigned short port = 18500 + unsigned(getpid() % 1000);
    const pid_t server = fork();
    if (server == 0) {
        const int null = open("/dev/null", O_WRONLY);
        dup2(null, 2); // the request log would drown the table
        const std::string listen = "127.0.0.1:" + std::to_string(port);
        execl(argv[1], argv[1], "--listen", listen.c_str(), "--queue", "64",
              static_cast<char *>(nullptr));
        _exit(127);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    std::printf("\n| size | concurrency | thumbnails/s | p50 ms | p99 ms | in-process ms (uncached "
                "/ cached) | HTTP overhead (p50 at c=1 - cached) |\n");
    std::printf("| --- | --- | --- | --- | --- | --- | --- |\n");
    for (int size : {256, 512}) {
        const std::string target = "/v1/render?size=" + std::to_string(size);
        {
            asio::io_context ioc;
            post(ioc, port, target, body); // warm
        }
        for (int concurrency : {1, 2, 4, 8}) {
            std::vector<double> latencies(static_cast<std::size_t>(per_point), 0.0);
            std::atomic<int> next{0};
            const auto t0 = Clock::now();
            std::vector<std::thread> threads;
            threads.reserve(std::size_t(concurrency));
            for (int c = 0; c < concurrency; ++c) {
                threads.emplace_back([&] {
                    asio::io_context ioc;
                    for (int i; (i = next.fetch_add(1)) < per_point;) {
                        latencies[std::size_t(i)] = post(ioc, port, target, body);
                    }
                });
            }
            for (auto &t : threads) {
                t.join();
            }
            const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
            const double p50 = percentile(latencies, 0.5);
            std::printf(
                "| %d | %d | %.1f | %.1f | %.1f | %.1f / %.1f | %s |\n", size, concurrency,
                per_point / seconds, p50, percentile(latencies, 0.99), in_process[size],
                in_process_cached[size],
                concurrency == 1
                    ? (std::to_string(int(std::lround(p50 - in_process_cached[size]))) + " ms")
                          .c_str()
                    : "");
        }
    }
    kill(server, SIGTERM);
    int status = 0;
    waitpid(server, &status, 0);
    return 0;
}

int main(int argc, char **argv) {
    // The last catch: an exception that escapes is reported, never a silent std::terminate.
    try {
        return run(argc, argv);
    } catch (const std::exception &e) {
        std::fprintf(stderr, "http_load: internal error: %s\n", e.what());
    } catch (...) {
        std::fprintf(stderr, "http_load: internal error\n");
    }
    return 1;
}
