// dot3d's asset store (/v1/assets) over real HTTP on loopback: uploads of every body kind and
// their ids, asset= on every work route, the cacheable GET render (ETag, 304), exact error codes,
// LRU eviction by bytes and entries, scoping by Authorization, the disk-backed store across a
// restart, and the dot3 CLI uploading once and rendering by id.

#include "http_client.hpp"
#include "sha256.hpp"

#include "dot3/image.hpp"

#include "gltf_builder.hpp"
#include "hdr_writer.hpp"
#include "meshes.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <array>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

namespace {

namespace fs = std::filesystem;
using dot3::test::http_request;
using dot3::test::HttpResult;
using dot3::test::ServerProcess;
using nlohmann::json;

std::string as_string(const std::vector<std::uint8_t> &v) {
    return {v.begin(), v.end()};
}

dot3::test::GltfAsset sphere_asset(int segments = 12, int rings = 6) {
    auto a = dot3::test::asset_from_mesh(dot3::test::sphere(segments, rings));
    const int tex = a.add_texture(dot3::test::solid_png(8, 8, 128, 160, 230));
    a.json["materials"] = {{{"normalTexture", {{"index", tex}}}}};
    a.json["meshes"][0]["primitives"][0]["material"] = 0;
    return a;
}

// A small scene document, padded with `padding` spaces (still the same scene) to set its size.
std::string scene_document(std::size_t padding = 0, int segments = 12) {
    const auto m = dot3::test::sphere(segments, 6);
    return json{{"mesh",
                 {{"positions", m.positions},
                  {"normals", m.normals},
                  {"uvs", m.uvs},
                  {"indices", m.indices}}},
                {"output", {{"width", 16}, {"height", 16}}}}
               .dump() +
           std::string(padding, ' ');
}

std::string error_code(const HttpResult &r) {
    auto j = json::parse(r.body, nullptr, false);
    return j.is_discarded() || !j.contains("error") ? "(no JSON error body: " + r.body + ")"
                                                    : j["error"]["code"].get<std::string>();
}

std::string id_of(const HttpResult &r) {
    auto j = json::parse(r.body, nullptr, false);
    return j.is_discarded() ? "" : j.value("id", "");
}

void expect_png(const HttpResult &r, int w, int h) {
    ASSERT_EQ(r.status, 200) << r.body.substr(0, 300) << r.error;
    EXPECT_EQ(r.headers.at("content-type"), "image/png");
    auto image = dot3::decode_image(std::vector<std::uint8_t>(r.body.begin(), r.body.end()));
    ASSERT_TRUE(image) << image.error().message;
    EXPECT_EQ(image->width, w);
    EXPECT_EQ(image->height, h);
}

// A multipart body with these parts (name, filename, data), in this order.
std::string multipart(const std::vector<std::array<std::string, 3>> &parts,
                      const std::string &boundary = "b0undary") {
    std::string body;
    for (const auto &[name, filename, data] : parts) {
        body += "--" + boundary + "\r\nContent-Disposition: form-data; name=\"" + name + "\"";
        if (!filename.empty()) {
            body += "; filename=\"" + filename + "\"";
        }
        body += "\r\n\r\n" + data + "\r\n";
    }
    return body + "--" + boundary + "--\r\n";
}

const std::string kMultipart = "multipart/form-data; boundary=b0undary";
const std::string kUnknownId(64, 'a');

std::string upload(unsigned short port, const std::string &body, const std::string &type,
                   const std::map<std::string, std::string> &headers = {}) {
    auto r = http_request(port, "POST", "/v1/assets", body, type, headers);
    EXPECT_EQ(r.status, 201) << r.body;
    return id_of(r);
}

class Assets : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        shared_server = new ServerProcess({"--queue", "64"});
        ASSERT_TRUE(shared_server->started() && shared_server->wait_ready())
            << shared_server->log();
        ASSERT_TRUE(shared_server->wait_ready()) << shared_server->log();
    }
    static void TearDownTestSuite() {
        delete shared_server;
        shared_server = nullptr;
    }
    unsigned short port() const { return shared_server->port(); }
    static ServerProcess *shared_server;
};
ServerProcess *Assets::shared_server = nullptr;

