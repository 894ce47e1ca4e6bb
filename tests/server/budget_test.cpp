// The request budget over real HTTP: amplifying inputs (a small body that declares a huge
// expansion) are refused with 413 too_large naming the numbers, quickly and before the memory is
// spent; shared data is referenced and decoded once; a deadline stops running work. Peak memory is
// read from the spawned dot3d's VmHWM, reset between cases through /proc/PID/clear_refs.

#include "http_client.hpp"

#include "gltf_builder.hpp"
#include "meshes.hpp"

#include "dot3/image.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <future>
#include <string>
#include <thread>

namespace {

using dot3::test::http_request;
using dot3::test::HttpResult;
using dot3::test::ServerProcess;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr long kPeakLimitKiB = 256 * 1024; // under 256 MB over the baseline

// Under AddressSanitizer the process's peak holds the allocator's quarantine and shadow memory,
// not the request's: the sanitizer build checks the answers and times, the release build the
// memory too.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kMeasuresMemory = false;
#else
constexpr bool kMeasuresMemory = true;
#endif
long measured(long peak_kib) {
    return kMeasuresMemory ? peak_kib : 0;
}

std::string as_string(const std::vector<std::uint8_t> &v) {
    return {v.begin(), v.end()};
}

std::string error_code(const HttpResult &r) {
    auto j = json::parse(r.body, nullptr, false);
    return j.is_discarded() || !j.contains("error") ? "(no JSON error body)"
                                                    : j["error"]["code"].get<std::string>();
}
std::string error_message(const HttpResult &r) {
    auto j = json::parse(r.body, nullptr, false);
    return j.is_discarded() || !j.contains("error") ? r.body.substr(0, 200)
                                                    : j["error"]["message"].get<std::string>();
}

long status_kib(pid_t pid, const std::string &field) {
    std::ifstream in("/proc/" + std::to_string(pid) + "/status");
    std::string line;
    while (std::getline(in, line)) {
        if (line.rfind(field + ":", 0) == 0) {
            return std::stol(line.substr(field.size() + 1));
        }
    }
    return -1;
}

// Resets the peak (VmHWM) to the current resident size (Linux: "5" > clear_refs).
void reset_peak(pid_t pid) {
    std::ofstream out("/proc/" + std::to_string(pid) + "/clear_refs");
    out << "5";
}

// A GLB of one 3-vertex triangle list with `index_count` one-byte indices and no NORMAL (so
// flat normals would give every triangle its own vertices), placed by `nodes` nodes.
std::vector<std::uint8_t> instanced_index_bomb(std::size_t index_count, int nodes,
                                               bool uvs = false) {
    dot3::test::GltfAsset a;
    a.json = {{"asset", {{"version", "2.0"}}},
              {"buffers", json::array()},
              {"bufferViews", json::array()},
              {"accessors", json::array()}};
    const std::vector<float> positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    const int pos = a.add_accessor(positions, "VEC3", 3);
    std::vector<std::uint8_t> indices(index_count);
    for (std::size_t i = 0; i < index_count; ++i) {
        indices[i] = std::uint8_t(i % 3);
    }
    const int view = a.add_view(indices.data(), indices.size());
    a.json["accessors"].push_back({{"bufferView", view},
                                   {"componentType", 5121},
                                   {"count", index_count},
                                   {"type", "SCALAR"}});
    json attributes = {{"POSITION", pos}};
    if (uvs) {
        attributes["TEXCOORD_0"] = a.add_accessor({0, 0, 1, 0, 0, 1}, "VEC2", 2);
    }
    a.json["meshes"] = {{{"primitives", {{{"attributes", attributes}, {"indices", 1}}}}}};
    json children = json::array();
    for (int i = 0; i < nodes; ++i) {
        a.json["nodes"].push_back({{"mesh", 0}, {"translation", {i * 2.0, 0, 0}}});
        children.push_back(i);
    }
    a.json["scenes"] = {{{"nodes", children}}};
    a.json["scene"] = 0;
    a.finish();
    return a.glb();
}

// A noisy RGB PNG of about `side`^2 * 3 bytes (noise does not compress).
std::vector<std::uint8_t> noise_png(int side, std::uint32_t seed) {
    dot3::Image image;
    image.width = image.height = side;
    image.rgba.resize(std::size_t(side) * side * 4);
    std::uint32_t x = seed;
    for (std::size_t i = 0; i < image.rgba.size(); ++i) {
        x = x * 1664525u + 1013904223u;
        image.rgba[i] = (i % 4 == 3) ? 255 : std::uint8_t(x >> 24);
    }
    return dot3::encode_png(image).value();
}

// A normal-mapped sphere whose material textures are `textures` textures naming images, and
// `images` images all naming the one bufferView that holds `png`.
std::vector<std::uint8_t> shared_image_asset(const std::vector<std::uint8_t> &png, int images,
                                             int textures) {
    auto a = dot3::test::asset_from_mesh(dot3::test::sphere(16, 8));
    const int view = a.add_view(png.data(), png.size());
    for (int i = 0; i < images; ++i) {
        a.json["images"].push_back({{"bufferView", view}, {"mimeType", "image/png"}});
    }
    for (int t = 0; t < textures; ++t) {
        a.json["textures"].push_back({{"source", t % images}});
    }
    // Every texture in one role (a normal map): each material names another of them.
    for (int t = 0; t < textures; ++t) {
        a.json["materials"].push_back({{"normalTexture", {{"index", t}}}});
    }
    a.json["meshes"][0]["primitives"][0]["material"] = textures - 1;
    a.finish();
    return a.glb();
}

class RequestBudget : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        shared_server = new ServerProcess({"--scene-cache-mb", "0"});
        ASSERT_TRUE(shared_server->started()) << shared_server->log();
        ASSERT_TRUE(shared_server->wait_ready()) << shared_server->log();
        // Warm up: the first render compiles shaders and grows the allocator's arenas.
        auto glb = dot3::test::asset_from_mesh(dot3::test::sphere(16, 8)).glb();
        ASSERT_EQ(
            http_request(port(), "POST", "/v1/render?size=512", as_string(glb), "model/gltf-binary")
                .status,
            200);
    }
    static void TearDownTestSuite() {
        delete shared_server;
        shared_server = nullptr;
    }
    static unsigned short port() { return shared_server->port(); }

    // Sends one request and returns it with the peak resident memory it added, in KiB, and the
    // seconds it took.
    struct Measured {
        HttpResult result;
        long peak_kib = 0;
        double seconds = 0;
    };
    static Measured measure(const std::string &target, const std::string &body,
                            const std::string &type) {
        const pid_t pid = shared_server->pid();
        reset_peak(pid);
        const long baseline = status_kib(pid, "VmRSS");
        const auto t0 = Clock::now();
        Measured m;
        m.result = http_request(port(), "POST", target, body, type);
        m.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
        m.peak_kib = status_kib(pid, "VmHWM") - baseline;
        std::printf("%s (%zu bytes): %d, peak +%.1f MiB over %.1f MiB, %.3f s\n", target.c_str(),
                    body.size(), m.result.status, double(m.peak_kib) / 1024,
                    double(baseline) / 1024, m.seconds);
        return m;
    }
    static ServerProcess *shared_server;
};
ServerProcess *RequestBudget::shared_server = nullptr;

