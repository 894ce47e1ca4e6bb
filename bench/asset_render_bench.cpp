// A warm re-render by stored asset id over HTTP against the same prepared render in-process,
// side by side in one run: the 100k-triangle GLB with a 1024^2 normal map of http_load, stored
// once in a dot3d it starts (POST /v1/assets), then rendered at 256^2 by id (GET
// /v1/assets/{id}/render and POST /v1/render?asset=ID, each on a new connection as curl makes
// them) alternately with the in-process render of the scene and bases loaded once (what dot3d's
// scene cache holds). Prints the medians and their ratio (the target: at most 1.10), and
// for reference the same render sending the model's body every time.
//   build/bin/asset_render_bench build/bin/dot3d [ROUNDS]

#include "dot3/process.hpp"
#include "dot3/render.hpp"

#include "gltf_builder.hpp"
#include "meshes.hpp"

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <exception>
#include <fcntl.h>
#include <stdexcept>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using Clock = std::chrono::steady_clock;

namespace {

// http_load's asset: a torus of about 100k triangles with a 1024^2 normal map.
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

struct Reply {
    int status = 0;
    std::string body;
};

// One request on a new connection (as curl makes it).
Reply request(unsigned short port, http::verb verb, const std::string &target,
              const std::string &body = "", const char *type = nullptr) {
    asio::io_context ioc;
    beast::tcp_stream stream(ioc);
    stream.expires_after(std::chrono::seconds(60));
    stream.connect(asio::ip::tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
    http::request<http::string_body> req{verb, target, 11};
    req.set(http::field::host, "127.0.0.1");
    if (type != nullptr) {
        req.set(http::field::content_type, type);
    }
    req.body() = body;
    req.prepare_payload();
    http::write(stream, req);
    beast::flat_buffer buffer;
    http::response_parser<http::string_body> parser;
    parser.body_limit(1u << 30);
    http::read(stream, buffer, parser);
    return {int(parser.get().result_int()), parser.get().body()};
}

double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : (v[v.size() / 2 - 1] + v[v.size() / 2]) / 2;
}

bool wait_listening(unsigned short port) {
    for (int i = 0; i < 200; ++i) {
        try {
            if (request(port, http::verb::get, "/readyz").status == 200) {
                return true;
            }
        } catch (const std::exception &) {
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
}

} // namespace

static int run(int argc, char **argv) {
    dot3::configure_process_allocator();
    if (argc < 2) {
        std::fprintf(stderr, "usage: asset_render_bench PATH/TO/dot3d [ROUNDS]\n");
        return 2;
    }
    const int rounds = argc > 2 ? std::max(3, std::atoi(argv[2])) : 21;
    const auto glb = make_asset();
    const std::string body(glb.begin(), glb.end());
    std::printf("asset: %zu-byte GLB, 100k triangles, 1024^2 normal map; 256^2, %d rounds\n",
                glb.size(), rounds);

    // In-process, prepared once: the scene loaded and its bases computed, as the scene cache
    // holds them; each round renders, reads back and encodes.
    auto context = dot3::RenderContext::create().value();
    dot3::JobInput job;
    job.kind = dot3::JobInput::Kind::glb;
    job.body = glb;
    job.params = {{"size", "256"}};
    auto doc = dot3::load_job(job).value();
    auto geometry = dot3::prepare_geometry(doc.scene, doc.options.basis, false).value();
    const auto in_process = [&] {
        const auto t0 = Clock::now();
        auto image = dot3::render(*context, doc.scene, doc.options, nullptr, geometry.get());
        auto png = dot3::encode_png(*image);
        if (!png) {
            throw std::runtime_error("in-process render failed");
        }
        return ms_since(t0);
    };

    const unsigned short port = 18500 + unsigned(getpid() % 1000);
    const pid_t server = fork();
    if (server == 0) {
        const int null = open("/dev/null", O_WRONLY);
        dup2(null, 2); // the request log would drown the table
        const std::string listen = "127.0.0.1:" + std::to_string(port);
        execl(argv[1], argv[1], "--listen", listen.c_str(), static_cast<char *>(nullptr));
        _exit(127);
    }
    if (!wait_listening(port)) {
        std::fprintf(stderr, "dot3d did not start\n");
        kill(server, SIGKILL);
        return 1;
    }
    const Reply stored = request(port, http::verb::post, "/v1/assets", body, "model/gltf-binary");
    const std::string id = nlohmann::json::parse(stored.body).value("id", "");
    if (stored.status != 201 || id.empty()) {
        std::fprintf(stderr, "upload: %d %s\n", stored.status, stored.body.c_str());
        kill(server, SIGKILL);
        return 1;
    }
    const std::string get_target = "/v1/assets/" + id + "/render?size=256";
    const std::string post_target = "/v1/render?size=256&asset=" + id;
    const auto timed = [&](http::verb verb, const std::string &target, const std::string &data,
                           const char *type) {
        const auto t0 = Clock::now();
        const Reply r = request(port, verb, target, data, type);
        const double ms = ms_since(t0);
        if (r.status != 200) {
            throw std::runtime_error("status " + std::to_string(r.status) + ": " +
                                     r.body.substr(0, 200));
        }
        return ms;
    };
    // Warm both sides (the scene cache already holds the asset: the upload loaded it).
    in_process();
    timed(http::verb::get, get_target, "", nullptr);
    timed(http::verb::post, "/v1/render?size=256", body, "model/gltf-binary");

    std::vector<double> local, by_get, by_post, by_body;
    for (int i = 0; i < rounds; ++i) {
        local.push_back(in_process());
        by_get.push_back(timed(http::verb::get, get_target, "", nullptr));
        by_post.push_back(timed(http::verb::post, post_target, "", nullptr));
        by_body.push_back(
            timed(http::verb::post, "/v1/render?size=256", body, "model/gltf-binary"));
    }
    kill(server, SIGTERM);
    int status = 0;
    waitpid(server, &status, 0);

    const double base = median(local);
    std::printf(
        "\n| path (256^2, warm) | median ms | ratio to in-process |\n| --- | --- | --- |\n");
    std::printf("| in-process, prepared scene and bases | %.1f | 1.00 |\n", base);
    std::printf("| GET /v1/assets/{id}/render | %.1f | %.2f |\n", median(by_get),
                median(by_get) / base);
    std::printf("| POST /v1/render?asset=ID | %.1f | %.2f |\n", median(by_post),
                median(by_post) / base);
    std::printf("| POST /v1/render with the %.1f MB body (scene cache warm) | %.1f | %.2f |\n",
                double(body.size()) / 1e6, median(by_body), median(by_body) / base);
    std::printf("\nwarm re-render by id / in-process prepared render: %.2f (target <= 1.10)\n",
                median(by_get) / base);
    return 0;
}

int main(int argc, char **argv) {
    // The last catch: an exception that escapes is reported, never a silent std::terminate.
    try {
        return run(argc, argv);
    } catch (const std::exception &e) {
        std::fprintf(stderr, "asset_render_bench: internal error: %s\n", e.what());
    } catch (...) {
        std::fprintf(stderr, "asset_render_bench: internal error\n");
    }
    return 1;
}