TEST_F(Assets, GlbUploadIsItsSha256AndRendersByIdAsTheBodyWould) {
    const std::string glb = as_string(sphere_asset().glb());
    auto first = http_request(port(), "POST", "/v1/assets", glb, "model/gltf-binary");
    ASSERT_EQ(first.status, 201) << first.body;
    const std::string id = id_of(first);
    EXPECT_EQ(id, dot3::server::sha256_hex(glb)); // what `sha256sum model.glb` prints
    EXPECT_EQ(first.headers["location"], "/v1/assets/" + id);
    // The same upload again: 200, the same body.
    auto again = http_request(port(), "POST", "/v1/assets", glb, "model/gltf-binary");
    EXPECT_EQ(again.status, 200);
    EXPECT_EQ(again.body, first.body);

    auto meta = http_request(port(), "GET", "/v1/assets/" + id);
    ASSERT_EQ(meta.status, 200) << meta.body;
    const json m = json::parse(meta.body);
    EXPECT_EQ(m["id"], id);
    EXPECT_EQ(m["kind"], "glb");
    EXPECT_EQ(m["bytes"], glb.size());
    EXPECT_EQ(m["triangles"], dot3::test::sphere(12, 6).triangle_count());
    EXPECT_EQ(m["stored"].get<std::string>().size(), 24u) << m["stored"]; // ISO 8601, ms, Z
    EXPECT_EQ(http_request(port(), "HEAD", "/v1/assets/" + id).status, 200);

    auto by_id = http_request(port(), "POST", "/v1/render?asset=" + id + "&size=40&yaw=30");
    expect_png(by_id, 40, 40);
    auto by_body =
        http_request(port(), "POST", "/v1/render?size=40&yaw=30", glb, "model/gltf-binary");
    ASSERT_EQ(by_body.status, 200);
    EXPECT_EQ(by_id.body, by_body.body) << "a render by id is the same bytes as by body";
    // An empty body with a Content-Type is no body.
    auto empty = http_request(port(), "POST", "/v1/render?size=40&yaw=30&asset=" + id, "",
                              "model/gltf-binary");
    EXPECT_EQ(empty.status, 200);
    EXPECT_EQ(empty.body, by_body.body);
}

TEST_F(Assets, TangentsLintAndJobsTakeAsset) {
    const std::string glb = as_string(sphere_asset(10, 5).glb());
    const std::string id = upload(port(), glb, "model/gltf-binary");
    for (const char *route : {"/v1/tangents", "/v1/lint"}) {
        SCOPED_TRACE(route);
        auto by_id = http_request(port(), "POST", std::string(route) + "?asset=" + id);
        auto by_body = http_request(port(), "POST", route, glb, "model/gltf-binary");
        ASSERT_EQ(by_id.status, 200) << by_id.body;
        ASSERT_EQ(by_body.status, 200);
        EXPECT_EQ(by_id.body, by_body.body);
        EXPECT_EQ(by_id.headers["content-type"], by_body.headers["content-type"]);
    }
    auto seed = http_request(port(), "POST", "/v1/tangents?basis=seed&asset=" + id);
    EXPECT_EQ(seed.status, 200);
    EXPECT_EQ(
        seed.body,
        http_request(port(), "POST", "/v1/tangents?basis=seed", glb, "model/gltf-binary").body);

    auto job = http_request(port(), "POST", "/v1/jobs?size=24&asset=" + id);
    ASSERT_EQ(job.status, 202) << job.body;
    const std::string job_id = id_of(job);
    HttpResult result;
    for (int i = 0; i < 3000; ++i) {
        result = http_request(port(), "GET", "/v1/jobs/" + job_id + "/result");
        if (result.status != 409) {
            break;
        }
        usleep(10000);
    }
    expect_png(result, 24, 24);
    EXPECT_EQ(result.body,
              http_request(port(), "POST", "/v1/render?size=24", glb, "model/gltf-binary").body);
}

