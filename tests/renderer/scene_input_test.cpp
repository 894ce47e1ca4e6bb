// Scene input: one test per class of hostile input (exact error codes), and the format features.

#include "dot3/render.hpp"
#include "dot3/scene.hpp"

#include "gltf_builder.hpp"
#include "meshes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <limits>

namespace {

using dot3::ErrorCode;
using dot3::test::asset_from_mesh;
using dot3::test::GltfAsset;
using nlohmann::json;

std::vector<std::uint8_t> bytes_of(const std::string &s) {
    return {s.begin(), s.end()};
}

GltfAsset quad() {
    return asset_from_mesh(dot3::test::plane(1));
}

void expect_error(const dot3::Result<dot3::Scene> &r, ErrorCode code, const std::string &mention) {
    ASSERT_FALSE(r) << "loaded although it should not";
    EXPECT_EQ(r.error().code, code) << r.error().message;
    EXPECT_NE(r.error().message.find(mention), std::string::npos) << r.error().message;
}

// --- URIs ---------------------------------------------------------------------------------------

class ForbiddenUri : public ::testing::TestWithParam<const char *> {};
INSTANTIATE_TEST_SUITE_P(SceneInput, ForbiddenUri,
                         ::testing::Values("/etc/passwd", "../../etc/passwd",
                                           "sub/../../secret.bin", "file:///etc/passwd",
                                           "http://127.0.0.1/x.bin", "https://example.com/x.bin",
                                           "%2e%2e/escape.bin", "C:\\windows\\x.bin"));

TEST_P(ForbiddenUri, BufferUriIsRefusedByName) {
    GltfAsset a = quad();
    a.finish();
    a.json["buffers"][0]["uri"] = GetParam();
    expect_error(dot3::load_gltf(bytes_of(a.json.dump())), ErrorCode::forbidden_uri, "buffers[0]");
}

TEST_P(ForbiddenUri, ImageUriIsRefusedByName) {
    GltfAsset a = quad();
    a.finish();
    a.json["buffers"][0]["uri"] =
        "data:application/octet-stream;base64," + dot3::test::base64(a.bin);
    a.json["images"] = {{{"uri", GetParam()}}};
    expect_error(dot3::load_gltf(bytes_of(a.json.dump())), ErrorCode::forbidden_uri, "images[0]");
}

TEST(SceneInput, MissingExternalFileIsNamed) {
    GltfAsset a = quad();
    a.finish();
    a.json["buffers"][0]["uri"] = "mesh.bin";
    expect_error(dot3::load_gltf(bytes_of(a.json.dump())), ErrorCode::missing_file, "mesh.bin");
}

TEST(SceneInput, ExternalFilesComeFromTheSuppliedSetWithPercentDecoding) {
    GltfAsset a = quad();
    a.finish();
    a.json["buffers"][0]["uri"] = "my%20mesh.bin";
    dot3::FileMap files{{"my mesh.bin", a.bin}};
    auto r = dot3::load_gltf(bytes_of(a.json.dump()), files);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->primitives.size(), 1u);
}

// --- ranges -------------------------------------------------------------------------------------

// A base64 data URI whose padding is longer than its payload holds no bytes (its size was
// computed below zero, i.e. near 2^64, and passed the check of byteLength against it).
TEST(SceneInput, DataUriOfPaddingAloneHoldsNoBytes) {
    for (const char *uri :
         {"data:;base64,==", "data:;base64,=", "data:application/gltf-buffer;base64,"}) {
        GltfAsset a = quad();
        a.finish();
        a.json["buffers"][0]["uri"] = uri;
        a.json["buffers"][0]["byteLength"] = 1;
        expect_error(dot3::load_gltf(bytes_of(a.json.dump())), ErrorCode::malformed,
                     "byteLength 1 is more than the 0 bytes its data holds");
    }
}

TEST(SceneInput, BufferViewPastItsBuffer) {
    GltfAsset a = quad();
    a.finish();
    a.json["bufferViews"][0]["byteLength"] = a.bin.size() + 4;
    expect_error(dot3::load_gltf(a.glb()), ErrorCode::unusable, "bufferViews[0]");
}

TEST(SceneInput, VertexColoursAreReadAsRgba) {
    // COLOR_0 as VEC3 float (alpha 1) and as VEC4 normalized unsigned bytes (v / 255).
    GltfAsset a = quad();
    const int rgb = a.add_accessor({1, 0.5f, 0.25f, 0, 0, 0, 1, 1, 1, 0.2f, 0.4f, 0.6f}, "VEC3", 3);
    a.json["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"] = rgb;
    auto r = dot3::load_gltf(a.glb());
    ASSERT_TRUE(r) << r.error().message;
    const std::vector<float> want = {1, 0.5f, 0.25f, 1, 0,    0,    0,    1,
                                     1, 1,    1,     1, 0.2f, 0.4f, 0.6f, 1};
    EXPECT_EQ(r->primitives[0].colors, want);
    GltfAsset b = quad();
    const std::uint8_t bytes[16] = {255, 0, 51,  102, 0,   255, 0,   255,
                                    0,   0, 255, 0,   255, 255, 255, 255};
    const int view = b.add_view(bytes, sizeof bytes);
    b.json["accessors"].push_back({{"bufferView", view},
                                   {"componentType", 5121},
                                   {"normalized", true},
                                   {"count", 4},
                                   {"type", "VEC4"}});
    b.json["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"] =
        int(b.json["accessors"].size()) - 1;
    auto rb = dot3::load_gltf(b.glb());
    ASSERT_TRUE(rb) << rb.error().message;
    ASSERT_EQ(rb->primitives[0].colors.size(), 16u);
    EXPECT_FLOAT_EQ(rb->primitives[0].colors[2], 0.2f);
    EXPECT_FLOAT_EQ(rb->primitives[0].colors[3], 0.4f);
    EXPECT_FLOAT_EQ(rb->primitives[0].colors[11], 0.0f);
}

