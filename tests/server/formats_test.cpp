// dot3d's output formats over real HTTP on loopback: format, quality and bit_depth, the Accept
// header's negotiation (406 when nothing is satisfiable), the Content-Type of renders and of
// async job results, and byte-identical repeats.

#include "http_client.hpp"

#include "dot3/encode.hpp"
#include "dot3/image.hpp"

#include "meshes.hpp"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <webp/decode.h>
#include <webp/demux.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iterator>
#include <thread>

// As image_test: OpenImageIO's process-lifetime allocations need the slow unwinder to match
// tests/lsan.supp.
// NOLINTNEXTLINE(bugprone-reserved-identifier,readability-identifier-naming): the sanitizer's hook
extern "C" const char *__asan_default_options() {
    return "fast_unwind_on_malloc=0";
}

namespace {

using dot3::test::http_request;
using dot3::test::HttpResult;
using dot3::test::ServerProcess;
using nlohmann::json;

// A 16-bit PNG's samples, read by OpenImageIO (dot3's decode_image rounds to 8 bits).
std::vector<unsigned> png16_samples(std::span<const std::uint8_t> png) {
    OIIO::Filesystem::IOMemReader proxy(const_cast<std::uint8_t *>(png.data()), png.size());
    auto reader = OIIO::ImageInput::create("png", false, nullptr, &proxy);
    OIIO::ImageSpec opened, config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    if (!reader || !reader->set_ioproxy(&proxy) || !reader->open("in.png", opened, config)) {
        return {};
    }
    const OIIO::ImageSpec &spec = reader->spec();
    std::vector<std::uint16_t> samples(std::size_t(spec.width) * spec.height * spec.nchannels);
    if (!reader->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT16, samples.data())) {
        return {};
    }
    return {samples.begin(), samples.end()};
}

std::string scene_document(const json &output = json::object()) {
    const auto m = dot3::test::sphere(16, 8);
    json doc = {{"mesh",
                 {{"positions", m.positions},
                  {"normals", m.normals},
                  {"uvs", m.uvs},
                  {"indices", m.indices}}},
                {"output", {{"width", 48}, {"height", 32}}}};
    for (const auto &[k, v] : output.items()) {
        doc["output"][k] = v;
    }
    return doc.dump();
}

std::string error_code(const HttpResult &r) {
    auto j = json::parse(r.body, nullptr, false);
    return j.is_discarded() || !j.contains("error") ? "(no JSON error body)"
                                                    : j["error"]["code"].get<std::string>();
}

std::span<const std::uint8_t> bytes_of(const HttpResult &r) {
    return {reinterpret_cast<const std::uint8_t *>(r.body.data()), r.body.size()};
}

class Formats : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        server = new ServerProcess();
        ASSERT_TRUE(server->started()) << server->log();
        ASSERT_TRUE(server->wait_ready()) << server->log();
    }
    static void TearDownTestSuite() {
        delete server;
        server = nullptr;
    }
    static HttpResult render(const std::string &query, const std::string &accept = "",
                             const std::string &document = scene_document()) {
        std::map<std::string, std::string> headers;
        if (!accept.empty()) {
            headers["Accept"] = accept;
        }
        return http_request(server->port(), "POST", "/v1/render" + query, document,
                            "application/json", headers);
    }
    // A 200 in `format`: its Content-Type, its signature, Vary: Accept.
    static void expect_format(const HttpResult &r, dot3::ImageFormat format) {
        ASSERT_EQ(r.status, 200) << r.body.substr(0, 300) << r.error;
        EXPECT_EQ(r.headers.at("content-type"), dot3::media_type(format));
        EXPECT_EQ(dot3::sniff_format(bytes_of(r)), format);
        EXPECT_EQ(r.headers.at("vary"), "Accept");
    }
    static ServerProcess *server;
};
ServerProcess *Formats::server = nullptr;