TEST_F(Assets, UnknownIdIs404AssetUnknownOnEveryRoute) {
    for (const auto &[method, target] : std::vector<std::pair<std::string, std::string>>{
             {"POST", "/v1/render?asset=" + kUnknownId},
             {"POST", "/v1/tangents?asset=" + kUnknownId},
             {"POST", "/v1/lint?asset=" + kUnknownId},
             {"POST", "/v1/jobs?asset=" + kUnknownId},
             {"POST", "/v1/render?asset=not-an-id"},
             {"GET", "/v1/assets/" + kUnknownId},
             {"DELETE", "/v1/assets/" + kUnknownId},
             {"GET", "/v1/assets/" + kUnknownId + "/render?size=8"}}) {
        SCOPED_TRACE(method + " " + target);
        auto r = http_request(port(), method, target);
        EXPECT_EQ(r.status, 404);
        EXPECT_EQ(error_code(r), "asset_unknown");
        EXPECT_NE(r.body.find("upload it again"), std::string::npos) << r.body;
    }
}

TEST_F(Assets, AssetWithABodyIs400AndNamesTheProblem) {
    const std::string doc = scene_document();
    const std::string id = upload(port(), doc, "application/json");
    auto r = http_request(port(), "POST", "/v1/render?asset=" + id, doc, "application/json");
    EXPECT_EQ(r.status, 400);
    EXPECT_EQ(error_code(r), "invalid_argument");
    EXPECT_NE(r.body.find("send no body"), std::string::npos) << r.body;
}

TEST_F(Assets, PutChecksTheIdAgainstTheBody) {
    const std::string doc = scene_document(3);
    const std::string id = dot3::server::sha256_hex(doc);
    auto wrong = http_request(port(), "PUT", "/v1/assets/" + kUnknownId, doc, "application/json");
    EXPECT_EQ(wrong.status, 400);
    EXPECT_EQ(error_code(wrong), "asset_id_mismatch");
    EXPECT_NE(wrong.body.find(id), std::string::npos) << "names the body's hash: " << wrong.body;
    EXPECT_EQ(http_request(port(), "GET", "/v1/assets/" + kUnknownId).status, 404);

    auto bad = http_request(port(), "PUT", "/v1/assets/ABC", doc, "application/json");
    EXPECT_EQ(bad.status, 400);
    EXPECT_EQ(error_code(bad), "invalid_argument");

    auto put = http_request(port(), "PUT", "/v1/assets/" + id, doc, "application/json");
    EXPECT_EQ(put.status, 201) << put.body;
    EXPECT_EQ(id_of(put), id);
    EXPECT_EQ(http_request(port(), "PUT", "/v1/assets/" + id, doc, "application/json").status, 200);
    expect_png(http_request(port(), "POST", "/v1/render?asset=" + id), 16, 16);
}

TEST_F(Assets, MultipartIdIsTheCanonicalPartsWhateverTheirOrder) {
    auto a = sphere_asset();
    a.finish();
    json gltf = a.json;
    gltf["buffers"][0]["uri"] = "mesh.bin";
    const std::string scene = R"({"output": {"width": 20, "height": 10}})";
    const std::string bin = as_string(a.bin);
    const std::string one = multipart(
        {{"scene", "", scene}, {"model", "m.gltf", gltf.dump()}, {"file", "mesh.bin", bin}});
    const std::string other = multipart(
        {{"file", "mesh.bin", bin}, {"model", "x.gltf", gltf.dump()}, {"scene", "", scene}});
    const std::string id = upload(port(), one, kMultipart);
    auto again = http_request(port(), "POST", "/v1/assets", other, kMultipart);
    EXPECT_EQ(again.status, 200) << "the same files in another order are the same asset";
    EXPECT_EQ(id_of(again), id);
    // docs/http-api.md's canonical form, written out here independently.
    const auto part = [](const std::string &name, const std::string &data) {
        return name + "\n" + std::to_string(data.size()) + "\n" + data + "\n";
    };
    EXPECT_EQ(id, dot3::server::sha256_hex("dot3 asset\n" + part("files/mesh.bin", bin) +
                                           part("model", gltf.dump()) + part("scene", scene)));
    const json m = json::parse(http_request(port(), "GET", "/v1/assets/" + id).body);
    EXPECT_EQ(m["kind"], "multipart");
    expect_png(http_request(port(), "POST", "/v1/render?asset=" + id), 20, 10);
    // A model part alone is the model's own id.
    const std::string glb = as_string(sphere_asset(9, 5).glb());
    auto alone = http_request(port(), "POST", "/v1/assets", multipart({{"model", "m.glb", glb}}),
                              kMultipart);
    EXPECT_EQ(id_of(alone), dot3::server::sha256_hex(glb));
}