TEST(SceneInput, HugeByteOffset) {
    GltfAsset a = quad();
    a.json["accessors"][0]["byteOffset"] = std::uint64_t(1) << 40;
    auto r = dot3::load_gltf(a.glb());
    ASSERT_FALSE(r);
    EXPECT_TRUE(r.error().code == ErrorCode::unusable || r.error().code == ErrorCode::malformed)
        << r.error().message;
}

TEST(SceneInput, HugeBufferViewOffset) {
    GltfAsset a = quad();
    a.finish();
    a.json["bufferViews"][1]["byteOffset"] = std::uint64_t(1) << 62;
    expect_error(dot3::load_gltf(a.glb()), ErrorCode::unusable, "bufferViews[1]");
}

TEST(SceneInput, AccessorCountThatOverflows) {
    GltfAsset a = quad();
    a.json["accessors"][1]["count"] = std::uint64_t(1) << 61;
    auto r = dot3::load_gltf(a.glb());
    ASSERT_FALSE(r);
    EXPECT_TRUE(r.error().code == ErrorCode::too_large || r.error().code == ErrorCode::unusable ||
                r.error().code == ErrorCode::malformed)
        << r.error().message;
}

TEST(SceneInput, AccessorOverrunsItsView) {
    GltfAsset a = quad();
    a.json["accessors"][0]["count"] = 5; // 4 vertices in the view
    a.json["accessors"][1]["count"] = 5;
    a.json["accessors"][2]["count"] = 5;
    expect_error(dot3::load_gltf(a.glb()), ErrorCode::unusable, "accessors[0]");
}

TEST(SceneInput, IndexOutOfRange) {
    dot3::test::TestMesh m = dot3::test::plane(1);
    m.indices[2] = 17;
    GltfAsset a = asset_from_mesh(m);
    expect_error(dot3::load_gltf(a.glb()), ErrorCode::unusable, "index_out_of_range");
}

TEST(SceneInput, CyclicNodes) {
    GltfAsset a = quad();
    a.json["nodes"] = {{{"mesh", 0}, {"children", {1}}}, {{"children", {0}}}};
    expect_error(dot3::load_gltf(a.glb()), ErrorCode::unusable, "cycle");
}

TEST(SceneInput, DeepExtrasAreRefusedBeforeParsing) {
    GltfAsset a = quad();
    a.finish();
    std::string text = a.json.dump();
    text.pop_back(); // reopen the root object
    text += ",\"extras\":" + std::string(30000, '[') + std::string(30000, ']') + "}";
    auto r = dot3::load_gltf(dot3::test::make_glb(text, a.bin));
    expect_error(r, ErrorCode::too_large, "nesting");
}

TEST(SceneInput, DeepSceneDocumentIsRefused) {
    const std::string doc =
        "{\"mesh\":" + std::string(100000, '[') + std::string(100000, ']') + "}";
    auto r = dot3::parse_scene_document(doc);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::too_large);
}

TEST(SceneInput, PngHeaderClaimingHugeSizeIsRefusedBeforeDecoding) {
    std::vector<std::uint8_t> png = dot3::test::solid_png(4, 4, 1, 2, 3);
    // IHDR width and height at bytes 16..23 (the CRC no longer matches: never read that far).
    const std::uint32_t big = 100000;
    for (int i = 0; i < 4; ++i) {
        png[16 + i] = std::uint8_t(big >> (24 - 8 * i));
        png[20 + i] = std::uint8_t(big >> (24 - 8 * i));
    }
    auto r = dot3::decode_image(png);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::too_large);
    GltfAsset a = quad();
    a.json["materials"] = {{{"normalTexture", {{"index", a.add_texture(png)}}}}};
    a.json["meshes"][0]["primitives"][0]["material"] = 0;
    expect_error(dot3::load_gltf(a.glb()), ErrorCode::too_large, "images[0]");
}

TEST(SceneInput, NotAnImageIsUnsupported) {
    const std::vector<std::uint8_t> gif = {'G', 'I', 'F', '8', '9', 'a', 0, 0};
    auto r = dot3::decode_image(gif);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::unsupported_format);
}

TEST(SceneInput, TruncatedGlb) {
    std::vector<std::uint8_t> glb = quad().glb();
    glb.resize(glb.size() / 2);
    expect_error(dot3::load_gltf(glb), ErrorCode::malformed, "GLB");
}

TEST(SceneInput, GlbWhoseLengthFieldLies) {
    std::vector<std::uint8_t> glb = quad().glb();
    glb[8] = std::uint8_t(glb[8] + 4);
    expect_error(dot3::load_gltf(glb), ErrorCode::malformed, "GLB header says");
}

TEST(SceneInput, GlbChunkLengthPastTheEnd) {
    std::vector<std::uint8_t> glb = quad().glb();
    glb[12] = 0xff;
    glb[13] = 0xff;
    expect_error(dot3::load_gltf(glb), ErrorCode::malformed, "JSON chunk");
}

TEST(SceneInput, NanPositionsAreNonfinite) {
    dot3::test::TestMesh m = dot3::test::plane(1);
    m.positions[4] = std::numeric_limits<float>::quiet_NaN();
    GltfAsset a = asset_from_mesh(m);
    expect_error(dot3::load_gltf(a.glb()), ErrorCode::unusable, "nonfinite");
    m.positions[4] = std::numeric_limits<float>::infinity();
    GltfAsset b = asset_from_mesh(m);
    expect_error(dot3::load_gltf(b.glb()), ErrorCode::unusable, "nonfinite");
}