TEST_F(RequestBudget, InstancedIndicesWithoutNormalsAreRefusedBeforeExpansion) {
    // 1 MB: 1M indices on 3 vertices; without NORMAL each of the 333,333 triangles gets its own
    // three vertices, once a node (before: 12 nodes took 7 s and 1.9 GB, 200 passed 16 GB).
    for (int nodes : {12, 200}) {
        const auto glb = instanced_index_bomb(1u << 20, nodes);
        ASSERT_LT(glb.size(), 1100000u);
        for (const char *route : {"/v1/render", "/v1/lint"}) {
            const Measured m = measure(route, as_string(glb), "model/gltf-binary");
            EXPECT_EQ(m.result.status, 413)
                << route << " " << nodes << ": " << m.result.body.substr(0, 300);
            EXPECT_EQ(error_code(m.result), "too_large");
            const std::string message = error_message(m.result);
            EXPECT_NE(message.find("over the request memory budget of 256 MiB"), std::string::npos)
                << message;
            EXPECT_NE(message.find("x " + std::to_string(nodes) + " instances"), std::string::npos)
                << message;
            EXPECT_LT(measured(m.peak_kib), kPeakLimitKiB) << route << " " << nodes << " nodes";
            EXPECT_LT(m.seconds, 1.0) << route << " " << nodes << " nodes";
        }
    }
}