TEST_F(Assets, AnEnvironmentIsStoredWithTheModelAndLightsEveryRender) {
    const float red[3] = {0.8f, 0, 0}, blue[3] = {0, 0, 0.8f};
    const std::string hdr = as_string(dot3::test::two_tone_hdr(128, red, blue));
    const std::string scene = dot3::test::mirror_sphere_document();
    const std::string body = multipart({{"environment", "sky.hdr", hdr}, {"scene", "", scene}});
    const std::string id = upload(port(), body, kMultipart);
    // docs/http-api.md's canonical form: a scene part alone is the model; the environment is a
    // part of its own.
    const auto part = [](const std::string &name, const std::string &data) {
        return name + "\n" + std::to_string(data.size()) + "\n" + data + "\n";
    };
    EXPECT_EQ(id, dot3::server::sha256_hex("dot3 asset\n" + part("environment", hdr) +
                                           part("model", scene)));
    EXPECT_NE(id, dot3::server::sha256_hex(scene)) << "the environment is part of the asset";
    // Every way of rendering it by id is the render of the body with its environment part.
    auto direct = http_request(port(), "POST", "/v1/render", body, kMultipart);
    ASSERT_EQ(direct.status, 200) << direct.body.substr(0, 300);
    auto by_id = http_request(port(), "GET", "/v1/assets/" + id + "/render");
    ASSERT_EQ(by_id.status, 200) << by_id.body.substr(0, 300);
    EXPECT_EQ(by_id.body, direct.body);
    EXPECT_EQ(http_request(port(), "POST", "/v1/render?asset=" + id).body, direct.body);
    auto image =
        dot3::decode_image(std::vector<std::uint8_t>(by_id.body.begin(), by_id.body.end()));
    ASSERT_TRUE(image) << image.error().message;
    EXPECT_NEAR(image->at(32, 18)[0], 231, 30) << "red above (0.8 linear is sRGB 231)";
    EXPECT_LT(image->at(32, 18)[2], 30);
    EXPECT_NEAR(image->at(32, 46)[2], 231, 30) << "blue below";
    // The query's parameters still apply to it; environment=none turns it off.
    auto rotated =
        http_request(port(), "GET", "/v1/assets/" + id + "/render?environment_rotation=90");
    EXPECT_EQ(rotated.status, 200);
    auto none = http_request(port(), "GET", "/v1/assets/" + id + "/render?environment=none");
    ASSERT_EQ(none.status, 200);
    auto dark = dot3::decode_image(std::vector<std::uint8_t>(none.body.begin(), none.body.end()));
    ASSERT_TRUE(dark);
    EXPECT_LT(dark->at(32, 18)[0], 30) << "environment=none: the stored sky is off";
    // A broken environment is refused at upload, as /v1/render refuses it, and not stored.
    const std::string cut = hdr.substr(0, hdr.size() - 20);
    auto bad = http_request(port(), "POST", "/v1/assets",
                            multipart({{"environment", "sky.hdr", cut}, {"scene", "", scene}}),
                            kMultipart);
    EXPECT_EQ(bad.status, 400) << bad.body;
    EXPECT_EQ(error_code(bad), "malformed");
}

TEST_F(Assets, DeleteAnswers204ThenTheIdIsUnknown) {
    const std::string id = upload(port(), scene_document(5), "application/json");
    auto del = http_request(port(), "DELETE", "/v1/assets/" + id);
    EXPECT_EQ(del.status, 204);
    EXPECT_TRUE(del.body.empty());
    EXPECT_EQ(error_code(http_request(port(), "GET", "/v1/assets/" + id)), "asset_unknown");
    EXPECT_EQ(error_code(http_request(port(), "POST", "/v1/render?asset=" + id)), "asset_unknown");
    EXPECT_EQ(http_request(port(), "DELETE", "/v1/assets/" + id).status, 404);
}