// glTF leaves a NORMAL of zero length or not finite undefined; dot3 gives the vertex the
// area-weighted normal of its triangles. An L-shaped fold: vertex 1 is on a triangle of area 1 in
// the z = 0 plane (+Z) and one of area 3 in the x = 1 plane (+X), so its normal is (3, 0, 1)
// normalized; vertex 0 (NaN) only on the first, vertex 4 (zero) only on the second.
TEST(SceneInput, ZeroAndNonFiniteNormalsTakeTheAreaWeightedNormalOfTheirTriangles) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    dot3::test::TestMesh m;
    m.positions = {-1, 0, 0, 1, 0, 0, 1, 1, 0, /* fold */ 1, 0, -3, 1, 2, 0};
    m.normals = {nan, 0, 1, 0, 0, 0, 0, 0, 1, 1, 0, 0, 0, 0, 0};
    m.uvs.assign(10, 0.5f);
    m.indices = {0, 1, 2, 1, 3, 4};
    GltfAsset a = asset_from_mesh(m);
    auto r = dot3::load_gltf(a.glb());
    ASSERT_TRUE(r) << r.error().message;
    const auto &p = r->primitives.at(0);
    EXPECT_EQ(p.invalid_normals, (std::vector<std::uint32_t>{0, 1, 4}));
    const float s = 1 / std::sqrt(10.0f);
    const float want[5][3] = {{0, 0, 1}, {3 * s, 0, s}, {0, 0, 1}, {1, 0, 0}, {1, 0, 0}};
    for (std::size_t v = 0; v < 5; ++v) {
        for (std::size_t k = 0; k < 3; ++k) {
            EXPECT_NEAR(p.normals[v * 3 + k], want[v][k], 1e-6) << "vertex " << v << " axis " << k;
        }
    }
    // Among the notes (the others are glTF validation's: NaN and non-unit NORMALs are invalid).
    const std::string note = "meshes[0].primitives[0]: 3 NORMALs are of zero length or not "
                             "finite; each takes the area-weighted normal of its triangles";
    EXPECT_NE(std::find(r->notes.begin(), r->notes.end(), note), r->notes.end());
    // Non-zero normals of another length are only normalized later, as before: not replaced.
    m.normals = {0, 0, 2, 0, 0, 0.5f, 0, 0, 1, 1, 0, 0, 1, 0, 0};
    auto unnormalized = dot3::load_gltf(asset_from_mesh(m).glb());
    ASSERT_TRUE(unnormalized) << unnormalized.error().message;
    EXPECT_TRUE(unnormalized->primitives.at(0).invalid_normals.empty());
    for (const std::string &n : unnormalized->notes) {
        EXPECT_EQ(n.find("NORMALs are of zero length"), std::string::npos) << n;
    }
}

TEST(SceneInput, UnsupportedRequiredExtension) {
    GltfAsset a = quad();
    a.json["extensionsRequired"] = {"EXT_lights_image_based"}; // Draco is decoded now
    a.json["extensionsUsed"] = {"EXT_lights_image_based"};
    expect_error(dot3::load_gltf(a.glb()), ErrorCode::unusable, "EXT_lights_image_based");
}

TEST(SceneInput, NotJsonAtAll) {
    expect_error(dot3::load_gltf(bytes_of("{\"asset\": ")), ErrorCode::malformed, "JSON");
}

// --- the scene document -------------------------------------------------------------------------

const char *const kTriangle =
    R"({"mesh": {"positions": [0,0,0, 1,0,0, 0,1,0], "normals": [0,0,1, 0,0,1, 0,0,1],
                                     "uvs": [0,1, 1,1, 0,0]}})";

TEST(SceneDocument, MinimalMeshParses) {
    auto r = dot3::parse_scene_document(kTriangle);
    ASSERT_TRUE(r) << r.error().message;
    ASSERT_EQ(r->scene.primitives.size(), 1u);
    EXPECT_EQ(r->scene.primitives[0].indices, (std::vector<std::uint32_t>{0, 1, 2}));
    EXPECT_EQ(r->options.width, 512);
    EXPECT_EQ(r->options.msaa, 4);
}

TEST(SceneDocument, ZeroNormalsTakeTheirTrianglesNormal) {
    auto r = dot3::parse_scene_document(
        R"({"mesh": {"positions": [0,0,0, 1,0,0, 0,1,0], "normals": [0,0,0, 0,0,1, 0,0,0]}})");
    ASSERT_TRUE(r) << r.error().message;
    const auto &p = r->scene.primitives.at(0);
    EXPECT_EQ(p.invalid_normals, (std::vector<std::uint32_t>{0, 2}));
    EXPECT_EQ(p.normals, (std::vector<float>{0, 0, 1, 0, 0, 1, 0, 0, 1}));
    ASSERT_EQ(r->scene.notes.size(), 1u);
    EXPECT_EQ(r->scene.notes[0], "$.mesh.normals: 2 NORMALs are of zero length or not finite; "
                                 "each takes the area-weighted normal of its triangles");
}

struct BadDocument {
    const char *json;
    ErrorCode code;
    const char *path;
};

// What ctest -N shows beside each case: the path it must name, not the struct's bytes.
// NOLINTNEXTLINE(readability-identifier-naming): the name GoogleTest looks for
void PrintTo(const BadDocument &d, std::ostream *os) {
    *os << d.path;
}