TEST_F(RequestBudget, HugeSparseAccessorWithoutDataIsRefused) {
    // 10,000,000 vertices declared by a few hundred bytes: a sparse accessor with no bufferView
    // is all zeros but one element (before: 12 s and 1.9 GB).
    const std::vector<std::uint8_t> data = {0, 0, 0,   0,  0, 0, 128, 63,
                                            0, 0, 128, 63, 0, 0, 128, 63};
    json gltf = {{"asset", {{"version", "2.0"}}},
                 {"buffers",
                  {{{"byteLength", 16},
                    {"uri", "data:application/octet-stream;base64," + dot3::test::base64(data)}}}},
                 {"bufferViews",
                  {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 4}},
                   {{"buffer", 0}, {"byteOffset", 4}, {"byteLength", 12}}}},
                 {"accessors",
                  {{{"componentType", 5126},
                    {"count", 10000000},
                    {"type", "VEC3"},
                    {"min", {0, 0, 0}},
                    {"max", {1, 1, 1}},
                    {"sparse",
                     {{"count", 1},
                      {"indices", {{"bufferView", 0}, {"componentType", 5125}}},
                      {"values", {{"bufferView", 1}}}}}}}},
                 {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}}}}}}},
                 {"nodes", {{{"mesh", 0}}}},
                 {"scenes", {{{"nodes", {0}}}}}};
    const std::string body = gltf.dump();
    ASSERT_LT(body.size(), 1000u);
    for (const char *route : {"/v1/render", "/v1/tangents", "/v1/lint"}) {
        const Measured m = measure(route, body, "model/gltf+json");
        EXPECT_EQ(m.result.status, 413) << route << ": " << m.result.body.substr(0, 300);
        EXPECT_EQ(error_code(m.result), "too_large") << route;
        EXPECT_LT(measured(m.peak_kib), kPeakLimitKiB) << route;
        EXPECT_LT(m.seconds, 1.0) << route;
    }
}

TEST_F(RequestBudget, ImagesNamingOneBufferViewAreReferencedAndDecodedOnce) {
    // 1024 images naming one 1 MiB bufferView and 1024 textures naming them (before: 1.2 GB,
    // the bytes copied once an image).
    const auto png = noise_png(600, 7);
    ASSERT_GT(png.size(), 1000000u);
    const auto glb = shared_image_asset(png, 1024, 1024);
    const Measured m = measure("/v1/render?size=128", as_string(glb), "model/gltf-binary");
    ASSERT_EQ(m.result.status, 200) << m.result.body.substr(0, 300);
    EXPECT_LT(measured(m.peak_kib), kPeakLimitKiB);
}

TEST_F(RequestBudget, TexturesNamingOneLargePngDecodeItOnce) {
    // 8 and 9 textures naming one 4096^2 PNG: decoded once, not 8 times (before: 8 s, and a 413
    // for 9 after all that work).
    const auto png = dot3::test::solid_png(4096, 4096, 128, 128, 255);
    for (int textures : {8, 9}) {
        const auto glb = shared_image_asset(png, 1, textures);
        const Measured m = measure("/v1/render?size=64", as_string(glb), "model/gltf-binary");
        ASSERT_EQ(m.result.status, 200) << textures << ": " << m.result.body.substr(0, 300);
        EXPECT_LT(measured(m.peak_kib), kPeakLimitKiB) << textures << " textures";
        const auto image = dot3::decode_image(
            std::vector<std::uint8_t>(m.result.body.begin(), m.result.body.end()));
        ASSERT_TRUE(image);
        EXPECT_EQ(image->width, 64);
    }
}

TEST_F(RequestBudget, BuffersNamingOneFileAreCountedEachTime) {
    // 512 buffers naming one 0.8 MB multipart file: tinygltf copies each, so together they are
    // 400 MB, over the budget, refused before any copy (before: +400 MB).
    std::vector<std::uint8_t> file(800 * 1024, 0);
    json gltf = {{"asset", {{"version", "2.0"}}}};
    for (int i = 0; i < 512; ++i) {
        gltf["buffers"].push_back({{"byteLength", file.size()}, {"uri", "shared.bin"}});
    }
    const std::string boundary = "dot3budget";
    std::string body =
        "--" + boundary +
        "\r\nContent-Disposition: form-data; name=\"model\"; filename=\"m.gltf\"\r\n"
        "Content-Type: model/gltf+json\r\n\r\n" +
        gltf.dump() + "\r\n--" + boundary +
        "\r\nContent-Disposition: form-data; name=\"file\"; filename=\"shared.bin\"\r\n"
        "Content-Type: application/octet-stream\r\n\r\n" +
        as_string(file) + "\r\n--" + boundary + "--\r\n";
    const Measured m = measure("/v1/render", body, "multipart/form-data; boundary=" + boundary);
    EXPECT_EQ(m.result.status, 413) << m.result.body.substr(0, 300);
    EXPECT_EQ(error_code(m.result), "too_large");
    EXPECT_NE(error_message(m.result).find("512 buffers"), std::string::npos)
        << error_message(m.result);
    EXPECT_LT(measured(m.peak_kib), kPeakLimitKiB);
    EXPECT_LT(m.seconds, 1.0);
}