TEST_F(Assets, GetRenderIsCacheableWithETagAnd304) {
    const std::string glb = as_string(sphere_asset(14, 7).glb());
    const std::string id = upload(port(), glb, "model/gltf-binary");
    const std::string url = "/v1/assets/" + id + "/render?size=32&yaw=30";
    auto r = http_request(port(), "GET", url);
    expect_png(r, 32, 32);
    EXPECT_EQ(r.headers["cache-control"], "public, max-age=31536000, immutable");
    const std::string etag = r.headers["etag"];
    ASSERT_EQ(etag.size(), 34u) << etag; // "32 hex digits"
    EXPECT_EQ(
        r.body,
        http_request(port(), "POST", "/v1/render?size=32&yaw=30", glb, "model/gltf-binary").body);
    // The same parameters, written otherwise and in another order: the same tag.
    auto same = http_request(port(), "GET", "/v1/assets/" + id + "/render?yaw=30.0&size=32");
    EXPECT_EQ(same.headers["etag"], etag);
    EXPECT_EQ(same.body, r.body);
    // Another parameter value: another tag.
    auto other = http_request(port(), "GET", "/v1/assets/" + id + "/render?size=32&yaw=31");
    EXPECT_EQ(other.status, 200);
    EXPECT_NE(other.headers["etag"], etag);
    // If-None-Match: 304, no body, the same caching headers.
    auto cached = http_request(port(), "GET", url, "", "", {{"If-None-Match", etag}});
    EXPECT_EQ(cached.status, 304);
    EXPECT_TRUE(cached.body.empty());
    EXPECT_EQ(cached.headers["etag"], etag);
    EXPECT_EQ(cached.headers["cache-control"], "public, max-age=31536000, immutable");
    EXPECT_EQ(http_request(port(), "GET", url, "", "", {{"If-None-Match", "\"other\""}}).status,
              200);
    // Bad parameters are the same 400 as on /v1/render, never cached.
    auto bad = http_request(port(), "GET", "/v1/assets/" + id + "/render?size=0");
    EXPECT_EQ(bad.status, 400);
    EXPECT_EQ(error_code(bad), "invalid_argument");
    EXPECT_EQ(bad.headers["cache-control"], "no-store");
    EXPECT_EQ(http_request(port(), "POST", url).status, 405);
}

TEST_F(Assets, GetRenderFollowsAcceptAsRenderDoes) {
    const std::string glb = as_string(sphere_asset(14, 7).glb());
    const std::string id = upload(port(), glb, "model/gltf-binary");
    const std::string url = "/v1/assets/" + id + "/render?size=32";
    auto png = http_request(port(), "GET", url);
    ASSERT_EQ(png.status, 200);
    EXPECT_EQ(png.headers["vary"], "Accept");
    // Accept naming WebP: the WebP that /v1/render answers, under another tag than the PNG's.
    auto webp = http_request(port(), "GET", url, "", "", {{"Accept", "image/webp"}});
    ASSERT_EQ(webp.status, 200);
    EXPECT_EQ(webp.headers["content-type"], "image/webp");
    EXPECT_NE(webp.headers["etag"], png.headers["etag"]);
    EXPECT_EQ(webp.body, http_request(port(), "POST", "/v1/render?size=32", glb,
                                      "model/gltf-binary", {{"Accept", "image/webp"}})
                             .body);
    // The PNG's tag does not validate the WebP: a full answer, not a 304.
    EXPECT_EQ(http_request(port(), "GET", url, "", "",
                           {{"Accept", "image/webp"}, {"If-None-Match", png.headers["etag"]}})
                  .status,
              200);
    // The same as format=webp in the query; nothing acceptable is 406.
    EXPECT_EQ(http_request(port(), "GET", url + "&format=webp").headers["etag"],
              webp.headers["etag"]);
    auto none = http_request(port(), "GET", url, "", "", {{"Accept", "text/html"}});
    EXPECT_EQ(none.status, 406);
    EXPECT_EQ(error_code(none), "not_acceptable");
}

TEST_F(Assets, RefusedUploadsAreNotStored) {
    auto malformed = http_request(port(), "POST", "/v1/assets", "{not json", "application/json");
    EXPECT_EQ(malformed.status, 400);
    EXPECT_EQ(error_code(malformed), "malformed");
    EXPECT_EQ(
        http_request(port(), "GET", "/v1/assets/" + dot3::server::sha256_hex("{not json")).status,
        404);
    auto type = http_request(port(), "POST", "/v1/assets", "x", "text/plain");
    EXPECT_EQ(type.status, 415);
    auto query =
        http_request(port(), "POST", "/v1/assets?size=3", scene_document(), "application/json");
    EXPECT_EQ(query.status, 400);
    EXPECT_EQ(http_request(port(), "GET", "/v1/assets").status, 405);
}