class SceneDocumentErrors : public ::testing::TestWithParam<BadDocument> {};
INSTANTIATE_TEST_SUITE_P(
    SceneDocument, SceneDocumentErrors,
    ::testing::Values(
        BadDocument{R"({"mesh": {"positions": [0,0,0, 1,0,0, 0,1,0]}, "colour": 1})",
                    ErrorCode::invalid_scene, "$.colour"},
        BadDocument{R"({"mesh": {"positions": [0,0,0, 1,0,0, 0,1,0], "uv": []}})",
                    ErrorCode::invalid_scene, "$.mesh.uv"},
        BadDocument{R"({"mesh": {"positions": "lots"}})", ErrorCode::invalid_scene,
                    "$.mesh.positions"},
        BadDocument{R"({"mesh": {"positions": [0,0,0, 1,0,0, 0,1,0]}, "output": {"width": "big"}})",
                    ErrorCode::invalid_scene, "$.output.width"},
        BadDocument{R"({"mesh": {"positions": [0,0,0, 1,0,0, 0,1,0]}, "output": {"width": 5000}})",
                    ErrorCode::invalid_scene, "$.output.width"},
        BadDocument{R"({"mesh": {"positions": [0,0,0, 1,0,0, 0,1,0]}, "output": {"msaa": 3}})",
                    ErrorCode::invalid_scene, "$.output.msaa"},
        BadDocument{
            R"({"mesh": {"positions": [0,0,0, 1,0,0, 0,1,0]}, "material": {"normal_y": "sideways"}})",
            ErrorCode::invalid_scene, "$.material.normal_y"},
        BadDocument{
            R"({"mesh": {"positions": [0,0,0, 1,0,0, 0,1,0]}, "lights": [{"type": "spot"}]})",
            ErrorCode::invalid_scene, "$.lights[0].type"},
        BadDocument{R"({"mesh": {"positions": [0,0,0, 1,0,0, 0,1,0]}, "camera": {"pitch": 100}})",
                    ErrorCode::invalid_scene, "$.camera.pitch"},
        BadDocument{R"({"mesh": {"positions": [0,0,0, 1,0,0, 0,1,0], "indices": [0,1,7]}})",
                    ErrorCode::unusable, "index_out_of_range"},
        BadDocument{R"({"mesh": {"positions": [0,0,0, 1e999,0,0, 0,1,0]}})", ErrorCode::malformed,
                    "JSON"},
        BadDocument{
            R"({"mesh": {"positions": [0,0,0, 1,0,0, 0,1,0]}, "basis": {"method": "magic"}})",
            ErrorCode::invalid_scene, "$.basis.method"},
        BadDocument{R"({"textures": {}})", ErrorCode::invalid_scene, "needs a mesh or a gltf"},
        BadDocument{
            R"({"mesh": {"positions": [0,0,0, 1,0,0, 0,1,0]}, "textures": {"normal": "data:image/png;base64,AAAA"}})",
            ErrorCode::unsupported_format, "$.textures.normal"},
        BadDocument{R"([1, 2)", ErrorCode::malformed, "JSON"}),
    // Stable test names (the default prints the struct's bytes, pointers included): the case's
    // index and the path it must name, e.g. SceneDocumentErrors.NamesThePath/4_output_width.
    [](const ::testing::TestParamInfo<BadDocument> &test) {
        std::string name = std::to_string(test.index) + "_";
        for (const char *c = test.param.path; *c != '\0'; ++c) {
            const bool word = std::isalnum(static_cast<unsigned char>(*c)) != 0;
            if (word || name.back() != '_') {
                name += word ? *c : '_';
            }
        }
        return name.back() == '_' ? name.substr(0, name.size() - 1) : name;
    });

TEST_P(SceneDocumentErrors, NamesThePath) {
    auto r = dot3::parse_scene_document(GetParam().json);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, GetParam().code) << r.error().message;
    EXPECT_NE(r.error().message.find(GetParam().path), std::string::npos) << r.error().message;
}

TEST(SceneDocument, GltfAsDataUriAndInlineObject) {
    GltfAsset a = quad();
    const std::string glb_b64 = dot3::test::base64(a.glb());
    auto r =
        dot3::parse_scene_document("{\"gltf\": \"data:model/gltf-binary;base64," + glb_b64 + "\"}");
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->scene.primitives.size(), 1u);
    json inline_doc = {{"gltf", json::parse(quad().gltf_with_data_uri())},
                       {"output", {{"width", 64}}}};
    auto r2 = dot3::parse_scene_document(inline_doc.dump());
    ASSERT_TRUE(r2) << r2.error().message;
    EXPECT_EQ(r2->options.width, 64);
}

TEST(SceneDocument, OverridesShareTheQueryParameterRules) {
    dot3::RenderOptions o;
    std::map<std::string, std::string, std::less<>> p = {
        {"size", "256"},          {"yaw", "30"}, {"view", "handedness"}, {"light", "0,0,-2"},
        {"background", "ff0000"}, {"msaa", "1"}};
    ASSERT_TRUE(dot3::apply_overrides(o, p));
    EXPECT_EQ(o.width, 256);
    EXPECT_EQ(o.height, 256);
    EXPECT_EQ(o.view, dot3::View::handedness);
    ASSERT_EQ(o.lights.size(), 1u);
    EXPECT_FLOAT_EQ(o.lights[0].direction[2], -1.0f);
    EXPECT_FLOAT_EQ(o.background[0], 1.0f);
    EXPECT_FLOAT_EQ(o.background[3], 1.0f);
    std::map<std::string, std::string, std::less<>> bad = {{"msaa", "3"}};
    auto s = dot3::apply_overrides(o, bad);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().code, ErrorCode::invalid_argument);
    std::map<std::string, std::string, std::less<>> unknown = {{"zoom", "2"}};
    EXPECT_FALSE(dot3::apply_overrides(o, unknown));
}

// --- format features ----------------------------------------------------------------------------

TEST(SceneInput, GlbAndDataUriGltfLoadTheSame) {
    GltfAsset a = asset_from_mesh(dot3::test::sphere(8, 4));
    auto glb = dot3::load_gltf(a.glb());
    auto text = dot3::load_gltf(bytes_of(a.gltf_with_data_uri()));
    ASSERT_TRUE(glb) << glb.error().message;
    ASSERT_TRUE(text) << text.error().message;
    EXPECT_EQ(glb->primitives[0].positions, text->primitives[0].positions);
    EXPECT_EQ(glb->primitives[0].indices, text->primitives[0].indices);
}