TEST_F(RequestBudget, TangentsAnswerIsBudgetedAndStaysUnderTheBound) {
    // One node of the 1 MB index list: the answer is about 40 bytes a corner (before: 67 MB
    // answered, and about 5 copies of it held).
    const auto glb = instanced_index_bomb(1u << 20, 1, true);
    const Measured m = measure("/v1/tangents", as_string(glb), "model/gltf-binary");
    std::printf("tangents of 1M corners: status %d, %zu bytes, peak +%ld KiB, %.2f s\n",
                m.result.status, m.result.body.size(), m.peak_kib, m.seconds);
    if (m.result.status == 200) {
        EXPECT_LT(m.result.body.size(), 64u << 20);
    } else {
        EXPECT_EQ(m.result.status, 413) << m.result.body.substr(0, 300);
        EXPECT_LT(m.seconds, 1.0);
    }
    EXPECT_LT(measured(m.peak_kib), kPeakLimitKiB);
}

TEST_F(RequestBudget, LargeFramebufferIsRefusedNamingItsSize) {
    // 4096^2 at msaa 4 holds about 700 MB of framebuffers: over a 256 MiB budget, said up front.
    auto glb = dot3::test::asset_from_mesh(dot3::test::sphere(16, 8)).glb();
    const Measured m = measure("/v1/render?size=4096&msaa=4", as_string(glb), "model/gltf-binary");
    EXPECT_EQ(m.result.status, 413) << m.result.body.substr(0, 300);
    EXPECT_NE(error_message(m.result).find("4096x4096 pixels at msaa 4"), std::string::npos)
        << error_message(m.result);
    EXPECT_LT(measured(m.peak_kib), kPeakLimitKiB);
}

TEST_F(RequestBudget, InputsThatWouldDrawNothingAreErrorsNotBlankImages) {
    const auto sphere = dot3::test::sphere(16, 8);
    const auto document = [&](const json &extra) {
        json doc = {{"mesh",
                     {{"positions", sphere.positions},
                      {"normals", sphere.normals},
                      {"indices", sphere.indices}}},
                    {"output", {{"width", 32}, {"height", 32}}}};
        doc.update(extra);
        return doc.dump();
    };
    // A camera whose position is its target looks nowhere.
    auto same =
        http_request(port(), "POST", "/v1/render",
                     document({{"camera", {{"position", {0, 0, 3}}, {"target", {0, 0, 3}}}}}),
                     "application/json");
    EXPECT_EQ(same.status, 400) << same.body;
    EXPECT_NE(error_message(same).find("position and target are the same point"), std::string::npos)
        << same.body;
    auto query = http_request(port(), "POST", "/v1/render?camera=1,2,3,1,2,3",
                              document(json::object()), "application/json");
    EXPECT_EQ(query.status, 400) << query.body;
    // Coordinates near 1e30 overflow the framing (the bounding sphere's radius squared).
    json far = {
        {"mesh",
         {{"positions", {1e30, 0, 0, -1e30, 1e30, 0, 0, -1e30, 0}}, {"indices", {0, 1, 2}}}}};
    auto huge = http_request(port(), "POST", "/v1/render", far.dump(), "application/json");
    EXPECT_EQ(huge.status, 422) << huge.body;
    EXPECT_NE(error_message(huge).find("nonfinite"), std::string::npos) << huge.body;
    // A node translation of 1e39 is finite in the file, infinite once placed in single precision.
    auto a = dot3::test::asset_from_mesh(sphere);
    a.json["nodes"][0]["translation"] = {1e39, 0, 0};
    auto placed =
        http_request(port(), "POST", "/v1/render", as_string(a.glb()), "model/gltf-binary");
    EXPECT_EQ(placed.status, 422) << placed.body;
    EXPECT_NE(error_message(placed).find("is not finite once nodes[0]'s transform places it"),
              std::string::npos)
        << placed.body;
}