TEST_F(Formats, FormatParameterChoosesTheEncoding) {
    expect_format(render(""), dot3::ImageFormat::png);
    expect_format(render("?format=jpeg"), dot3::ImageFormat::jpeg);
    expect_format(render("?format=webp&quality=100"), dot3::ImageFormat::webp);
    // The JPEG decodes (dot3's own decoder) at the requested size, opaque.
    const auto jpeg = render("?format=jpeg&quality=70");
    auto image = dot3::decode_image(bytes_of(jpeg));
    ASSERT_TRUE(image) << image.error().message;
    EXPECT_EQ(image->width, 48);
    EXPECT_EQ(image->height, 32);
    // The transparent background became white: the corner pixel, within JPEG's error.
    EXPECT_NEAR(int(image->at(0, 0)[0]), 255, 3);
    EXPECT_EQ(image->at(0, 0)[3], 255);
    // The document's key works too.
    expect_format(render("", "", scene_document({{"format", "webp"}})), dot3::ImageFormat::webp);
}

TEST_F(Formats, SameBytesForTheSameRequest) {
    for (const char *q : {"?format=png", "?format=jpeg", "?format=webp", "?format=webp&quality=100",
                          "?bit_depth=16&view=normal"}) {
        const auto a = render(q), b = render(q);
        ASSERT_EQ(a.status, 200) << q << a.body;
        EXPECT_EQ(a.body, b.body) << q;
    }
}

TEST_F(Formats, AcceptNegotiates) {
    expect_format(render("", "image/webp"), dot3::ImageFormat::webp);
    expect_format(render("", "image/jpeg"), dot3::ImageFormat::jpeg);
    expect_format(render("", "image/jpeg;q=0.5, image/webp;q=0.9"), dot3::ImageFormat::webp);
    expect_format(render("", "image/avif,image/webp,image/apng,*/*;q=0.8"),
                  dot3::ImageFormat::webp);
    expect_format(render("", "*/*"), dot3::ImageFormat::png);
    // Wildcards leave the document's format standing.
    expect_format(render("", "*/*", scene_document({{"format", "jpeg"}})), dot3::ImageFormat::jpeg);
    // An explicit format wins over Accept, even one Accept does not allow.
    expect_format(render("?format=png", "image/webp"), dot3::ImageFormat::png);
    expect_format(render("?format=jpeg", "image/avif"), dot3::ImageFormat::jpeg);
    // Nothing satisfiable: 406 with a JSON body naming the problem.
    const auto refused = render("", "image/avif");
    EXPECT_EQ(refused.status, 406);
    EXPECT_EQ(refused.headers.at("content-type"), "application/json");
    EXPECT_EQ(error_code(refused), "not_acceptable");
    EXPECT_NE(refused.body.find("image/avif"), std::string::npos);
}

