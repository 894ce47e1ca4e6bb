// dot3d's API over real HTTP on loopback: every endpoint and kind of body, errors, ETag, auth,
// overload, slow clients, shutdown, and byte-identity with the in-process CLI.

#include "http_client.hpp"

#include "dot3/image.hpp"
#include "dot3/tangents.hpp"

#include "exr_writer.hpp"
#include "gltf_builder.hpp"
#include "hdr_writer.hpp"
#include "meshes.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/read.hpp>
#include <boost/asio/write.hpp>

#include <csignal>
#include <cstdio>
#include <fstream>
#include <thread>

namespace {

using dot3::test::http_request;
using dot3::test::HttpResult;
using dot3::test::ServerProcess;
using nlohmann::json;

// A small normal-mapped scene document.
std::string scene_document(int size = 64) {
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
    return doc.dump();
}

dot3::test::GltfAsset textured_asset() {
    auto a = dot3::test::asset_from_mesh(dot3::test::sphere(16, 8));
    const int tex = a.add_texture(dot3::test::solid_png(8, 8, 128, 160, 230));
    a.json["materials"] = {{{"normalTexture", {{"index", tex}}}}};
    a.json["meshes"][0]["primitives"][0]["material"] = 0;
    return a;
}

std::string as_string(const std::vector<std::uint8_t> &v) {
    return {v.begin(), v.end()};
}

void expect_png(const HttpResult &r, int w, int h) {
    ASSERT_EQ(r.status, 200) << r.body.substr(0, 300) << r.error;
    EXPECT_EQ(r.headers.at("content-type"), "image/png");
    auto image = dot3::decode_image(std::vector<std::uint8_t>(r.body.begin(), r.body.end()));
    ASSERT_TRUE(image) << image.error().message;
    EXPECT_EQ(image->width, w);
    EXPECT_EQ(image->height, h);
}

std::string error_code(const HttpResult &r) {
    auto j = json::parse(r.body, nullptr, false);
    return j.is_discarded() || !j.contains("error") ? "(no JSON error body)"
                                                    : j["error"]["code"].get<std::string>();
}

class Api : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        shared_server = new ServerProcess({"--queue", "64"});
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
ServerProcess *Api::shared_server = nullptr;

TEST_F(Api, RenderSceneDocument) {
    expect_png(http_request(port(), "POST", "/v1/render", scene_document(), "application/json"), 64,
               64);
}

TEST_F(Api, RenderGlbWithQueryParameters) {
    auto glb = textured_asset().glb();
    auto r = http_request(port(), "POST",
                          "/v1/render?size=96&yaw=30&pitch=10&view=handedness&background=102030",
                          as_string(glb), "model/gltf-binary");
    expect_png(r, 96, 96);
    auto r2 = http_request(port(), "POST",
                           "/v1/render?width=80&height=40&msaa=1&fov=30&light=0,0,-1&basis=seed",
                           as_string(glb), "model/gltf-binary");
    expect_png(r2, 80, 40);
}

TEST_F(Api, RenderGltfWithDataUris) {
    expect_png(http_request(port(), "POST", "/v1/render?size=48",
                            textured_asset().gltf_with_data_uri(), "model/gltf+json"),
               48, 48);
}

TEST_F(Api, RenderMultipartGltfWithItsFiles) {
    auto a = textured_asset();
    a.finish();
    json j = a.json;
    j["buffers"][0]["uri"] = "mesh%20data.bin";
    const std::string boundary = "XyZ123";
    std::string body =
        "--" + boundary +
        "\r\nContent-Disposition: form-data; name=\"scene\"\r\nContent-Type: "
        "application/json\r\n\r\n" +
        std::string(R"({"output": {"width": 40, "height": 30}, "material": {"shininess": 8}})") +
        "\r\n";
    body += "--" + boundary +
            "\r\nContent-Disposition: form-data; name=\"model\"; "
            "filename=\"m.gltf\"\r\nContent-Type: model/gltf+json\r\n\r\n" +
            j.dump() + "\r\n";
    body +=
        "--" + boundary +
        "\r\nContent-Disposition: form-data; name=\"file\"; filename=\"mesh data.bin\"\r\n\r\n" +
        as_string(a.bin) + "\r\n--" + boundary + "--\r\n";
    expect_png(http_request(port(), "POST", "/v1/render", body,
                            "multipart/form-data; boundary=" + boundary),
               40, 30);
    // Without the file part the missing file is named.
    std::string missing =
        body.substr(
            0, body.find("--" + boundary + "\r\nContent-Disposition: form-data; name=\"file\"")) +
        "--" + boundary + "--\r\n";
    auto r = http_request(port(), "POST", "/v1/render", missing,
                          "multipart/form-data; boundary=" + boundary);
    EXPECT_EQ(r.status, 422);
    EXPECT_EQ(error_code(r), "missing_file");
    // A file name that is not UTF-8 cannot be stored or named in JSON: 400, on every way in (it
    // aborted dot3d from the asset store's worker before).
    std::string latin1 = body;
    const std::string named = "filename=\"mesh data.bin\"";
    latin1.replace(latin1.find(named), named.size(), "filename=\"mesh\xff.bin\"");
    for (const char *target : {"/v1/render", "/v1/assets"}) {
        r = http_request(port(), "POST", target, latin1,
                         "multipart/form-data; boundary=" + boundary);
        EXPECT_EQ(r.status, 400) << target;
        EXPECT_EQ(error_code(r), "malformed") << target;
        EXPECT_NE(r.body.find("has a filename that is not UTF-8"), std::string::npos) << r.body;
    }
}

// glTF input defaults to pbr, the scene document to dot3 (docs/shading.md), on every way in; an
// explicit shading wins.
TEST_F(Api, GltfDefaultsToPbrAndTheSceneDocumentToDot3) {
    auto a = dot3::test::asset_from_mesh(dot3::test::sphere(24, 12));
    a.json["materials"] = {{{"pbrMetallicRoughness",
                             {{"baseColorFactor", {0.5, 0.5, 0.5, 1}},
                              {"metallicFactor", 1},
                              {"roughnessFactor", 0.5}}}}};
    a.json["meshes"][0]["primitives"][0]["material"] = 0;
    a.finish();
    const std::string glb = as_string(a.glb());
    const auto render = [&](const std::string &query, const std::string &body,
                            const std::string &type) {
        auto r = http_request(port(), "POST", "/v1/render?size=32" + query, body, type);
        expect_png(r, 32, 32);
        return r.body;
    };
    const std::string bare = render("", glb, "model/gltf-binary");
    const std::string pbr = render("&shading=pbr", glb, "model/gltf-binary");
    const std::string dot3 = render("&shading=dot3", glb, "model/gltf-binary");
    EXPECT_EQ(bare, pbr) << "a bare GLB is shaded pbr";
    EXPECT_NE(bare, dot3);
    EXPECT_EQ(render("", a.gltf_with_data_uri(), "model/gltf+json"), pbr) << "a bare glTF JSON";
    // A scene document, with its glTF inline, stays dot3 unless it says pbr.
    const std::string uri = "data:model/gltf-binary;base64," + dot3::test::base64(a.glb());
    EXPECT_EQ(render("", json{{"gltf", uri}}.dump(), "application/json"), dot3);
    EXPECT_EQ(render("", json{{"gltf", uri}, {"shading", "pbr"}}.dump(), "application/json"), pbr);
    EXPECT_EQ(render("&shading=pbr", json{{"gltf", uri}}.dump(), "application/json"), pbr);
    // Multipart: a model alone is a bare model (pbr); with a scene part it is the document's
    // (dot3), so the document renders the same with its glTF inline or apart.
    const std::string boundary = "b0undary";
    const auto part = [&](const std::string &name, const std::string &type,
                          const std::string &bytes) {
        return "--" + boundary + "\r\nContent-Disposition: form-data; name=\"" + name +
               "\"; filename=\"" + name + "\"\r\nContent-Type: " + type + "\r\n\r\n" + bytes +
               "\r\n";
    };
    const std::string multipart = "multipart/form-data; boundary=" + boundary;
    const std::string model = part("model", "model/gltf-binary", glb);
    EXPECT_EQ(render("", model + "--" + boundary + "--\r\n", multipart), pbr);
    const std::string with_scene = part("scene", "application/json", "{}") + model;
    EXPECT_EQ(render("", with_scene + "--" + boundary + "--\r\n", multipart), dot3);
    EXPECT_EQ(render("&shading=pbr", with_scene + "--" + boundary + "--\r\n", multipart), pbr);
}

std::string multipart_with_environment(const std::string &boundary, const std::string &scene,
                                       const std::vector<std::uint8_t> &hdr) {
    return "--" + boundary +
           "\r\nContent-Disposition: form-data; name=\"scene\"\r\nContent-Type: "
           "application/json\r\n\r\n" +
           scene + "\r\n--" + boundary +
           "\r\nContent-Disposition: form-data; name=\"environment\"; "
           "filename=\"e.hdr\"\r\nContent-Type: image/vnd.radiance\r\n\r\n" +
           as_string(hdr) + "\r\n--" + boundary + "--\r\n";
}

TEST_F(Api, RenderMultipartWithAnEnvironmentPart) {
    const float red[3] = {0.8f, 0, 0}, blue[3] = {0, 0, 0.8f};
    const std::string boundary = "EnV42";
    for (const bool red_above : {true, false}) {
        const auto hdr = red_above ? dot3::test::two_tone_hdr(128, red, blue)
                                   : dot3::test::two_tone_hdr(128, blue, red);
        auto r = http_request(
            port(), "POST", "/v1/render",
            multipart_with_environment(boundary, dot3::test::mirror_sphere_document(), hdr),
            "multipart/form-data; boundary=" + boundary);
        ASSERT_EQ(r.status, 200) << r.body.substr(0, 300);
        auto image = dot3::decode_image(std::vector<std::uint8_t>(r.body.begin(), r.body.end()));
        ASSERT_TRUE(image) << image.error().message;
        // The sphere's upper quarter reflects the upper half, its lower quarter the lower half
        // (0.8 linear is sRGB 231, within 30 codes).
        const std::uint8_t *top = image->at(32, 18), *bottom = image->at(32, 46);
        const int up = red_above ? 0 : 2, down = red_above ? 2 : 0;
        EXPECT_NEAR(top[up], 231, 30) << red_above;
        EXPECT_LT(top[down], 30) << red_above;
        EXPECT_NEAR(bottom[down], 231, 30) << red_above;
        EXPECT_LT(bottom[up], 30) << red_above;
    }
    // A truncated .hdr is 400 malformed, an oversized one 413 too_large, both naming it.
    auto hdr = dot3::test::two_tone_hdr(128, red, blue);
    hdr.resize(hdr.size() - 20);
    auto r = http_request(
        port(), "POST", "/v1/render",
        multipart_with_environment(boundary, dot3::test::mirror_sphere_document(), hdr),
        "multipart/form-data; boundary=" + boundary);
    EXPECT_EQ(r.status, 400);
    EXPECT_EQ(error_code(r), "malformed");
    EXPECT_NE(r.body.find("environment"), std::string::npos) << r.body;
    const std::string huge = "#?RADIANCE\n\n-Y 20000 +X 40000\n";
    r = http_request(
        port(), "POST", "/v1/render",
        multipart_with_environment(boundary, dot3::test::mirror_sphere_document(),
                                   std::vector<std::uint8_t>(huge.begin(), huge.end())),
        "multipart/form-data; boundary=" + boundary);
    EXPECT_EQ(r.status, 413);
    EXPECT_EQ(error_code(r), "too_large");
    // The same environment in the document, as a data URI.
    json doc = json::parse(dot3::test::mirror_sphere_document());
    doc["environment"] = "data:image/vnd.radiance;base64," +
                         dot3::test::base64(dot3::test::two_tone_hdr(128, blue, red));
    r = http_request(port(), "POST", "/v1/render", doc.dump(), "application/json");
    ASSERT_EQ(r.status, 200) << r.body.substr(0, 300);
    auto image = dot3::decode_image(std::vector<std::uint8_t>(r.body.begin(), r.body.end()));
    ASSERT_TRUE(image);
    EXPECT_NEAR(image->at(32, 18)[2], 231, 30);
    EXPECT_NEAR(image->at(32, 46)[0], 231, 30);
}

TEST_F(Api, RenderMultipartWithAnExrEnvironmentPart) {
    // The same two-tone environment as .hdr and as .exr (HALF: 0.8 is 0.7998 there, RGBE's
    // 0.7969, 0.4% apart) gives the same mirror sphere: within half a code a channel on average
    // and 6 codes at worst (where the two prefiltered colours meet).
    const float red[3] = {0.8f, 0, 0}, blue[3] = {0, 0, 0.8f};
    const std::string boundary = "ExR42";
    std::vector<dot3::Image> images;
    for (const auto &file :
         {dot3::test::two_tone_hdr(128, red, blue), dot3::test::two_tone_exr(128, red, blue)}) {
        auto r = http_request(
            port(), "POST", "/v1/render",
            multipart_with_environment(boundary, dot3::test::mirror_sphere_document(), file),
            "multipart/form-data; boundary=" + boundary);
        ASSERT_EQ(r.status, 200) << r.body.substr(0, 300);
        auto image = dot3::decode_image(std::vector<std::uint8_t>(r.body.begin(), r.body.end()));
        ASSERT_TRUE(image) << image.error().message;
        images.push_back(std::move(*image));
    }
    ASSERT_EQ(images[0].rgba.size(), images[1].rgba.size());
    int worst = 0;
    double sum = 0;
    for (std::size_t i = 0; i < images[0].rgba.size(); ++i) {
        const int d = std::abs(int(images[0].rgba[i]) - int(images[1].rgba[i]));
        worst = std::max(worst, d);
        sum += d;
    }
    EXPECT_LE(sum / double(images[0].rgba.size()), 0.5);
    EXPECT_LE(worst, 6);
    EXPECT_NEAR(images[1].at(32, 18)[0], 231, 30); // red above, as the .hdr
    EXPECT_NEAR(images[1].at(32, 46)[2], 231, 30);
    // A truncated .exr is 400 malformed, a deep one 415 unsupported_format, both naming it.
    auto exr = dot3::test::two_tone_exr(128, red, blue);
    exr.resize(exr.size() - 20);
    auto r = http_request(
        port(), "POST", "/v1/render",
        multipart_with_environment(boundary, dot3::test::mirror_sphere_document(), exr),
        "multipart/form-data; boundary=" + boundary);
    EXPECT_EQ(r.status, 400);
    EXPECT_EQ(error_code(r), "malformed");
    EXPECT_NE(r.body.find("environment (.exr)"), std::string::npos) << r.body;
    r = http_request(port(), "POST", "/v1/render",
                     multipart_with_environment(boundary, dot3::test::mirror_sphere_document(),
                                                dot3::test::write_deep_exr()),
                     "multipart/form-data; boundary=" + boundary);
    EXPECT_EQ(r.status, 415);
    EXPECT_EQ(error_code(r), "unsupported_format");
    EXPECT_NE(r.body.find("deep"), std::string::npos) << r.body;
}

TEST_F(Api, TangentsReturnsGlbWithTangents) {
    auto r = http_request(port(), "POST", "/v1/tangents", as_string(textured_asset().glb()),
                          "model/gltf-binary");
    ASSERT_EQ(r.status, 200) << r.body;
    EXPECT_EQ(r.headers["content-type"], "model/gltf-binary");
    ASSERT_GT(r.body.size(), 20u);
    EXPECT_EQ(r.body.substr(0, 4), "glTF");
    EXPECT_NE(r.body.find("\"TANGENT\""), std::string::npos);
    auto seed = http_request(port(), "POST", "/v1/tangents?basis=seed",
                             as_string(textured_asset().glb()), "model/gltf-binary");
    EXPECT_EQ(seed.status, 200);
    auto bad = http_request(port(), "POST", "/v1/tangents?size=4",
                            as_string(textured_asset().glb()), "model/gltf-binary");
    EXPECT_EQ(bad.status, 400);
    // A scene document: its mesh as a glTF primitive with TANGENT, the library's bytes, and the
    // notes say what the GLB leaves out; a bad one is the render's error.
    const json quad = {{"mesh",
                        {{"positions", {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}},
                         {"uvs", {0, 1, 1, 1, 1, 0, 0, 0}},
                         {"indices", {0, 1, 2, 0, 2, 3}}}},
                       {"lights", json::array()}};
    auto doc = http_request(port(), "POST", "/v1/tangents", quad.dump(), "application/json");
    ASSERT_EQ(doc.status, 200) << doc.body;
    EXPECT_EQ(doc.headers["content-type"], "model/gltf-binary");
    auto library = dot3::add_tangents_to_document(quad.dump());
    ASSERT_TRUE(library);
    EXPECT_EQ(doc.body, as_string(*library));
    EXPECT_NE(doc.headers["x-dot3-notes"].find("$.lights: how to render"), std::string::npos)
        << doc.headers["x-dot3-notes"];
    json broken = quad;
    broken["mesh"]["indices"] = {0, 1, 7};
    auto refused = http_request(port(), "POST", "/v1/tangents", broken.dump(), "application/json");
    EXPECT_EQ(refused.status, 422);
    EXPECT_NE(refused.body.find("$.mesh.indices[2]"), std::string::npos) << refused.body;
}

TEST_F(Api, LintReturnsTheReport) {
    dot3::test::TestMesh m = dot3::test::plane(2, [](float x, float y, float &u, float &v) {
        u = std::fabs(x);
        v = (1 - y) / 2;
    });
    auto r = http_request(port(), "POST", "/v1/lint",
                          as_string(dot3::test::asset_from_mesh(m).glb()), "model/gltf-binary");
    ASSERT_EQ(r.status, 200) << r.body;
    auto j = json::parse(r.body);
    EXPECT_TRUE(j["ok"].get<bool>());
    bool mirrored = false;
    for (const auto &i : j["issues"]) {
        mirrored = mirrored || i["code"] == "uv_mirrored";
    }
    EXPECT_TRUE(mirrored) << r.body;
    EXPECT_EQ(j["summary"]["errors"], 0);
}

TEST_F(Api, AsyncJobLifecycle) {
    auto r = http_request(port(), "POST", "/v1/jobs?size=32", scene_document(), "application/json");
    ASSERT_EQ(r.status, 202) << r.body;
    auto j = json::parse(r.body);
    const std::string id = j["id"];
    EXPECT_EQ(r.headers["location"], "/v1/jobs/" + id);
    std::string status;
    for (int i = 0; i < 400 && status != "done" && status != "failed"; ++i) {
        status = json::parse(http_request(port(), "GET", "/v1/jobs/" + id).body)["status"];
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_EQ(status, "done");
    expect_png(http_request(port(), "GET", "/v1/jobs/" + id + "/result"), 32, 32);
    EXPECT_EQ(http_request(port(), "DELETE", "/v1/jobs/" + id).status, 200);
    EXPECT_EQ(http_request(port(), "GET", "/v1/jobs/" + id).status, 404);
    EXPECT_EQ(http_request(port(), "GET", "/v1/jobs/nope").status, 404);
    // A failing job reports its error.
    auto bad = http_request(port(), "POST", "/v1/jobs",
                            R"({"mesh": {"positions": [0,0,0, 1,0,0, 0,1,0], "indices": [0,1,9]}})",
                            "application/json");
    ASSERT_EQ(bad.status, 202);
    const std::string bad_id = json::parse(bad.body)["id"];
    json st;
    for (int i = 0; i < 400; ++i) {
        st = json::parse(http_request(port(), "GET", "/v1/jobs/" + bad_id).body);
        if (st["status"] == "failed")
            break;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    EXPECT_EQ(st["status"], "failed");
    EXPECT_EQ(st["error"]["code"], "unusable");
}

TEST_F(Api, EtagAndIfNoneMatch) {
    const std::string doc = scene_document(32);
    auto a = http_request(port(), "POST", "/v1/render", doc, "application/json");
    ASSERT_EQ(a.status, 200);
    const std::string etag = a.headers["etag"];
    ASSERT_FALSE(etag.empty());
    auto b = http_request(port(), "POST", "/v1/render", doc, "application/json",
                          {{"If-None-Match", etag}});
    EXPECT_EQ(b.status, 304);
    EXPECT_TRUE(b.body.empty());
    auto c = http_request(port(), "POST", "/v1/render?yaw=10", doc, "application/json",
                          {{"If-None-Match", etag}});
    EXPECT_EQ(c.status, 200);
    EXPECT_NE(c.headers["etag"], etag);
}

TEST_F(Api, RequestIdIsEchoedOrMade) {
    auto a = http_request(port(), "GET", "/healthz", "", "", {{"X-Request-Id", "abc-123"}});
    EXPECT_EQ(a.headers["x-request-id"], "abc-123");
    auto b = http_request(port(), "GET", "/healthz");
    EXPECT_EQ(b.headers["x-request-id"].size(), 16u);
}

TEST_F(Api, MetricsAreExposed) {
    http_request(port(), "POST", "/v1/render", scene_document(16), "application/json");
    auto r = http_request(port(), "GET", "/metrics");
    ASSERT_EQ(r.status, 200);
    EXPECT_NE(r.body.find("dot3_requests_total{route=\"/v1/render\",status=\"200\"}"),
              std::string::npos);
    EXPECT_NE(r.body.find("dot3_request_duration_seconds_bucket{route=\"/v1/render\""),
              std::string::npos);
    for (const char *stage : {"decode", "basis", "render", "encode"}) {
        EXPECT_NE(
            r.body.find(std::string("dot3_stage_duration_seconds_count{stage=\"") + stage + "\"}"),
            std::string::npos)
            << stage;
    }
    EXPECT_NE(r.body.find("dot3_queue_depth "), std::string::npos);
    EXPECT_NE(r.body.find("dot3_in_flight "), std::string::npos);
}

TEST_F(Api, OpenApiListsExactlyTheRoutes) {
    auto r = http_request(port(), "GET", "/openapi.json");
    ASSERT_EQ(r.status, 200);
    auto doc = json::parse(r.body);
    EXPECT_EQ(doc["openapi"].get<std::string>().substr(0, 2), "3.");
    std::set<std::string> documented;
    for (const auto &[path, item] : doc["paths"].items()) {
        for (const auto &[method, op] : item.items()) {
            documented.insert(method + " " + path);
        }
    }
    const std::set<std::string> served = {"post /v1/render",
                                          "post /v1/tangents",
                                          "post /v1/lint",
                                          "post /v1/jobs",
                                          "get /v1/jobs/{id}",
                                          "delete /v1/jobs/{id}",
                                          "get /v1/jobs/{id}/result",
                                          "get /healthz",
                                          "get /readyz",
                                          "get /metrics",
                                          "get /openapi.json",
                                          "get /",
                                          "get /static/{file}",
                                          "get /v1/samples",
                                          "get /v1/samples/{name}",
                                          "post /v1/assets",
                                          "get /v1/assets/{id}",
                                          "put /v1/assets/{id}",
                                          "delete /v1/assets/{id}",
                                          "get /v1/assets/{id}/render"};
    EXPECT_EQ(documented, served);
    // And every documented route answers something other than 404 for its method.
    for (const auto &route : served) {
        const auto space = route.find(' ');
        std::string method = route.substr(0, space), path = route.substr(space + 1);
        std::transform(method.begin(), method.end(), method.begin(), ::toupper);
        const bool job = path.find('{') != std::string::npos;
        if (job) {
            continue; // ids are checked in AsyncJobLifecycle, files and samples in PreviewPage
        }
        auto res = http_request(port(), method, path, method == "POST" ? scene_document(8) : "",
                                method == "POST" ? "application/json" : "");
        EXPECT_NE(res.status, 404) << route;
        EXPECT_NE(res.status, 405) << route;
    }
}

struct Hostile {
    const char *name;
    std::string body;
    const char *content_type;
    int status;
    const char *code;
};

std::vector<Hostile> hostile_inputs() {
    std::vector<Hostile> out;
    auto quad = [] { return dot3::test::asset_from_mesh(dot3::test::plane(1)); };
    for (const char *uri :
         {"/etc/passwd", "../../etc/passwd", "file:///etc/passwd", "http://127.0.0.1:1/x.bin"}) {
        auto a = quad();
        a.finish();
        a.json["buffers"][0]["uri"] = uri;
        out.push_back({uri, a.json.dump(), "model/gltf+json", 422, "forbidden_uri"});
    }
    {
        auto a = quad();
        a.finish();
        a.json["bufferViews"][0]["byteLength"] = a.bin.size() + 4;
        out.push_back(
            {"view past buffer", as_string(a.glb()), "model/gltf-binary", 422, "unusable"});
    }
    {
        dot3::test::TestMesh m = dot3::test::plane(1);
        m.indices[1] = 1000;
        out.push_back({"index out of range", as_string(dot3::test::asset_from_mesh(m).glb()),
                       "model/gltf-binary", 422, "unusable"});
    }
    {
        auto a = quad();
        a.json["nodes"] = {{{"mesh", 0}, {"children", {1}}}, {{"children", {0}}}};
        out.push_back({"cyclic nodes", as_string(a.glb()), "model/gltf-binary", 422, "unusable"});
    }
    {
        auto glb = quad().glb();
        glb.resize(glb.size() - 7);
        out.push_back({"truncated glb", as_string(glb), "model/gltf-binary", 400, "malformed"});
    }
    out.push_back({"deep document",
                   "{\"mesh\":" + std::string(100000, '[') + std::string(100000, ']') + "}",
                   "application/json", 413, "too_large"});
    out.push_back({"unknown key",
                   R"({"mesh": {"positions": [0,0,0, 1,0,0, 0,1,0]}, "shiny": true})",
                   "application/json", 400, "invalid_scene"});
    out.push_back({"wrong type",
                   R"({"mesh": {"positions": [0,0,0, 1,0,0, 0,1,0]}, "output": {"msaa": "four"}})",
                   "application/json", 400, "invalid_scene"});
    out.push_back({"not json", "{{{", "application/json", 400, "malformed"});
    out.push_back({"text/plain", "hello", "text/plain", 415, "unsupported_format"});
    {
        std::vector<std::uint8_t> png = dot3::test::solid_png(4, 4, 1, 2, 3);
        for (int i = 0; i < 4; ++i) {
            png[16 + i] = std::uint8_t(100000u >> (24 - 8 * i));
            png[20 + i] = std::uint8_t(100000u >> (24 - 8 * i));
        }
        json doc = {
            {"mesh", {{"positions", {0, 0, 0, 1, 0, 0, 0, 1, 0}}, {"uvs", {0, 0, 1, 0, 0, 1}}}},
            {"textures", {{"normal", "data:image/png;base64," + dot3::test::base64(png)}}}};
        out.push_back({"huge png header", doc.dump(), "application/json", 413, "too_large"});
    }
    out.push_back(
        {"normal map without uvs",
         json({{"mesh", {{"positions", {0, 0, 0, 1, 0, 0, 0, 1, 0}}}},
               {"textures",
                {{"normal", "data:image/png;base64," +
                                dot3::test::base64(dot3::test::solid_png(2, 2, 128, 128, 255))}}}})
             .dump(),
         "application/json", 422, "unusable"});
    return out;
}

TEST_F(Api, HostileInputsGetTheir4xxAndTheServerStaysHealthy) {
    for (const Hostile &h : hostile_inputs()) {
        auto r = http_request(port(), "POST", "/v1/render", h.body, h.content_type);
        EXPECT_EQ(r.status, h.status) << h.name << ": " << r.body.substr(0, 200) << r.error;
        EXPECT_EQ(error_code(r), h.code) << h.name;
        EXPECT_EQ(r.headers["content-type"], "application/json") << h.name;
    }
    EXPECT_EQ(http_request(port(), "GET", "/readyz").status, 200);
    expect_png(http_request(port(), "POST", "/v1/render", scene_document(16), "application/json"),
               16, 16);
}

TEST_F(Api, AssetCameraPastTheAssetsCamerasIs422Unusable) {
    // A model with no camera: camera=asset (query) and "camera": "asset:2" (document) name none.
    const std::string glb = as_string(dot3::test::asset_from_mesh(dot3::test::plane(1)).glb());
    auto r =
        http_request(port(), "POST", "/v1/render?size=16&camera=asset", glb, "model/gltf-binary");
    EXPECT_EQ(r.status, 422) << r.body;
    EXPECT_EQ(error_code(r), "unusable");
    EXPECT_NE(r.body.find("the asset has 0 cameras"), std::string::npos) << r.body;
    const json doc = {{"mesh", {{"positions", {0, 0, 0, 1, 0, 0, 0, 1, 0}}}},
                      {"camera", "asset:2"}};
    r = http_request(port(), "POST", "/v1/render?size=16", doc.dump(), "application/json");
    EXPECT_EQ(r.status, 422) << r.body;
    EXPECT_EQ(error_code(r), "unusable");
    // Not a camera at all: 400.
    r = http_request(port(), "POST", "/v1/render?size=16&camera=asset:x", glb, "model/gltf-binary");
    EXPECT_EQ(r.status, 400) << r.body;
    EXPECT_EQ(error_code(r), "invalid_argument");
}

TEST_F(Api, UnknownRoutesAndMethods) {
    EXPECT_EQ(http_request(port(), "GET", "/v1/render").status, 405);
    EXPECT_EQ(http_request(port(), "GET", "/v1/nothing").status, 404);
    EXPECT_EQ(
        http_request(port(), "POST", "/v1/render?frame=4", scene_document(8), "application/json")
            .status,
        400);
    EXPECT_EQ(
        http_request(port(), "POST", "/v1/render?frames=0", scene_document(8), "application/json")
            .status,
        400);
}

TEST_F(Api, SixteenParallelRendersAreAllCorrectAndIdenticalToTheCli) {
    const std::string doc = scene_document(64);
    // The CLI's in-process render of the same document.
    char path[] = "/tmp/dot3-api-XXXXXX";
    close(mkstemp(path));
    const std::string json_path = std::string(path) + ".json",
                      png_path = std::string(path) + ".png";
    std::ofstream(json_path) << doc;
    ASSERT_EQ(
        std::system((std::string(DOT3_BIN) + " render " + json_path + " -o " + png_path).c_str()),
        0);
    std::ifstream in(png_path, std::ios::binary);
    const std::string cli((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::vector<HttpResult> results(16);
    std::vector<std::thread> threads;
    threads.reserve(16);
    for (int i = 0; i < 16; ++i) {
        threads.emplace_back([&, i] {
            results[std::size_t(i)] =
                http_request(port(), "POST", "/v1/render", doc, "application/json");
        });
    }
    for (auto &t : threads) {
        t.join();
    }
    for (const auto &r : results) {
        ASSERT_EQ(r.status, 200) << r.body << r.error;
        EXPECT_EQ(r.body, cli);
    }
    std::remove(json_path.c_str());
    std::remove(png_path.c_str());
    std::remove(path);
}

TEST(ApiLimits, QueueOverflowIs429WithRetryAfter) {
    ServerProcess server({"--queue", "0", "--workers", "1"});
    ASSERT_TRUE(server.started() && server.wait_ready()) << server.log();
    const std::string big = scene_document(1024);
    std::vector<HttpResult> results(6);
    std::vector<std::thread> threads;
    for (std::size_t i = 0; i < results.size(); ++i) {
        threads.emplace_back([&, i] {
            results[i] = http_request(server.port(), "POST", "/v1/render", big, "application/json");
        });
    }
    for (auto &t : threads) {
        t.join();
    }
    int ok = 0, limited = 0;
    for (const auto &r : results) {
        if (r.status == 200)
            ++ok;
        if (r.status == 429) {
            ++limited;
            EXPECT_EQ(r.headers.at("retry-after"), "1");
            EXPECT_EQ(error_code(r), "queue_full");
        }
    }
    EXPECT_GE(ok, 1);
    EXPECT_GE(limited, 1);
    EXPECT_EQ(ok + limited, 6);
}

TEST(ApiLimits, BodyAndHeaderLimits) {
    ServerProcess server({"--body-limit", "100000"});
    ASSERT_TRUE(server.started()) << server.log();
    auto r = http_request(server.port(), "POST", "/v1/render", std::string(200000, ' '),
                          "application/json");
    EXPECT_EQ(r.status, 413);
    auto h = http_request(server.port(), "GET", "/healthz", "", "",
                          {{"X-Big", std::string(10000, 'a')}});
    EXPECT_EQ(h.status, 431);
    EXPECT_EQ(http_request(server.port(), "GET", "/healthz").status, 200);
}

TEST(ApiLimits, SlowClientIsCutOffWhileOthersAreServed) {
    ServerProcess server({"--request-timeout", "800"});
    ASSERT_TRUE(server.started()) << server.log();
    namespace asio = boost::asio;
    asio::io_context ioc;
    asio::ip::tcp::socket slow(ioc);
    slow.connect({asio::ip::make_address("127.0.0.1"), server.port()});
    asio::write(slow, asio::buffer(std::string(
                          "POST /v1/render HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: "
                          "application/json\r\nContent-Length: 100\r\n\r\n{")));
    const auto t0 = std::chrono::steady_clock::now();
    // Others are served meanwhile.
    EXPECT_EQ(http_request(server.port(), "GET", "/healthz").status, 200);
    std::string reply(4096, '\0');
    boost::system::error_code ec;
    const std::size_t n = slow.read_some(asio::buffer(reply), ec);
    const double waited =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    reply.resize(n);
    EXPECT_NE(reply.find("408"), std::string::npos) << reply;
    EXPECT_LT(waited, 5.0);
    // And the connection is closed after it.
    std::string rest(16, '\0');
    slow.read_some(asio::buffer(rest), ec);
    EXPECT_TRUE(ec == asio::error::eof || ec == asio::error::connection_reset) << ec.message();
}

TEST(ApiLimits, SigtermDuringRendersCompletesThem) {
    ServerProcess server({"--queue", "16"});
    ASSERT_TRUE(server.started() && server.wait_ready()) << server.log();
    const std::string doc = scene_document(512);
    std::vector<HttpResult> results(4);
    std::vector<std::thread> threads;
    for (std::size_t i = 0; i < results.size(); ++i) {
        threads.emplace_back([&, i] {
            results[i] = http_request(server.port(), "POST", "/v1/render", doc, "application/json");
        });
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    server.signal(SIGTERM);
    for (auto &t : threads) {
        t.join();
    }
    for (const auto &r : results) {
        // Accepted before the signal: rendered. Arrived after: a clean 503, never lost.
        EXPECT_TRUE(r.status == 200 || r.status == 503) << r.status << " " << r.error;
        EXPECT_TRUE(r.error.empty() || r.status != 0) << r.error;
    }
    int ok = 0;
    for (const auto &r : results)
        ok += r.status == 200;
    EXPECT_GE(ok, 1);
    EXPECT_EQ(server.wait_exit(), 0) << server.log();
    if (HasFailure()) {
        std::printf("%s\n", server.log().c_str());
    }
}

TEST(ApiCache, CachedScenesGiveTheSameBytesAsUncached) {
    ServerProcess cached, uncached({"--scene-cache-mb", "0"});
    ASSERT_TRUE(cached.started() && cached.wait_ready() && uncached.started() &&
                uncached.wait_ready());
    const std::string glb = as_string(textured_asset().glb());
    std::vector<std::string> first;
    for (const char *q :
         {"/v1/render?size=64&yaw=0", "/v1/render?size=64&yaw=40", "/v1/render?size=48&basis=seed",
          "/v1/render?size=64&yaw=0", "/v1/render?size=64&view=tangent"}) {
        auto a = http_request(cached.port(), "POST", q, glb, "model/gltf-binary");
        auto b = http_request(uncached.port(), "POST", q, glb, "model/gltf-binary");
        ASSERT_EQ(a.status, 200) << a.body;
        ASSERT_EQ(b.status, 200) << b.body;
        EXPECT_EQ(a.body, b.body) << q;
        first.push_back(a.body);
    }
    EXPECT_EQ(first[0], first[3]);
    EXPECT_NE(first[0], first[1]);
    // Lint through the cache too.
    auto l = http_request(cached.port(), "POST", "/v1/lint", glb, "model/gltf-binary");
    EXPECT_EQ(l.status, 200);
}

TEST(ApiAuth, TokenRequiredOnV1WhenSet) {
    ServerProcess server({}, {"DOT3_TOKEN=s3cret"});
    ASSERT_TRUE(server.started() && server.wait_ready()) << server.log();
    const std::string doc = scene_document(16);
    auto none = http_request(server.port(), "POST", "/v1/render", doc, "application/json");
    EXPECT_EQ(none.status, 401);
    EXPECT_EQ(error_code(none), "unauthorized");
    EXPECT_EQ(http_request(server.port(), "POST", "/v1/render", doc, "application/json",
                           {{"Authorization", "Bearer wrong"}})
                  .status,
              401);
    EXPECT_EQ(http_request(server.port(), "POST", "/v1/render", doc, "application/json",
                           {{"Authorization", "Bearer s3cret"}})
                  .status,
              200);
    EXPECT_EQ(http_request(server.port(), "GET", "/healthz").status, 200);
    EXPECT_EQ(http_request(server.port(), "GET", "/readyz").status, 200);
}

TEST(ApiAuth, TokenFileWorksToo) {
    char path[] = "/tmp/dot3-token-XXXXXX";
    const int fd = mkstemp(path);
    write(fd, "from-file\n", 10);
    close(fd);
    ServerProcess server({"--token-file", path});
    ASSERT_TRUE(server.started() && server.wait_ready()) << server.log();
    EXPECT_EQ(http_request(server.port(), "POST", "/v1/lint", scene_document(8), "application/json")
                  .status,
              401);
    EXPECT_EQ(http_request(server.port(), "POST", "/v1/lint", scene_document(8), "application/json",
                           {{"Authorization", "Bearer from-file"}})
                  .status,
              200);
    std::remove(path);
}

} // namespace

namespace {

TEST_F(Api, AnimatedRendersTakeTimeFramesColumnsAndAnimation) {
    auto a = dot3::test::bending_cylinder(16, 8, 90);
    a.finish();
    const std::string glb = as_string(a.glb());
    expect_png(http_request(port(), "POST", "/v1/render?size=32&frames=4&columns=2", glb,
                            "model/gltf-binary"),
               64, 64);
    expect_png(http_request(port(), "POST", "/v1/render?width=30&height=20&frames=5", glb,
                            "model/gltf-binary"),
               90, 40);
    auto t0 = http_request(port(), "POST", "/v1/render?size=32&time=0", glb, "model/gltf-binary");
    auto t1 = http_request(port(), "POST", "/v1/render?size=32&time=1&animation=bend", glb,
                           "model/gltf-binary");
    expect_png(t0, 32, 32);
    expect_png(t1, 32, 32);
    EXPECT_NE(t0.body, t1.body);
    auto again = http_request(port(), "POST", "/v1/render?size=32&time=1&animation=0", glb,
                              "model/gltf-binary");
    EXPECT_EQ(again.body, t1.body) << "by index or by name";
    expect_png(http_request(port(), "POST", "/v1/render?size=32&time=1&animate=recompute", glb,
                            "model/gltf-binary"),
               32, 32);
    // The scene document carries them too (with the bare GLB's pbr, its own default being dot3).
    const json doc = {{"gltf", "data:model/gltf-binary;base64," + dot3::test::base64(a.glb())},
                      {"shading", "pbr"},
                      {"time", 1},
                      {"animation", "bend"},
                      {"basis", {{"animate", "skin"}}},
                      {"output", {{"width", 32}, {"height", 32}}}};
    auto d = http_request(port(), "POST", "/v1/render", doc.dump(), "application/json");
    expect_png(d, 32, 32);
    EXPECT_EQ(d.body, t1.body);
    const json sheet_doc = {{"gltf", doc["gltf"]},
                            {"frames", 4},
                            {"columns", 4},
                            {"output", {{"width", 16}, {"height", 16}}}};
    expect_png(http_request(port(), "POST", "/v1/render", sheet_doc.dump(), "application/json"), 64,
               16);
    // Errors name the problem.
    auto missing =
        http_request(port(), "POST", "/v1/render?time=1&animation=walk", glb, "model/gltf-binary");
    EXPECT_EQ(missing.status, 400);
    EXPECT_NE(missing.body.find("walk"), std::string::npos) << missing.body;
    EXPECT_EQ(
        http_request(port(), "POST", "/v1/render?frames=300", glb, "model/gltf-binary").status,
        400);
    EXPECT_EQ(http_request(port(), "POST", "/v1/render?size=2048&frames=4&columns=4", glb,
                           "model/gltf-binary")
                  .status,
              413);
    EXPECT_EQ(http_request(port(), "POST", "/v1/render?time=x", glb, "model/gltf-binary").status,
              400);
    auto bad_doc =
        http_request(port(), "POST", "/v1/render",
                     json{{"gltf", doc["gltf"]}, {"frames", 0}}.dump(), "application/json");
    EXPECT_EQ(bad_doc.status, 400);
    EXPECT_NE(bad_doc.body.find("$.frames"), std::string::npos) << bad_doc.body;
}

} // namespace

namespace {

TEST_F(Api, IdempotencyKeyGivesARetriedSubmissionTheSameJob) {
    const std::map<std::string, std::string> key = {{"Idempotency-Key", "asset-42.render:v1"}};
    auto first =
        http_request(port(), "POST", "/v1/jobs?size=16", scene_document(), "application/json", key);
    auto again =
        http_request(port(), "POST", "/v1/jobs?size=16", scene_document(), "application/json", key);
    ASSERT_EQ(first.status, 202);
    ASSERT_EQ(again.status, 202);
    EXPECT_EQ(json::parse(first.body)["id"], json::parse(again.body)["id"]);
    EXPECT_EQ(again.headers["idempotent-replayed"], "true");
    EXPECT_EQ(first.headers.count("idempotent-replayed"), 0u);
    auto other = http_request(port(), "POST", "/v1/jobs?size=16", scene_document(),
                              "application/json", {{"Idempotency-Key", "another"}});
    EXPECT_NE(json::parse(other.body)["id"], json::parse(first.body)["id"]);
    // Once the job is deleted the key names nothing: a new job.
    const std::string id = json::parse(first.body)["id"];
    for (int i = 0;
         i < 400 &&
         json::parse(http_request(port(), "GET", "/v1/jobs/" + id).body)["status"] != "done";
         ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_EQ(http_request(port(), "DELETE", "/v1/jobs/" + id).status, 200);
    auto fresh =
        http_request(port(), "POST", "/v1/jobs?size=16", scene_document(), "application/json", key);
    EXPECT_NE(json::parse(fresh.body)["id"], id);
    auto bad = http_request(port(), "POST", "/v1/jobs", scene_document(), "application/json",
                            {{"Idempotency-Key", "a b"}});
    EXPECT_EQ(bad.status, 400);
    EXPECT_NE(bad.body.find("Idempotency-Key"), std::string::npos);
}

// A glTF with a field of the wrong type that viewers ignore (a scene name of 42): rendered, and
// the answer says what was ignored, by JSON pointer.
std::string lenient_gltf() {
    auto a = textured_asset();
    json j = json::parse(a.gltf_with_data_uri());
    j["scenes"] = {{{"nodes", {0}}, {"name", 42}}};
    j["scene"] = 0;
    return j.dump();
}

std::vector<std::string> notes_of(const HttpResult &r) {
    auto it = r.headers.find("x-dot3-notes");
    if (it == r.headers.end()) {
        return {};
    }
    return json::parse(it->second).get<std::vector<std::string>>();
}

bool has_note(const std::vector<std::string> &notes, const std::string &part) {
    return std::any_of(notes.begin(), notes.end(),
                       [&](const std::string &n) { return n.find(part) != std::string::npos; });
}

TEST_F(Api, RenderDropsABadOptionalFieldAndSaysSoInItsNotes) {
    const std::string bad = lenient_gltf();
    auto r = http_request(port(), "POST", "/v1/render?size=48", bad, "model/gltf+json");
    expect_png(r, 48, 48);
    const auto notes = notes_of(r);
    EXPECT_TRUE(has_note(notes, "not valid glTF 2.0 (1 error, 0 warnings)"))
        << r.headers["x-dot3-notes"];
    EXPECT_TRUE(has_note(notes, "error /scenes/0/name: name must be a string, not 42"))
        << r.headers["x-dot3-notes"];
    // What was ignored changes nothing drawn: the same pixels as the file without it.
    json clean = json::parse(bad);
    clean["scenes"][0].erase("name");
    auto c = http_request(port(), "POST", "/v1/render?size=48", clean.dump(), "model/gltf+json");
    ASSERT_EQ(c.status, 200);
    EXPECT_EQ(c.body, r.body);
    EXPECT_EQ(c.headers.count("x-dot3-notes"), 0u) << c.headers["x-dot3-notes"];
    // Lint calls the same field an error, so CI catches it.
    auto lint = http_request(port(), "POST", "/v1/lint", bad, "model/gltf+json");
    ASSERT_EQ(lint.status, 200) << lint.body;
    auto report = json::parse(lint.body);
    EXPECT_FALSE(report["ok"].get<bool>());
    const auto &issues = report["issues"];
    EXPECT_TRUE(std::any_of(issues.begin(), issues.end(), [](const json &i) {
        return i["code"] == "gltf_invalid" && i["severity"] == "error" &&
               i.value("pointer", "") == "/scenes/0/name";
    })) << lint.body;
    // An async job keeps the notes: in its status and on its result.
    auto job = http_request(port(), "POST", "/v1/jobs?size=48", bad, "model/gltf+json");
    ASSERT_EQ(job.status, 202) << job.body;
    const std::string id = json::parse(job.body)["id"];
    json status = json::object();
    for (int i = 0; i < 400 && status.value("status", "") != "done"; ++i) {
        status = json::parse(http_request(port(), "GET", "/v1/jobs/" + id).body);
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_EQ(status["status"], "done") << status.dump();
    EXPECT_EQ(status["notes"].get<std::vector<std::string>>(), notes) << status.dump();
    auto result = http_request(port(), "GET", "/v1/jobs/" + id + "/result");
    EXPECT_EQ(result.body, r.body);
    EXPECT_EQ(notes_of(result), notes);
}

TEST_F(Api, ZeroLengthNormalsAreNotedAndLintedAsNormalInvalid) {
    // A scene document whose three normals are zero: rendered lit (the face's normal), the answer
    // says so in its notes, word for word.
    const std::string doc =
        R"({"mesh": {"positions": [-1,-1,0, 1,-1,0, 0,1,0], "normals": [0,0,0, 0,0,0, 0,0,0]}})";
    auto r = http_request(port(), "POST", "/v1/render?size=32", doc, "application/json");
    expect_png(r, 32, 32);
    EXPECT_EQ(notes_of(r), (std::vector<std::string>{
                               "$.mesh.normals: 3 NORMALs are of zero length or not finite; each "
                               "takes the area-weighted normal of its triangles"}))
        << r.headers["x-dot3-notes"];
    // A GLB whose plane has 4 of its 9 NORMALs zero (the left column and the centre): lint
    // counts the triangles using one.
    dot3::test::TestMesh m = dot3::test::plane(2);
    for (const std::size_t v : {0u, 3u, 4u, 6u}) {
        std::fill_n(m.normals.begin() + std::ptrdiff_t(v * 3), 3, 0.0f);
    }
    auto lint = http_request(port(), "POST", "/v1/lint",
                             as_string(dot3::test::asset_from_mesh(m).glb()), "model/gltf-binary");
    ASSERT_EQ(lint.status, 200) << lint.body;
    const auto issues = json::parse(lint.body)["issues"];
    const auto it = std::find_if(issues.begin(), issues.end(),
                                 [](const json &i) { return i["code"] == "normal_invalid"; });
    ASSERT_NE(it, issues.end()) << lint.body;
    EXPECT_EQ((*it)["severity"], "warning");
    EXPECT_EQ((*it)["count"], 7) << "triangles 0 to 6 have a corner at 0, 3, 4 or 6";
    EXPECT_EQ((*it)["triangles"], json({0, 1, 2, 3, 4, 5, 6}));
    EXPECT_EQ((*it)["message"], "4 NORMALs are of zero length or not finite: each takes the "
                                "area-weighted normal of its triangles");
}

TEST_F(Api, LintTakesItsThresholdsAsQueryParameters) {
    // u runs four times faster than v across the plane: uv_stretched at the default ratio of 2.
    auto a =
        dot3::test::asset_from_mesh(dot3::test::plane(2, [](float x, float y, float &u, float &v) {
            u = (x + 1) * 2;
            v = (1 - y) / 4;
        }));
    const std::string glb = as_string(a.glb());
    const auto stretched = [&](const std::string &query) {
        auto r = http_request(port(), "POST", "/v1/lint" + query, glb, "model/gltf-binary");
        EXPECT_EQ(r.status, 200) << r.body;
        return r.body.find("uv_stretched") != std::string::npos;
    };
    EXPECT_TRUE(stretched(""));
    EXPECT_FALSE(stretched("?max_stretch=20"));
    EXPECT_FALSE(stretched("?max_stretch=20&max_skew=5&max_seam=1"));
    for (const char *query : {"?max_stretch=0.5", "?max_seam=181", "?max_skew=x", "?basis=seed"}) {
        auto r =
            http_request(port(), "POST", std::string("/v1/lint") + query, glb, "model/gltf-binary");
        EXPECT_EQ(r.status, 400) << query;
        EXPECT_EQ(error_code(r), "invalid_argument") << query << r.body;
    }
}

TEST(ApiWarmUp, RendersDuringTheEnvironmentsWarmUpGetTheSameBytes) {
    // dot3d prefilters the neutral studio in the background from start-up: renders sent the
    // moment it is ready (the prefilter is likely still running: it takes about 100 ms of CPU)
    // wait for that one computation and answer what a render long after it, and the CLI's
    // in-process render, answer.
    ServerProcess server;
    ASSERT_TRUE(server.started()) << server.log();
    ASSERT_TRUE(server.wait_ready()) << server.log();
    auto a = dot3::test::asset_from_mesh(dot3::test::sphere(24, 12));
    a.json["materials"] = {{{"pbrMetallicRoughness",
                             {{"baseColorFactor", {0.8, 0.8, 0.8, 1}},
                              {"metallicFactor", 1},
                              {"roughnessFactor", 0.3}}}}};
    a.json["meshes"][0]["primitives"][0]["material"] = 0;
    a.finish();
    const std::string glb = as_string(a.glb());
    std::vector<HttpResult> early(4);
    std::vector<std::thread> threads;
    for (std::size_t i = 0; i < early.size(); ++i) {
        threads.emplace_back([&, i] {
            early[i] =
                http_request(server.port(), "POST", "/v1/render?size=48", glb, "model/gltf-binary");
        });
    }
    for (auto &t : threads) {
        t.join();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    const HttpResult late =
        http_request(server.port(), "POST", "/v1/render?size=48", glb, "model/gltf-binary");
    expect_png(late, 48, 48);
    for (const auto &r : early) {
        ASSERT_EQ(r.status, 200) << r.body << r.error;
        EXPECT_EQ(r.body, late.body);
    }
    char path[] = "/tmp/dot3-warm-XXXXXX";
    close(mkstemp(path));
    const std::string glb_path = std::string(path) + ".glb", png_path = std::string(path) + ".png";
    std::ofstream(glb_path, std::ios::binary) << glb;
    ASSERT_EQ(
        std::system(
            (std::string(DOT3_BIN) + " render " + glb_path + " --size 48 -o " + png_path).c_str()),
        0);
    std::ifstream in(png_path, std::ios::binary);
    const std::string cli((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(cli, late.body);
    std::remove(glb_path.c_str());
    std::remove(png_path.c_str());
    std::remove(path);
}

} // namespace