TEST(SceneInput, InterleavedNormalizedQuantizedAndSparse) {
    // POSITION as float, NORMAL as normalized bytes, TEXCOORD_0 as normalized unsigned shorts
    // (KHR_mesh_quantization), interleaved in one view with byteStride 20.
    GltfAsset a;
    a.json = {{"asset", {{"version", "2.0"}}},
              {"extensionsUsed", {"KHR_mesh_quantization"}},
              {"extensionsRequired", {"KHR_mesh_quantization"}},
              {"nodes", {{{"mesh", 0}}}},
              {"scenes", {{{"nodes", {0}}}}},
              {"accessors", json::array()},
              {"bufferViews", json::array()}};
    struct Vertex {
        float p[3];
        std::int8_t n[4];
        std::uint16_t uv[2];
        std::uint16_t pad[2];
    };
    static_assert(sizeof(Vertex) == 24);
    Vertex v[3] = {{{0, 0, 0}, {0, 0, 127, 0}, {0, 65535}, {0, 0}},
                   {{1, 0, 0}, {0, 0, 127, 0}, {65535, 65535}, {0, 0}},
                   {{0, 1, 0}, {0, 0, 127, 0}, {0, 0}, {0, 0}}};
    const int view = a.add_view(v, sizeof v, 24);
    a.json["accessors"] = {{{"bufferView", view},
                            {"byteOffset", 0},
                            {"componentType", 5126},
                            {"count", 3},
                            {"type", "VEC3"},
                            {"min", {0, 0, 0}},
                            {"max", {1, 1, 0}}},
                           {{"bufferView", view},
                            {"byteOffset", 12},
                            {"componentType", 5120},
                            {"normalized", true},
                            {"count", 3},
                            {"type", "VEC3"}},
                           {{"bufferView", view},
                            {"byteOffset", 16},
                            {"componentType", 5123},
                            {"normalized", true},
                            {"count", 3},
                            {"type", "VEC2"}}};
    // Sparse: move vertex 2 to (0, 2, 0).
    const std::uint8_t sparse_index[4] = {2, 0, 0, 0};
    const float sparse_value[3] = {0, 2, 0};
    const int iv = a.add_view(sparse_index, 4);
    const int vv = a.add_view(sparse_value, 12);
    a.json["accessors"][0]["sparse"] = {{"count", 1},
                                        {"indices", {{"bufferView", iv}, {"componentType", 5121}}},
                                        {"values", {{"bufferView", vv}}}};
    json attributes = {{"POSITION", 0}, {"NORMAL", 1}, {"TEXCOORD_0", 2}};
    json primitive = {{"attributes", attributes}};
    a.json["meshes"] = json::array({{{"primitives", json::array({primitive})}}});
    auto r = dot3::load_gltf(a.glb());
    ASSERT_TRUE(r) << r.error().message;
    const auto &p = r->primitives[0];
    EXPECT_FLOAT_EQ(p.positions[3], 1.0f);
    EXPECT_FLOAT_EQ(p.positions[7], 2.0f); // sparse
    EXPECT_FLOAT_EQ(p.normals[2], 1.0f);   // 127 / 127
    ASSERT_EQ(p.uvs.size(), 1u);
    EXPECT_FLOAT_EQ(p.uvs[0][1], 1.0f); // 65535 / 65535
    EXPECT_EQ(p.indices, (std::vector<std::uint32_t>{0, 1, 2}));
}

TEST(SceneInput, NodeTransformsAndMirroringFlipWinding) {
    GltfAsset a = quad();
    // Node 0: a parent translating by +5 in x; node 1: the mesh, mirrored in x.
    a.json["nodes"] = {{{"translation", {5, 0, 0}}, {"children", {1}}},
                       {{"mesh", 0}, {"scale", {-1, 1, 1}}}};
    a.json["scenes"] = {{{"nodes", {0}}}};
    auto r = dot3::load_gltf(a.glb());
    ASSERT_TRUE(r) << r.error().message;
    const auto &p = r->primitives[0];
    const auto orig = dot3::test::plane(1);
    EXPECT_FLOAT_EQ(p.positions[0], 5 - orig.positions[0]);
    // The winding was reversed so the triangle still faces its normal.
    const auto &i = p.indices;
    const float *a0 = &p.positions[i[0] * 3], *a1 = &p.positions[i[1] * 3],
                *a2 = &p.positions[i[2] * 3];
    const float cz = (a1[0] - a0[0]) * (a2[1] - a0[1]) - (a1[1] - a0[1]) * (a2[0] - a0[0]);
    EXPECT_GT(cz * p.normals[2], 0.0f);
}

TEST(SceneInput, StripsAndFansBecomeTrianglesPointsAreSkipped) {
    GltfAsset a = quad();
    json prim = a.json["meshes"][0]["primitives"][0];
    prim.erase("indices");
    json strip = prim, fan = prim, points = prim;
    strip["mode"] = 5;
    fan["mode"] = 6;
    points["mode"] = 0;
    a.json["meshes"][0]["primitives"] = {strip, fan, points};
    auto r = dot3::load_gltf(a.glb());
    ASSERT_TRUE(r) << r.error().message;
    ASSERT_EQ(r->primitives.size(), 2u);
    EXPECT_EQ(r->primitives[0].indices.size(), 6u); // 4 vertices as a strip: 2 triangles
    EXPECT_EQ(r->primitives[1].indices, (std::vector<std::uint32_t>{0, 1, 2, 0, 2, 3}));
    ASSERT_EQ(r->notes.size(), 1u);
    EXPECT_NE(r->notes[0].find("points and lines"), std::string::npos);
}