TEST_F(Assets, AnUnusableModelIsKeptSoThatLintSaysWhy) {
    const std::string bad = R"({"mesh": {"positions": [0,0,0, 1,0,0, 0,1,0], "indices": [0,1,9]}})";
    const std::string id = upload(port(), bad, "application/json");
    const json m = json::parse(http_request(port(), "GET", "/v1/assets/" + id).body);
    EXPECT_TRUE(m["triangles"].is_null());
    auto lint = http_request(port(), "POST", "/v1/lint?asset=" + id);
    ASSERT_EQ(lint.status, 200) << lint.body;
    EXPECT_NE(lint.body.find("index_out_of_range"), std::string::npos) << lint.body;
    auto render = http_request(port(), "POST", "/v1/render?asset=" + id);
    EXPECT_EQ(render.status, 422);
}

TEST(AssetStore, EvictsTheLeastRecentlyUsedByEntries) {
    ServerProcess server({"--asset-store-entries", "2"});
    ASSERT_TRUE(server.started() && server.wait_ready()) << server.log();
    const std::string a = upload(server.port(), scene_document(1), "application/json");
    const std::string b = upload(server.port(), scene_document(2), "application/json");
    EXPECT_EQ(http_request(server.port(), "GET", "/v1/assets/" + a).status, 200); // a used last
    const std::string c = upload(server.port(), scene_document(3), "application/json");
    EXPECT_EQ(error_code(http_request(server.port(), "GET", "/v1/assets/" + b)), "asset_unknown");
    EXPECT_EQ(http_request(server.port(), "GET", "/v1/assets/" + a).status, 200);
    EXPECT_EQ(http_request(server.port(), "GET", "/v1/assets/" + c).status, 200);
    // A render by id counts as a use too.
    EXPECT_EQ(http_request(server.port(), "POST", "/v1/render?asset=" + c).status, 200);
    upload(server.port(), scene_document(4), "application/json");
    EXPECT_EQ(http_request(server.port(), "GET", "/v1/assets/" + a).status, 404);
    EXPECT_EQ(http_request(server.port(), "GET", "/v1/assets/" + c).status, 200);
}