TEST_F(RequestBudget, BadPercentEscapesAreMalformedNotPassedThrough) {
    const std::string glb = as_string(dot3::test::asset_from_mesh(dot3::test::sphere(8, 4)).glb());
    auto r = http_request(port(), "POST", "/v1/render?size=%zz", glb, "model/gltf-binary");
    EXPECT_EQ(r.status, 400) << r.body;
    EXPECT_EQ(error_code(r), "malformed");
    EXPECT_EQ(
        http_request(port(), "POST", "/v1/render?size=%36%34", glb, "model/gltf-binary").status,
        200);
}

TEST(RequestDeadline, StopsRunningWorkAndFreesTheWorker) {
    // Eight distinct 4096^2 images (the 512 MiB of decoded images a request may have) take
    // seconds to decode, mip and upload; with a 1.5 s deadline the request stops within a small
    // margin of it and the only worker is free for the next request, which arrived 1 s later and
    // still has time left (before: the worker was held for the whole render, and the next request
    // timed out waiting for it). Each step that cannot stop part-way (one band of rows decoded,
    // 64 rows of a mip level, one GL allocation of a 64 MiB level) stays well under the margin.
    ServerProcess server(
        {"--render-deadline", "1500", "--request-memory-mb", "8192", "--scene-cache-mb", "0"});
    ASSERT_TRUE(server.started()) << server.log();
    ASSERT_TRUE(server.wait_ready()) << server.log();
    auto a = dot3::test::asset_from_mesh(dot3::test::sphere(16, 8));
    std::vector<int> textures;
    textures.reserve(8);
    for (int i = 0; i < 8; ++i) {
        textures.push_back(
            a.add_texture(dot3::test::solid_png(4096, 4096, std::uint8_t(100 + i), 128, 255)));
    }
    const auto texture = [&](std::size_t i) {
        return json{{"index", textures[std::min(i, textures.size() - 1)]}};
    };
    json &primitives = a.json["meshes"][0]["primitives"];
    const json primitive = primitives[0];
    a.json["materials"] = json::array();
    for (std::size_t m = 0; m < 3; ++m) {
        a.json["materials"].push_back({{"normalTexture", texture(3 * m)},
                                       {"pbrMetallicRoughness",
                                        {{"baseColorTexture", texture(3 * m + 1)},
                                         {"metallicRoughnessTexture", texture(3 * m + 2)}}}});
        json p = primitive;
        p["material"] = m;
        if (m == 0) {
            primitives[0] = p;
        } else {
            primitives.push_back(p);
        }
    }
    const std::string slow = as_string(a.glb());
    const std::string tiny = as_string(dot3::test::asset_from_mesh(dot3::test::sphere(8, 4)).glb());

    const auto t0 = Clock::now();
    auto first = std::async(std::launch::async, [&] {
        auto r =
            http_request(server.port(), "POST", "/v1/render?size=64", slow, "model/gltf-binary");
        return std::make_pair(r, std::chrono::duration<double>(Clock::now() - t0).count());
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(1000));
    const auto t1 = Clock::now();
    // dot3 shading: the first pbr render of a process prefilters the neutral environment, which
    // under the sanitizers alone can take longer than this deadline; this test is about the
    // worker being free again.
    const HttpResult second = http_request(server.port(), "POST", "/v1/render?size=64&shading=dot3",
                                           tiny, "model/gltf-binary");
    const double second_seconds = std::chrono::duration<double>(Clock::now() - t1).count();
    const auto [r, first_seconds] = first.get();
    if (r.status == 200 && first_seconds < 1.5) {
        // The whole job (3.6-5.7 s on the 2-core development VM) fit inside the deadline: this
        // machine is too fast for the test to see a stop. A 200 after the deadline still fails.
        GTEST_SKIP() << "the slow job finished in " << first_seconds << " s, inside the deadline";
    }
    EXPECT_EQ(r.status, 503) << r.body.substr(0, 300);
    EXPECT_EQ(error_code(r), "render_deadline");
    // The deadline bounds the whole job: answered within a margin of it, not after the render.
    // (The margin allows for a loaded machine and the sanitizer build: one band of rows or one mip
    // level is the most that runs past the deadline.)
    EXPECT_LT(first_seconds, 1.5 + 1.0) << error_message(r);
    std::printf("deadline 1.5 s: answered after %.2f s (%s); the next request took %.2f s\n",
                first_seconds, error_message(r).c_str(), second_seconds);
    EXPECT_EQ(second.status, 200) << second.body.substr(0, 300);
    EXPECT_LT(second_seconds, 3.0);
}

} // namespace