TEST(SceneInput, MaterialsLightsCameraAndTextureTransform) {
    GltfAsset a = asset_from_mesh(dot3::test::plane(1));
    const int tex = a.add_texture(dot3::test::solid_png(4, 4, 128, 128, 255));
    a.json["extensionsUsed"] = {"KHR_texture_transform", "KHR_lights_punctual"};
    a.json["materials"] = {
        {{"normalTexture",
          {{"index", tex},
           {"scale", 0.5},
           {"texCoord", 0},
           {"extensions", {{"KHR_texture_transform", {{"rotation", 1.5707963}}}}}}},
         {"pbrMetallicRoughness",
          {{"baseColorFactor", {0.5, 0.25, 1, 1}},
           {"metallicFactor", 0.0},
           {"roughnessFactor", 0.5}}},
         {"doubleSided", true},
         {"alphaMode", "MASK"}}};
    a.json["meshes"][0]["primitives"][0]["material"] = 0;
    a.json["extensions"] = {
        {"KHR_lights_punctual", {{"lights", {{{"type", "directional"}, {"intensity", 3}}}}}}};
    a.json["cameras"] = {
        {{"type", "perspective"}, {"perspective", {{"yfov", 0.5}, {"znear", 0.1}}}}};
    a.json["nodes"].push_back({{"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}},
                               {"rotation", {-0.7071068, 0, 0, 0.7071068}}});
    a.json["nodes"].push_back({{"camera", 0}, {"translation", {0, 0, 4}}});
    a.json["scenes"][0]["nodes"] = {0, 1, 2};
    auto r = dot3::load_gltf(a.glb());
    ASSERT_TRUE(r) << r.error().message;
    ASSERT_EQ(r->materials.size(), 1u);
    const auto &m = r->materials[0];
    EXPECT_EQ(m.normal_texture.texture, 0);
    EXPECT_FLOAT_EQ(m.normal_scale, 0.5f);
    EXPECT_NEAR(m.normal_texture.rotation, 1.5707963f, 1e-6f);
    EXPECT_TRUE(m.double_sided);
    EXPECT_EQ(m.alpha_mode, dot3::AlphaMode::mask);
    EXPECT_FLOAT_EQ(m.base_color[1], 0.25f);
    EXPECT_NEAR(m.specular[0], 0.04f, 1e-6f);
    EXPECT_NEAR(m.shininess, 2 / (0.25f * 0.25f) - 2, 1e-3f); // alpha = roughness^2 = 0.25
    ASSERT_EQ(r->textures.size(), 1u);
    EXPECT_EQ(r->textures[0].image.width, 4);
    ASSERT_EQ(r->lights.size(), 1u);
    EXPECT_FLOAT_EQ(r->lights[0].intensity, 3.0f);
    // -Z rotated -90 degrees about X points down: the light travels along -Y.
    EXPECT_NEAR(r->lights[0].direction[1], -1.0f, 1e-5f);
    ASSERT_EQ(r->cameras.size(), 1u);
    EXPECT_NEAR(r->cameras[0].yfov_degrees, 0.5f * 180 / float(M_PI), 1e-3f);
    EXPECT_FLOAT_EQ((*r->cameras[0].position)[2], 4.0f);
}

TEST(SceneInput, ExtensionIntegersPastIntsRangeAreIgnoredNotConverted) {
    // tinygltf converts a real with int(), undefined past int's range: the fuzzer's sanitizer
    // stops on "light": 1e10. Such an index names nothing and such a texCoord changes nothing.
    GltfAsset a = asset_from_mesh(dot3::test::plane(1));
    const int tex = a.add_texture(dot3::test::solid_png(4, 4, 128, 128, 255));
    a.json["extensionsUsed"] = {"KHR_texture_transform", "KHR_lights_punctual",
                                "KHR_materials_clearcoat"};
    a.json["materials"] = {
        {{"normalTexture",
          {{"index", tex},
           {"extensions", {{"KHR_texture_transform", {{"texCoord", 1e10}, {"rotation", 1.0}}}}}}},
         {"extensions",
          {{"KHR_materials_clearcoat",
            {{"clearcoatFactor", 1.0},
             {"clearcoatTexture", {{"index", 1e10}}},
             {"clearcoatRoughnessTexture", {{"index", tex}, {"texCoord", -3e9}}}}}}}}};
    a.json["meshes"][0]["primitives"][0]["material"] = 0;
    a.json["extensions"] = {
        {"KHR_lights_punctual", {{"lights", {{{"type", "directional"}, {"intensity", 3}}}}}}};
    a.json["nodes"].push_back({{"extensions", {{"KHR_lights_punctual", {{"light", 1e10}}}}}});
    a.json["scenes"][0]["nodes"] = {0, 1};
    auto r = dot3::load_gltf(a.glb());
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_TRUE(r->lights.empty());
    ASSERT_EQ(r->materials.size(), 1u);
    EXPECT_EQ(r->materials[0].normal_texture.texture, 0);
    EXPECT_EQ(r->materials[0].normal_texture.texcoord, 0);
    EXPECT_NEAR(r->materials[0].normal_texture.rotation, 1.0f, 1e-6f);
}

TEST(SceneInput, SeveralUvSets) {
    GltfAsset a = quad();
    std::vector<float> uv1 = {0, 0, 0.5f, 0, 0, 0.5f, 0.5f, 0.5f};
    a.json["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_1"] =
        a.add_accessor(uv1, "VEC2", 2);
    auto r = dot3::load_gltf(a.glb());
    ASSERT_TRUE(r) << r.error().message;
    ASSERT_EQ(r->primitives[0].uvs.size(), 2u);
    EXPECT_EQ(r->primitives[0].uvs[1], uv1);
}

TEST(SceneInput, NoNormalsMeansTangentsAreIgnored) {
    dot3::test::TestMesh m = dot3::test::plane(1);
    m.normals.clear();
    GltfAsset a = asset_from_mesh(m, true);
    auto r = dot3::load_gltf(a.glb());
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_TRUE(r->primitives[0].normals.empty());
    EXPECT_TRUE(r->primitives[0].tangents.empty());
}

} // namespace

namespace {

// A JPEG of w x h encoded by OpenImageIO (through dot3's PNG path there is no JPEG writer, so
// the test writes the markers of a minimal file by hand when it needs a hostile one).
std::vector<std::uint8_t> jpeg_markers(std::uint16_t w, std::uint16_t h, int scans) {
    std::vector<std::uint8_t> j = {0xff, 0xd8};
    // SOF2 (progressive), 8-bit, h x w, 1 component.
    j.insert(j.end(), {0xff, 0xc2, 0x00, 0x0b, 0x08, std::uint8_t(h >> 8), std::uint8_t(h),
                       std::uint8_t(w >> 8), std::uint8_t(w), 0x01, 0x01, 0x11, 0x00});
    for (int s = 0; s < scans; ++s) {
        j.insert(j.end(), {0xff, 0xda, 0x00, 0x08, 0x01, 0x01, 0x00, 0x00, 0x3f, 0x00, 0x12, 0x34});
    }
    j.insert(j.end(), {0xff, 0xd9});
    return j;
}

TEST(SceneInput, JpegWithAbsurdScanCountIsRefusedBeforeDecoding) {
    auto r = dot3::decode_image(jpeg_markers(16, 16, 5000));
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::too_large);
    EXPECT_NE(r.error().message.find("5000 scans"), std::string::npos) << r.error().message;
}