TEST(AssetStore, EvictsByBytesAndRefusesAnUploadOverTheBudget) {
    ServerProcess server({"--asset-store-mb", "1"});
    ASSERT_TRUE(server.started() && server.wait_ready()) << server.log();
    const std::size_t part_bytes = 450'000; // two fit in 1 MiB, three do not
    const std::string a = upload(server.port(), scene_document(part_bytes), "application/json");
    const std::string b = upload(server.port(), scene_document(part_bytes + 1), "application/json");
    EXPECT_EQ(http_request(server.port(), "GET", "/v1/assets/" + a).status, 200);
    EXPECT_EQ(http_request(server.port(), "GET", "/v1/assets/" + b).status, 200);
    const std::string c = upload(server.port(), scene_document(part_bytes + 2), "application/json");
    EXPECT_EQ(http_request(server.port(), "GET", "/v1/assets/" + a).status, 404) << "a was oldest";
    EXPECT_EQ(http_request(server.port(), "GET", "/v1/assets/" + b).status, 200);
    EXPECT_EQ(http_request(server.port(), "GET", "/v1/assets/" + c).status, 200);

    const std::string huge = scene_document(1100'000);
    auto r = http_request(server.port(), "POST", "/v1/assets", huge, "application/json");
    EXPECT_EQ(r.status, 413);
    EXPECT_EQ(error_code(r), "too_large");
    const std::string over = std::to_string(huge.size() - (1u << 20));
    EXPECT_NE(r.body.find("--asset-store-mb"), std::string::npos) << r.body;
    EXPECT_NE(r.body.find("1048576 bytes"), std::string::npos) << r.body;
    EXPECT_NE(r.body.find("by " + over), std::string::npos) << r.body;
    // Nothing was evicted for it.
    EXPECT_EQ(http_request(server.port(), "GET", "/v1/assets/" + b).status, 200);
    EXPECT_EQ(http_request(server.port(), "GET", "/v1/assets/" + c).status, 200);
}

TEST(AssetStore, AssetsAreScopedByAuthorization) {
    // Without a token of its own, dot3d scopes by whatever Authorization a proxy in front sends.
    ServerProcess open_server;
    ASSERT_TRUE(open_server.started() && open_server.wait_ready()) << open_server.log();
    const std::map<std::string, std::string> alice = {{"Authorization", "Bearer alice"}},
                                             bob = {{"Authorization", "Bearer bob"}};
    const std::string doc = scene_document(7);
    const std::string id = upload(open_server.port(), doc, "application/json", alice);
    const unsigned short port = open_server.port();
    EXPECT_EQ(http_request(port, "GET", "/v1/assets/" + id, "", "", alice).status, 200);
    EXPECT_EQ(http_request(port, "POST", "/v1/render?asset=" + id, "", "", alice).status, 200);
    for (const auto &who : {bob, std::map<std::string, std::string>{}}) {
        EXPECT_EQ(error_code(http_request(port, "GET", "/v1/assets/" + id, "", "", who)),
                  "asset_unknown");
        EXPECT_EQ(error_code(http_request(port, "POST", "/v1/render?asset=" + id, "", "", who)),
                  "asset_unknown");
        EXPECT_EQ(http_request(port, "DELETE", "/v1/assets/" + id, "", "", who).status, 404);
    }
    EXPECT_EQ(http_request(port, "GET", "/v1/assets/" + id, "", "", alice).status, 200);

    // With a token, every asset route wants it (before an upload's body is read).
    const std::string token_file =
        (fs::temp_directory_path() / ("dot3-asset-token-" + std::to_string(getpid()))).string();
    std::ofstream(token_file) << "s3cret\n";
    ServerProcess server({"--token-file", token_file});
    fs::remove(token_file);
    ASSERT_TRUE(server.started() && server.wait_ready()) << server.log();
    for (const auto &[method, target] :
         std::vector<std::pair<std::string, std::string>>{{"POST", "/v1/assets"},
                                                          {"PUT", "/v1/assets/" + id},
                                                          {"GET", "/v1/assets/" + id},
                                                          {"DELETE", "/v1/assets/" + id},
                                                          {"GET", "/v1/assets/" + id + "/render"},
                                                          {"POST", "/v1/render?asset=" + id}}) {
        auto r = http_request(server.port(), method, target, method == "GET" ? "" : doc,
                              "application/json");
        EXPECT_EQ(r.status, 401) << method << " " << target;
    }
    const std::map<std::string, std::string> auth = {{"Authorization", "Bearer s3cret"}};
    EXPECT_EQ(upload(server.port(), doc, "application/json", auth), id);
    EXPECT_EQ(http_request(server.port(), "POST", "/v1/render?asset=" + id, "", "", auth).status,
              200);
}

TEST(AssetStore, TheDiskStoreSurvivesARestart) {
    const fs::path dir = fs::temp_directory_path() / ("dot3-asset-dir-" + std::to_string(getpid()));
    fs::remove_all(dir);
    const std::string glb = as_string(sphere_asset().glb());
    std::string id, png, lit, lit_png;
    {
        ServerProcess server({"--asset-store-dir", dir.string()});
        ASSERT_TRUE(server.started() && server.wait_ready()) << server.log();
        id = upload(server.port(), glb, "model/gltf-binary");
        auto r = http_request(server.port(), "POST", "/v1/render?size=24&asset=" + id);
        ASSERT_EQ(r.status, 200);
        png = r.body;
        const std::string evicted = upload(server.port(), scene_document(9), "application/json");
        const float red[3] = {0.8f, 0, 0}, blue[3] = {0, 0, 0.8f};
        lit = upload(
            server.port(),
            multipart({{"environment", "e.hdr", as_string(dot3::test::two_tone_hdr(64, red, blue))},
                       {"scene", "", dot3::test::mirror_sphere_document()}}),
            kMultipart);
        lit_png = http_request(server.port(), "GET", "/v1/assets/" + lit + "/render").body;
        EXPECT_EQ(http_request(server.port(), "DELETE", "/v1/assets/" + evicted).status, 204);
        server.signal(SIGTERM);
        EXPECT_EQ(server.wait_exit(), 0) << server.log();
    }
    ServerProcess restarted({"--asset-store-dir", dir.string()});
    ASSERT_TRUE(restarted.started() && restarted.wait_ready()) << restarted.log();
    auto meta = http_request(restarted.port(), "GET", "/v1/assets/" + id);
    ASSERT_EQ(meta.status, 200) << meta.body;
    EXPECT_EQ(json::parse(meta.body)["bytes"], glb.size());
    auto r = http_request(restarted.port(), "POST", "/v1/render?size=24&asset=" + id);
    ASSERT_EQ(r.status, 200) << r.body;
    EXPECT_EQ(r.body, png);
    EXPECT_EQ(http_request(restarted.port(), "GET", "/v1/assets/" + lit + "/render").body, lit_png)
        << "the stored environment came back with its model";
    EXPECT_EQ(http_request(restarted.port(), "GET",
                           "/v1/assets/" + dot3::server::sha256_hex(scene_document(9)))
                  .status,
              404)
        << "a deleted asset stays deleted";
    fs::remove_all(dir);
}

// How many requests dot3d logged with this method and path (its JSON log lines).
int logged(const ServerProcess &server, const std::string &method, const std::string &prefix) {
    int n = 0;
    std::istringstream lines(server.log());
    for (std::string line; std::getline(lines, line);) {
        auto j = json::parse(line, nullptr, false);
        if (!j.is_discarded() && j.is_object() && j.value("method", "") == method &&
            j.value("path", "").rfind(prefix, 0) == 0) {
            ++n;
        }
    }
    return n;
}

int run_cli(const std::string &args, std::string &out) {
    const std::string command = std::string(DOT3_BIN) + " " + args + " 2>&1";
    out.clear();
    FILE *p = popen(command.c_str(), "r");
    if (p == nullptr) {
        return -1;
    }
    char buf[4096];
    while (std::size_t n = fread(buf, 1, sizeof buf, p)) {
        out.append(buf, n);
    }
    const int status = pclose(p);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string read_all(const fs::path &p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(AssetStore, TheCliUploadsOnceAndRendersById) {
    const fs::path dir = fs::temp_directory_path() / ("dot3-asset-cli-" + std::to_string(getpid()));
    fs::create_directories(dir);
    const std::string glb = as_string(sphere_asset().glb());
    std::ofstream(dir / "m.glb", std::ios::binary) << glb;
    const std::string model = (dir / "m.glb").string();
    std::string out;
    ASSERT_EQ(run_cli("render " + model + " --size 24 -o " + (dir / "local.png").string(), out), 0)
        << out;
    const std::string local = read_all(dir / "local.png");

    auto server = std::make_unique<ServerProcess>();
    ASSERT_TRUE(server->started() && server->wait_ready()) << server->log();
    std::string url = "http://127.0.0.1:" + std::to_string(server->port());
    for (int run = 0; run < 2; ++run) {
        const fs::path png = dir / ("remote" + std::to_string(run) + ".png");
        ASSERT_EQ(
            run_cli("render " + model + " --size 24 --server " + url + " -o " + png.string(), out),
            0)
            << out;
        EXPECT_EQ(read_all(png), local) << "byte-identical to the in-process render";
    }
    EXPECT_EQ(logged(*server, "PUT", "/v1/assets/"), 1) << "uploaded once:\n" << server->log();
    EXPECT_EQ(logged(*server, "HEAD", "/v1/assets/"), 2);
    EXPECT_EQ(logged(*server, "POST", "/v1/render"), 2);
    ASSERT_EQ(
        run_cli("tangents " + model + " --server " + url + " -o " + (dir / "t.glb").string(), out),
        0)
        << out;
    EXPECT_EQ(logged(*server, "PUT", "/v1/assets/"), 1) << "tangents found it stored";
    EXPECT_EQ(read_all(dir / "t.glb"),
              http_request(server->port(), "POST", "/v1/tangents", glb, "model/gltf-binary").body);

    // A new replica that does not hold it: the CLI uploads again.
    server = std::make_unique<ServerProcess>();
    ASSERT_TRUE(server->started() && server->wait_ready()) << server->log();
    url = "http://127.0.0.1:" + std::to_string(server->port());
    ASSERT_EQ(run_cli("render " + model + " --size 24 --server " + url + " -o " +
                          (dir / "again.png").string(),
                      out),
              0)
        << out;
    EXPECT_EQ(read_all(dir / "again.png"), local);
    EXPECT_EQ(logged(*server, "PUT", "/v1/assets/"), 1);
    fs::remove_all(dir);
}

} // namespace