// A frame sheet is one image like any other: every format holds it.
TEST_F(Formats, FrameSheetsComeInEveryFormat) {
    std::ifstream in(std::string(DOT3_SOURCE_DIR) + "/examples/animated/bending_cylinder.glb",
                     std::ios::binary);
    const std::string glb{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    ASSERT_FALSE(glb.empty());
    for (const char *format : {"png", "jpeg", "webp"}) {
        const auto r =
            http_request(server->port(), "POST",
                         std::string("/v1/render?size=32&frames=4&columns=2&format=") + format, glb,
                         "model/gltf-binary");
        ASSERT_EQ(r.status, 200) << format << r.body.substr(0, 300);
        EXPECT_EQ(r.headers.at("content-type"), std::string("image/") + format);
        // Decoded by libwebp for WebP (decode_image reads PNG and JPEG).
        int w = 0, h = 0;
        if (std::string(format) == "webp") {
            ASSERT_TRUE(WebPGetInfo(bytes_of(r).data(), bytes_of(r).size(), &w, &h));
        } else {
            auto image = dot3::decode_image(bytes_of(r));
            ASSERT_TRUE(image) << image.error().message;
            w = image->width;
            h = image->height;
        }
        EXPECT_EQ(w, 64) << format;
        EXPECT_EQ(h, 64) << format;
    }
}

// Contact sheets, turntables and animated output over HTTP: the sizes the layout gives, the
// query and the document alike, animated WebP and APNG, and the errors that name the problem.
TEST_F(Formats, ViewsTurntablesAndAnimationsOverHttp) {
    const std::string doc = scene_document();
    const auto render = [&](const std::string &query, const std::string &body) {
        return http_request(server->port(), "POST", "/v1/render" + query, body, "application/json");
    };
    // 3 views of 48x32: 2 columns, a 4-pixel gap, 11-pixel captions.
    const auto views = render("?views=front,top,iso", doc);
    ASSERT_EQ(views.status, 200) << views.body.substr(0, 300);
    auto sheet = dot3::decode_image(bytes_of(views));
    ASSERT_TRUE(sheet) << sheet.error().message;
    EXPECT_EQ(sheet->width, 2 * 48 + 4);
    EXPECT_EQ(sheet->height, 2 * (32 + 11) + 4);
    json with_views = json::parse(doc);
    with_views["views"] = {"front", "top", "iso"};
    const auto from_document = render("", with_views.dump());
    ASSERT_EQ(from_document.status, 200);
    EXPECT_EQ(from_document.body, views.body) << "the document key is the query parameter";
    EXPECT_EQ(render("?views=front,top,iso", doc).body, views.body) << "the same bytes again";
    const auto bare = render("?views=front,top,iso&labels=0&gap=0&columns=3", doc);
    auto strip = dot3::decode_image(bytes_of(bare));
    ASSERT_TRUE(strip);
    EXPECT_EQ(strip->width, 144);
    EXPECT_EQ(strip->height, 32);
    // Errors: an unknown view names itself; a sheet past 4096 a side is too large.
    const auto unknown = render("?views=front,sideways", doc);
    EXPECT_EQ(unknown.status, 400);
    EXPECT_NE(unknown.body.find("sideways"), std::string::npos) << unknown.body;
    const auto wide =
        render("?views=front,back,left,right,top,bottom,iso&columns=7&size=1024", doc);
    EXPECT_EQ(wide.status, 413) << wide.body;
    EXPECT_EQ(error_code(wide), "too_large");
    EXPECT_EQ(render("?views=front&turntable=4", doc).status, 400);
    EXPECT_EQ(render("?animated=1", doc).status, 400) << "nothing to animate";
    EXPECT_EQ(render("?turntable=4&animated=1&format=jpeg", doc).status, 400);
    // A turntable sheet, and the same as an animated WebP with 6 frames, 25 a second.
    const auto table = render("?turntable=6&light_follows=world", doc);
    ASSERT_EQ(table.status, 200) << table.body.substr(0, 300);
    auto table_image = dot3::decode_image(bytes_of(table));
    ASSERT_TRUE(table_image);
    EXPECT_EQ(table_image->width, 3 * 48);
    EXPECT_EQ(table_image->height, 2 * 32);
    const auto animated = render("?turntable=6&animated=1&format=webp&fps=25", doc);
    ASSERT_EQ(animated.status, 200) << animated.body.substr(0, 300);
    EXPECT_EQ(animated.headers.at("content-type"), "image/webp");
    WebPData data{bytes_of(animated).data(), animated.body.size()};
    WebPAnimDecoderOptions options;
    ASSERT_TRUE(WebPAnimDecoderOptionsInit(&options));
    WebPAnimDecoder *decoder = WebPAnimDecoderNew(&data, &options);
    ASSERT_NE(decoder, nullptr);
    WebPAnimInfo info;
    ASSERT_TRUE(WebPAnimDecoderGetInfo(decoder, &info));
    EXPECT_EQ(info.frame_count, 6u);
    EXPECT_EQ(info.canvas_width, 48u);
    EXPECT_EQ(info.canvas_height, 32u);
    WebPAnimDecoderDelete(decoder);
    // APNG: a PNG whose acTL says 6 frames.
    const auto apng = render("?turntable=6&animated=1&format=png", doc);
    ASSERT_EQ(apng.status, 200);
    EXPECT_EQ(apng.headers.at("content-type"), "image/png");
    const auto actl = apng.body.find("acTL");
    ASSERT_NE(actl, std::string::npos);
    EXPECT_EQ(std::uint8_t(apng.body[actl + 7]), 6);
}

TEST_F(Formats, BadValuesAre400) {
    for (const char *q : {"?format=gif", "?quality=0", "?quality=101", "?bit_depth=12",
                          "?bit_depth=16&format=jpeg", "?bit_depth=16&format=webp"}) {
        const auto r = render(q);
        EXPECT_EQ(r.status, 400) << q;
        EXPECT_EQ(error_code(r), "invalid_argument") << q;
    }
    const auto r = render("", "", scene_document({{"format", "tiff"}}));
    EXPECT_EQ(r.status, 400);
    EXPECT_EQ(error_code(r), "invalid_scene");
}

TEST_F(Formats, Png16AndJobResultsKeepTheirType) {
    const auto png16 = render("?bit_depth=16&view=normal");
    expect_format(png16, dot3::ImageFormat::png);
    EXPECT_EQ(std::uint8_t(png16.body.at(24)), 16); // IHDR bit depth
    // The raw view is read back at 16 bits: not the 8-bit levels times 257, yet each opaque
    // pixel within one 8-bit level of the 8-bit render once decode_image rounds it.
    const auto png8 = render("?view=normal");
    const auto rounded = dot3::decode_image(bytes_of(png16)),
               eight = dot3::decode_image(bytes_of(png8));
    ASSERT_TRUE(rounded && eight);
    ASSERT_EQ(rounded->rgba.size(), eight->rgba.size());
    std::size_t opaque = 0;
    for (std::size_t p = 0; p < eight->rgba.size(); p += 4) {
        if (eight->rgba[p + 3] == 255 && rounded->rgba[p + 3] == 255) {
            ++opaque;
            for (std::size_t c = 0; c < 3; ++c) {
                EXPECT_NEAR(rounded->rgba[p + c], eight->rgba[p + c], 1) << p;
            }
        }
    }
    EXPECT_GT(opaque, 200u);
    const std::vector<unsigned> samples = png16_samples(bytes_of(png16));
    ASSERT_EQ(samples.size(), eight->rgba.size());
    EXPECT_TRUE(
        std::any_of(samples.begin(), samples.end(), [](unsigned v) { return v % 257 != 0; }));

    auto r = http_request(server->port(), "POST", "/v1/jobs", scene_document(), "application/json",
                          {{"Accept", "image/webp"}});
    ASSERT_EQ(r.status, 202) << r.body;
    const std::string id = json::parse(r.body)["id"];
    std::string status;
    for (int i = 0; i < 400 && status != "done" && status != "failed"; ++i) {
        status = json::parse(http_request(server->port(), "GET", "/v1/jobs/" + id).body)["status"];
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_EQ(status, "done");
    const auto result = http_request(server->port(), "GET", "/v1/jobs/" + id + "/result");
    ASSERT_EQ(result.status, 200);
    EXPECT_EQ(result.headers.at("content-type"), "image/webp");
    EXPECT_EQ(result.body, render("?format=webp").body);
    // Accept decides the result, so an Idempotency-Key reused with another Accept is another
    // request.
    const auto first =
        http_request(server->port(), "POST", "/v1/jobs", scene_document(), "application/json",
                     {{"Accept", "image/webp"}, {"Idempotency-Key", "thumb-1"}});
    ASSERT_EQ(first.status, 202) << first.body;
    const auto other =
        http_request(server->port(), "POST", "/v1/jobs", scene_document(), "application/json",
                     {{"Accept", "image/jpeg"}, {"Idempotency-Key", "thumb-1"}});
    EXPECT_EQ(other.status, 422);
    EXPECT_EQ(error_code(other), "idempotency_conflict");
}

} // namespace