TEST(SceneInput, JpegHeaderClaimingHugeSizeIsRefused) {
    auto r = dot3::decode_image(jpeg_markers(60000, 60000, 1));
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::too_large);
}

TEST(SceneInput, CorruptJpegIsMalformed) {
    std::vector<std::uint8_t> j = {0xff, 0xd8, 0xff, 0xc0, 0xff, 0xff};
    auto r = dot3::decode_image(j);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::malformed);
}

} // namespace

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

namespace {

std::vector<std::uint8_t> oiio_png(int channels, const OIIO::TypeDesc &type, const void *pixels,
                                   int w, int h) {
    std::vector<unsigned char> out;
    OIIO::Filesystem::IOVecOutput proxy(out);
    auto writer = OIIO::ImageOutput::create("png", &proxy);
    OIIO::ImageSpec spec(w, h, channels, type);
    spec.attribute("oiio:UnassociatedAlpha",
                   1); // the pixels are straight alpha: write them as they are
    writer->open("x.png", spec);
    writer->write_image(type, pixels);
    writer->close();
    return {out.begin(), out.end()};
}

TEST(SceneInput, GreyGreyAlphaAndSixteenBitPngsDecode) {
    const std::uint8_t grey[4] = {0, 85, 170, 255};
    auto g = dot3::decode_image(oiio_png(1, OIIO::TypeDesc::UINT8, grey, 2, 2));
    ASSERT_TRUE(g) << g.error().message;
    EXPECT_EQ(g->at(1, 0)[0], 85);
    EXPECT_EQ(g->at(1, 0)[2], 85);
    EXPECT_EQ(g->at(1, 0)[3], 255);
    const std::uint8_t ga[8] = {10, 20, 30, 40, 50, 60, 70, 80};
    auto a = dot3::decode_image(oiio_png(2, OIIO::TypeDesc::UINT8, ga, 2, 2));
    ASSERT_TRUE(a) << a.error().message;
    EXPECT_EQ(a->at(0, 0)[1], 10);
    EXPECT_EQ(a->at(0, 0)[3], 20);
    const std::uint16_t rgb16[12] = {0, 65535, 32896, 0, 0, 0, 65535, 65535, 65535, 257, 514, 771};
    auto s = dot3::decode_image(oiio_png(3, OIIO::TypeDesc::UINT16, rgb16, 2, 2));
    ASSERT_TRUE(s) << s.error().message;
    EXPECT_EQ(s->at(0, 0)[1], 255);
    EXPECT_EQ(s->at(0, 0)[2], 128);
    EXPECT_EQ(s->at(1, 1)[2], 3);
}

TEST(SceneInput, RealJpegDecodes) {
    const std::string path = "/usr/share/assimp/models/LWO/LWO2/MappingModes/earthSpherical.jpg";
    std::ifstream in(path, std::ios::binary);
    ASSERT_TRUE(in) << path << " is missing: scripts/test installs assimp-testmodels";
    std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                    std::istreambuf_iterator<char>());
    auto r = dot3::decode_image(bytes);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_GT(r->width, 16);
    EXPECT_GT(r->height, 16);
}

// --- Material extensions ------------------------------------------------------------------------

TEST(SceneInput, SamplerWrapModesReachEveryTextureReference) {
    GltfAsset a = quad();
    const int t = a.add_texture(dot3::test::solid_png(4, 4, 200, 100, 50));
    a.json["samplers"] = {{{"wrapS", 33071}, {"wrapT", 33648}}};
    a.json["textures"][std::size_t(t)]["sampler"] = 0;
    a.json["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", t}}}}},
                            {"emissiveTexture", {{"index", t}}}}};
    a.json["meshes"][0]["primitives"][0]["material"] = 0;
    a.finish();
    auto scene = dot3::load_gltf(a.glb());
    ASSERT_TRUE(scene) << scene.error().message;
    const dot3::Material &m = scene->materials[0];
    EXPECT_EQ(m.base_color_texture.wrap_s, 33071); // CLAMP_TO_EDGE
    EXPECT_EQ(m.base_color_texture.wrap_t, 33648); // MIRRORED_REPEAT
    EXPECT_EQ(m.emissive_texture.wrap_s, 33071);
    // A value glTF does not define reads as REPEAT (the validator's finding says why).
    a.json["samplers"][0]["wrapS"] = 12345;
    scene = dot3::load_gltf(a.glb());
    ASSERT_TRUE(scene) << scene.error().message;
    EXPECT_EQ(scene->materials[0].base_color_texture.wrap_s, 10497);
}

TEST(SceneInput, SamplerFiltersAreReadAndUndefinedOnesDropped) {
    GltfAsset a = quad();
    const int t = a.add_texture(dot3::test::solid_png(4, 4, 200, 100, 50));
    a.json["samplers"] = {{{"minFilter", 9729}, {"magFilter", 9728}}};
    a.json["textures"][std::size_t(t)]["sampler"] = 0;
    a.json["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", t}}}}}}};
    a.json["meshes"][0]["primitives"][0]["material"] = 0;
    a.finish();
    auto scene = dot3::load_gltf(a.glb());
    ASSERT_TRUE(scene) << scene.error().message;
    EXPECT_EQ(scene->materials[0].base_color_texture.min_filter, 9729); // LINEAR
    EXPECT_EQ(scene->materials[0].base_color_texture.mag_filter, 9728); // NEAREST
    // A mipmapped value is a min filter only; one glTF does not define reads as none given.
    a.json["samplers"][0] = {{"minFilter", 9986}, {"magFilter", 9986}};
    scene = dot3::load_gltf(a.glb());
    ASSERT_TRUE(scene) << scene.error().message;
    EXPECT_EQ(scene->materials[0].base_color_texture.min_filter, 9986);
    EXPECT_EQ(scene->materials[0].base_color_texture.mag_filter, 0);
    a.json["samplers"][0] = {{"minFilter", 12345}};
    scene = dot3::load_gltf(a.glb());
    ASSERT_TRUE(scene) << scene.error().message;
    EXPECT_EQ(scene->materials[0].base_color_texture.min_filter, 0);
}

TEST(SceneInput, MaterialExtensionsAreReadAndTheOthersAreNoted) {
    GltfAsset a = quad();
    const int t = a.add_texture(dot3::test::solid_png(4, 4, 200, 100, 50));
    a.json["samplers"] = {{{"wrapS", 33071}}};
    a.json["textures"][std::size_t(t)]["sampler"] = 0;
    a.finish();
    a.json["buffers"][0]["uri"] =
        "data:application/octet-stream;base64," + dot3::test::base64(a.bin);
    const json transform = {{"KHR_texture_transform", {{"offset", {0.5, 0.0}}, {"texCoord", 1}}}};
    a.json["materials"] = {
        {{"extensions",
          {{"KHR_materials_unlit", json::object()},
           {"KHR_materials_ior", {{"ior", 2.0}}},
           {"KHR_materials_specular",
            {{"specularFactor", 0.5},
             {"specularColorFactor", {1.0, 0.5, 0.25}},
             {"specularTexture", {{"index", t}, {"texCoord", 1}}},
             {"specularColorTexture", {{"index", t}, {"extensions", transform}}}}}}}},
        {{"extensions",
          {{"KHR_materials_clearcoat",
            {{"clearcoatFactor", 0.75},
             {"clearcoatTexture", {{"index", t}}},
             {"clearcoatRoughnessFactor", 0.25},
             {"clearcoatRoughnessTexture", {{"index", t}}},
             {"clearcoatNormalTexture", {{"index", t}, {"scale", 0.5}}}}},
           {"KHR_materials_transmission",
            {{"transmissionFactor", 0.8}, {"transmissionTexture", {{"index", t}}}}},
           {"KHR_materials_sheen", {{"sheenColorFactor", {1.0, 1.0, 1.0}}}}}}}};
    a.json["meshes"][0]["primitives"][0]["material"] = 0;
    a.json["extensionsUsed"] = {"KHR_materials_unlit",        "KHR_materials_ior",
                                "KHR_materials_specular",     "KHR_materials_clearcoat",
                                "KHR_materials_transmission", "KHR_materials_sheen"};
    // Ones dot3 honours: it loads.
    a.json["extensionsRequired"] = {"KHR_materials_unlit", "KHR_materials_clearcoat",
                                    "KHR_materials_transmission"};
    auto scene = dot3::load_gltf(bytes_of(a.json.dump()));
    ASSERT_TRUE(scene) << scene.error().message;
    ASSERT_EQ(scene->materials.size(), 2u);
    const dot3::Material &m = scene->materials[0];
    EXPECT_TRUE(m.unlit);
    EXPECT_FLOAT_EQ(m.ior, 2.0f);
    EXPECT_FLOAT_EQ(m.specular_factor, 0.5f);
    EXPECT_FLOAT_EQ(m.specular_color_factor[1], 0.5f);
    EXPECT_FLOAT_EQ(m.specular_color_factor[2], 0.25f);
    // Each extension texture with its own texCoord, transform and sampler.
    EXPECT_GE(m.specular_texture.texture, 0);
    EXPECT_EQ(m.specular_texture.texcoord, 1);
    EXPECT_EQ(m.specular_texture.wrap_s, 33071);
    EXPECT_EQ(m.specular_color_texture.texture, m.specular_texture.texture); // one image, once
    EXPECT_EQ(m.specular_color_texture.texcoord, 1); // the transform's override
    EXPECT_FLOAT_EQ(m.specular_color_texture.offset[0], 0.5f);
    EXPECT_FALSE(m.has_clearcoat);
    const dot3::Material &c = scene->materials[1];
    EXPECT_FALSE(c.unlit);
    EXPECT_EQ(m.base_color_texture.wrap_s, 10497); // no texture: glTF's default, REPEAT
    EXPECT_FLOAT_EQ(c.ior, 1.5f);                  // glTF's default
    EXPECT_TRUE(c.has_clearcoat);
    EXPECT_FLOAT_EQ(c.clearcoat, 0.75f);
    EXPECT_FLOAT_EQ(c.clearcoat_roughness, 0.25f);
    EXPECT_GE(c.clearcoat_texture.texture, 0);
    EXPECT_GE(c.clearcoat_roughness_texture.texture, 0);
    EXPECT_GE(c.clearcoat_normal_texture.texture, 0);
    EXPECT_FLOAT_EQ(c.clearcoat_normal_scale, 0.5f);
    EXPECT_FLOAT_EQ(c.transmission, 0.8f);
    EXPECT_GE(c.transmission_texture.texture, 0);
    const auto noted = [&](const std::string &text) {
        for (const auto &n : scene->notes) {
            if (n.find(text) != std::string::npos) {
                return true;
            }
        }
        return false;
    };
    EXPECT_TRUE(noted("KHR_materials_sheen is not supported: rendered without it"));
    EXPECT_TRUE(noted("transmission approximated: environment only"));
    EXPECT_FALSE(noted("KHR_materials_clearcoat")) << "a supported extension is not noted";
    EXPECT_FALSE(noted("KHR_materials_specular"));
    EXPECT_FALSE(noted("KHR_materials_unlit"));
    // A required extension dot3 does not honour still refuses the file.
    a.json["extensionsRequired"] = {"KHR_materials_sheen"};
    expect_error(dot3::load_gltf(bytes_of(a.json.dump())), ErrorCode::unusable,
                 "KHR_materials_sheen");
}

} // namespace
