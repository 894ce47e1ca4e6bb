// Compressed and extended glTF as pipelines ship it: Draco and meshopt variants made here by
// gltf-transform's CLI (npm, tests/tools) from real assets (assimp-testmodels) and generated ones,
// each rendered beside its uncompressed original on the real EGL renderer; GPU instancing,
// WebP and KTX2 textures, material variants; tangents and lint on compressed input; hostile
// compressed streams answered with typed errors.

#include "dot3/lint.hpp"
#include "dot3/render.hpp"
#include "dot3/scene.hpp"
#include "dot3/tangents.hpp"

#include "gltf_builder.hpp"
#include "meshes.hpp"
#include "oracle.hpp"

#include <gtest/gtest.h>
#include <meshoptimizer.h>
#include <nlohmann/json.hpp>
#include <webp/encode.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
const fs::path kRoot = "/usr/share/assimp/models/glTF2";
const fs::path kWork = fs::path(DOT3_TEST_ARTIFACTS) / "compressed";

std::vector<std::uint8_t> read(const fs::path &p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write(const fs::path &p, const std::vector<std::uint8_t> &bytes) {
    std::ofstream(p, std::ios::binary)
        .write(reinterpret_cast<const char *>(bytes.data()), std::streamsize(bytes.size()));
}

// gltf-transform COMMAND IN OUT [ARGS] through node; true when it wrote OUT.
bool transform(const std::string &command, const fs::path &in, const fs::path &out,
               const std::string &args = "") {
    const std::string cli =
        DOT3_SOURCE_DIR "/tests/tools/node_modules/@gltf-transform/cli/bin/cli.js";
    const std::string line = "node " + cli + " " + command + " '" + in.string() + "' '" +
                             out.string() + "' " + args + " > '" + out.string() + ".log' 2>&1";
    return std::system(line.c_str()) == 0 && fs::exists(out);
}

// NOLINTNEXTLINE(bugprone-exception-escape): nlohmann::json members, moved only in tests
struct Glb {
    json gltf;
    std::vector<std::uint8_t> bin;
};

Glb split(const std::vector<std::uint8_t> &glb) {
    const auto u32 = [&](std::size_t at) {
        std::uint32_t v;
        std::memcpy(&v, glb.data() + at, 4);
        return v;
    };
    Glb out;
    const std::size_t json_length = u32(12);
    out.gltf = json::parse(glb.begin() + 20, glb.begin() + 20 + std::ptrdiff_t(json_length));
    const std::size_t next = 20 + json_length;
    if (next + 8 <= glb.size()) {
        out.bin.assign(glb.begin() + std::ptrdiff_t(next + 8),
                       glb.begin() + std::ptrdiff_t(next + 8 + u32(next)));
    }
    return out;
}

std::vector<std::uint8_t> join(const Glb &g) {
    return dot3::test::make_glb(g.gltf.dump(), g.bin);
}

dot3::RenderContext &context() {
    static auto c = dot3::RenderContext::create();
    EXPECT_TRUE(c) << c.error().message;
    return **c;
}

dot3::RenderOptions options() {
    dot3::RenderOptions o;
    o.width = o.height = 256;
    o.camera.yaw = 30;
    o.camera.pitch = 20;
    return o;
}

dot3::Result<dot3::Image>
render_bytes(const std::vector<std::uint8_t> &bytes,
             const std::map<std::string, std::string, std::less<>> &params = {}) {
    dot3::JobInput job;
    job.kind = dot3::JobInput::Kind::glb;
    job.body = bytes;
    job.params = params;
    auto doc = dot3::load_job(job);
    if (!doc) {
        return doc.error();
    }
    dot3::RenderOptions o = options();
    return dot3::render(context(), doc->scene, o);
}

// RMSE over all RGBA channels, in 8-bit levels.
double rmse(const dot3::Image &a, const dot3::Image &b) {
    EXPECT_EQ(a.rgba.size(), b.rgba.size());
    double sum = 0;
    for (std::size_t i = 0; i < a.rgba.size() && i < b.rgba.size(); ++i) {
        const double d = double(a.rgba[i]) - double(b.rgba[i]);
        sum += d * d;
    }
    return std::sqrt(sum / double(std::max<std::size_t>(a.rgba.size(), 1)));
}

std::size_t covered(const dot3::Image &a) {
    std::size_t n = 0;
    for (std::size_t i = 3; i < a.rgba.size(); i += 4) {
        n += a.rgba[i] > 0;
    }
    return n;
}

void save(const dot3::Image &image, const std::string &name) {
    auto png = dot3::encode_png(image);
    if (png) {
        write(kWork / (name + ".png"), *png);
    }
}

// A generated asset: a normal-mapped sphere (NORMAL, TEXCOORD_0, a texture).
std::vector<std::uint8_t> generated_sphere() {
    auto a = dot3::test::asset_from_mesh(dot3::test::sphere(24, 12));
    const int tex = a.add_texture(dot3::test::striped_normal_png());
    a.json["materials"] = {{{"normalTexture", {{"index", tex}}},
                            {"pbrMetallicRoughness", {{"baseColorFactor", {0.8, 0.5, 0.3, 1}}}}}};
    a.json["meshes"][0]["primitives"][0]["material"] = 0;
    return a.glb();
}

class Compressed : public ::testing::Test {
  protected:
    void SetUp() override {
        ASSERT_TRUE(fs::exists(kRoot)) << kRoot << " is missing: scripts/test installs it";
        fs::create_directories(kWork);
    }
};

// Each source through gltf-transform's draco, meshopt (its default quantization, and --level
// high; both use the octahedral filter) renders as the original does. RMSE in 8-bit levels at
// 256 x 256, measured on llvmpipe: box 0.42 / 0.01 / 0.01, engine 0.59 / 0.63 / 0.63, sphere
// 1.01 / 1.17 / 1.17 (draco / meshopt / meshopt high): quantization moves silhouette edges by a
// fraction of a pixel. The bound, 2.5, is about twice the worst.
TEST_F(Compressed, DracoAndMeshoptRenderLikeTheirOriginals) {
    write(kWork / "sphere.glb", generated_sphere());
    struct Source {
        fs::path path;
        const char *name;
    };
    const Source sources[] = {{kRoot / "BoxTextured-glTF-Binary/BoxTextured.glb", "box"},
                              {kRoot / "2CylinderEngine-glTF-Binary/2CylinderEngine.glb", "engine"},
                              {kWork / "sphere.glb", "sphere"}};
    struct Variant {
        const char *command, *args, *suffix;
        double max_rmse;
    };
    const Variant variants[] = {{"draco", "", "draco", 2.5},
                                {"meshopt", "", "meshopt", 2.5},
                                {"meshopt", "--level high", "meshopt-high", 2.5}};
    for (const auto &s : sources) {
        auto original = render_bytes(read(s.path));
        ASSERT_TRUE(original) << s.name << ": " << original.error().message;
        save(*original, std::string(s.name) + "-original");
        for (const auto &v : variants) {
            const fs::path out = kWork / (std::string(s.name) + "-" + v.suffix + ".glb");
            ASSERT_TRUE(transform(v.command, s.path, out, v.args)) << out << ".log";
            const auto bytes = read(out);
            const std::string text(bytes.begin(), bytes.end());
            EXPECT_NE(text.find(std::string(v.command) == "draco" ? "KHR_draco_mesh_compression"
                                                                  : "EXT_meshopt_compression"),
                      std::string::npos)
                << out;
            auto image = render_bytes(bytes);
            ASSERT_TRUE(image) << out << ": " << image.error().message;
            save(*image, std::string(s.name) + "-" + v.suffix);
            const double e = rmse(*original, *image);
            std::printf("%s %s: rmse %.3f\n", s.name, v.suffix, e);
            EXPECT_LT(e, v.max_rmse) << out;
            EXPECT_GT(covered(*image), 2000u) << out;
        }
    }
}

// assimp-testmodels' own Draco file (an older encoder, coarser quantization) beside the plain
// GLB: RMSE 1.55 measured, bound 3.5.
TEST_F(Compressed, ShippedDracoSampleRendersLikeThePlainOne) {
    auto plain = render_bytes(read(kRoot / "2CylinderEngine-glTF-Binary/2CylinderEngine.glb"));
    ASSERT_TRUE(plain);
    const fs::path gltf = kRoot / "draco/2CylinderEngine.gltf";
    dot3::JobInput job;
    job.kind = dot3::JobInput::Kind::gltf_json;
    job.body = read(gltf);
    job.files["2CylinderEngine.bin"] = read(kRoot / "draco/2CylinderEngine.bin");
    auto doc = dot3::load_job(job);
    ASSERT_TRUE(doc) << doc.error().message;
    auto o = options();
    auto image = dot3::render(context(), doc->scene, o);
    ASSERT_TRUE(image) << image.error().message;
    save(*image, "engine-shipped-draco");
    const double e = rmse(*plain, *image);
    std::printf("engine shipped draco: rmse %.3f\n", e);
    EXPECT_LT(e, 3.5);
}

// Six nodes sharing one mesh, and the same made EXT_mesh_gpu_instancing by gltf-transform (then
// meshopt-compressed, its instance attributes filtered): the same picture, all instances framed
// (RMSE 0.00 and 0.17 measured; bound 1).
TEST_F(Compressed, GpuInstancesAreDrawnAndFramed) {
    auto a = dot3::test::asset_from_mesh(dot3::test::sphere(16, 8, 0.4f));
    a.json["scenes"][0]["nodes"] = json::array();
    for (int i = 0; i < 6; ++i) {
        const double angle = i * 0.6;
        a.json["nodes"][std::size_t(i)] = {
            {"mesh", 0},
            {"translation", {i * 1.0 - 2.5, 0.3 * i, 0}},
            {"rotation", {0, std::sin(angle / 2), 0, std::cos(angle / 2)}},
            {"scale", {1, 1 + 0.2 * i, 1}}};
        a.json["scenes"][0]["nodes"].push_back(i);
    }
    write(kWork / "six.glb", a.glb());
    auto plain = render_bytes(read(kWork / "six.glb"));
    ASSERT_TRUE(plain) << plain.error().message;
    save(*plain, "six-nodes");
    ASSERT_TRUE(transform("instance", kWork / "six.glb", kWork / "six-instanced.glb", "--min 2"));
    ASSERT_TRUE(transform("meshopt", kWork / "six-instanced.glb",
                          kWork / "six-instanced-meshopt.glb", "--level high"));
    for (const char *name : {"six-instanced.glb", "six-instanced-meshopt.glb"}) {
        const auto bytes = read(kWork / name);
        ASSERT_NE(std::string(bytes.begin(), bytes.end()).find("EXT_mesh_gpu_instancing"),
                  std::string::npos);
        auto image = render_bytes(bytes);
        ASSERT_TRUE(image) << name << ": " << image.error().message;
        save(*image, name);
        const double e = rmse(*plain, *image);
        std::printf("%s: rmse %.3f\n", name, e);
        EXPECT_LT(e, 1.0) << name;
        auto scene = dot3::load_gltf(bytes);
        ASSERT_TRUE(scene);
        EXPECT_EQ(scene->primitives.size(), 6u) << name;
    }
}

// The filters and modes gltf-transform does not emit, encoded here with libmeshoptimizer's own
// encoder: instance TRANSLATION through the exponential filter, ROTATION through the quaternion
// filter (normalized shorts), and the indices as an index sequence (mode INDICES), all decoded into
// a fallback buffer without a uri. The same asset with plain float instances and indices is the
// reference (RMSE bound 1: 12-bit quaternions turn a sphere by a hundredth of a degree).
TEST_F(Compressed, MeshoptQuaternionExponentialAndIndexSequence) {
    const auto make = [](bool compressed) {
        auto a = dot3::test::asset_from_mesh(dot3::test::sphere(16, 8, 0.4f));
        std::vector<float> t, q;
        for (int i = 0; i < 5; ++i) {
            const float angle = 0.7f * float(i);
            for (float v : {float(i) - 2.0f, 0.25f * float(i), 0.1f}) {
                t.push_back(v);
            }
            for (float v : {std::sin(angle / 2), 0.0f, 0.0f, std::cos(angle / 2)}) {
                q.push_back(v);
            }
        }
        auto &node = a.json["nodes"][0];
        if (!compressed) {
            node["extensions"]["EXT_mesh_gpu_instancing"]["attributes"] = {
                {"TRANSLATION", a.add_accessor(t, "VEC3", 3)},
                {"ROTATION", a.add_accessor(q, "VEC4", 4)}};
            a.json["extensionsUsed"] = {"EXT_mesh_gpu_instancing"};
            return a.glb();
        }
        // Indices as they are, then re-pointed at the fallback buffer's decoded copy.
        const std::size_t index_accessor = a.json["meshes"][0]["primitives"][0]["indices"];
        const std::size_t index_view = a.json["accessors"][index_accessor]["bufferView"];
        const std::size_t index_count = a.json["accessors"][index_accessor]["count"];
        std::vector<std::uint32_t> indices(index_count);
        std::memcpy(indices.data(),
                    a.bin.data() + a.json["bufferViews"][index_view].value("byteOffset", 0),
                    index_count * 4);
        std::vector<std::uint32_t> exp(t.size()), quat(5 * 2);
        meshopt_encodeFilterExp(exp.data(), 5, 12, 15, t.data());
        meshopt_encodeFilterQuat(quat.data(), 5, 8, 12, q.data());
        meshopt_encodeVertexVersion(0);
        const auto encode_vertices = [](const void *data, std::size_t count, std::size_t size) {
            std::vector<unsigned char> out(meshopt_encodeVertexBufferBound(count, size));
            out.resize(meshopt_encodeVertexBuffer(out.data(), out.size(), data, count, size));
            return out;
        };
        std::vector<unsigned char> seq(meshopt_encodeIndexSequenceBound(index_count, 1u << 16));
        seq.resize(
            meshopt_encodeIndexSequence(seq.data(), seq.size(), indices.data(), index_count));
        const auto te = encode_vertices(exp.data(), 5, 12), qe = encode_vertices(quat.data(), 5, 8);
        const std::size_t t_at = 0, q_at = 60, i_at = 100, fallback = i_at + index_count * 4;
        const auto compressed_view = [&](const std::vector<unsigned char> &bytes, std::size_t at,
                                         std::size_t length, std::size_t stride, std::size_t count,
                                         const char *mode, const char *filter) {
            const int source = a.add_view(bytes.data(), bytes.size());
            json e = {
                {"buffer", 0},
                {"byteOffset", a.json["bufferViews"][std::size_t(source)].value("byteOffset", 0)},
                {"byteLength", bytes.size()},
                {"byteStride", stride},
                {"count", count},
                {"mode", mode}};
            if (filter != nullptr) {
                e["filter"] = filter;
            }
            a.json["bufferViews"].push_back({{"buffer", 1},
                                             {"byteOffset", at},
                                             {"byteLength", length},
                                             {"extensions", {{"EXT_meshopt_compression", e}}}});
            return a.json["bufferViews"].size() - 1;
        };
        const auto tv = compressed_view(te, t_at, 60, 12, 5, "ATTRIBUTES", "EXPONENTIAL");
        const auto qv = compressed_view(qe, q_at, 40, 8, 5, "ATTRIBUTES", "QUATERNION");
        const auto iv =
            compressed_view(seq, i_at, index_count * 4, 4, index_count, "INDICES", nullptr);
        a.json["bufferViews"][tv]["byteStride"] = 12;
        a.json["bufferViews"][qv]["byteStride"] = 8;
        a.json["accessors"][index_accessor]["bufferView"] = iv;
        a.json["accessors"].push_back(
            {{"bufferView", tv}, {"componentType", 5126}, {"count", 5}, {"type", "VEC3"}});
        a.json["accessors"].push_back({{"bufferView", qv},
                                       {"componentType", 5122},
                                       {"normalized", true},
                                       {"count", 5},
                                       {"type", "VEC4"}});
        node["extensions"]["EXT_mesh_gpu_instancing"]["attributes"] = {
            {"TRANSLATION", a.json["accessors"].size() - 2},
            {"ROTATION", a.json["accessors"].size() - 1}};
        a.finish();
        a.json["buffers"].push_back(
            {{"byteLength", fallback},
             {"extensions", {{"EXT_meshopt_compression", {{"fallback", true}}}}}});
        a.json["extensionsUsed"] = {"EXT_mesh_gpu_instancing", "EXT_meshopt_compression",
                                    "KHR_mesh_quantization"};
        a.json["extensionsRequired"] = {"EXT_meshopt_compression", "KHR_mesh_quantization"};
        return dot3::test::make_glb(a.json.dump(), a.bin);
    };
    const auto plain_glb = make(false), packed_glb = make(true);
    write(kWork / "filters-plain.glb", plain_glb);
    write(kWork / "filters-meshopt.glb", packed_glb);
    auto plain = render_bytes(plain_glb);
    ASSERT_TRUE(plain) << plain.error().message;
    auto packed = render_bytes(packed_glb);
    ASSERT_TRUE(packed) << packed.error().message;
    save(*packed, "filters-meshopt");
    const double e = rmse(*plain, *packed);
    std::printf("meshopt exponential + quaternion + index sequence: rmse %.3f\n", e);
    EXPECT_LT(e, 1.0);
    EXPECT_GT(covered(*packed), 2000u);
    auto scene = dot3::load_gltf(packed_glb);
    ASSERT_TRUE(scene) << scene.error().message;
    EXPECT_EQ(scene->primitives.size(), 5u);
}

std::vector<std::uint8_t> webp_of(const dot3::Image &image) {
    std::uint8_t *out = nullptr;
    const std::size_t n =
        WebPEncodeLosslessRGBA(image.rgba.data(), image.width, image.height, image.width * 4, &out);
    std::vector<std::uint8_t> bytes(out, out + n);
    WebPFree(out);
    return bytes;
}

// BoxTextured's PNG as a lossless WebP (EXT_texture_webp, required, no fallback): the same
// picture. KHR_texture_basisu: the fallback source is used; without one, 422 naming it.
TEST_F(Compressed, WebpTexturesDecodeAndBasisuFallsBack) {
    const auto original_bytes = read(kRoot / "BoxTextured-glTF-Binary/BoxTextured.glb");
    auto original = render_bytes(original_bytes);
    ASSERT_TRUE(original);
    Glb g = split(original_bytes);
    ASSERT_EQ(g.gltf["images"].size(), 1u);
    const auto &view = g.gltf["bufferViews"][g.gltf["images"][0]["bufferView"].get<std::size_t>()];
    const std::size_t at = view.value("byteOffset", 0), length = view["byteLength"];
    const std::vector<std::uint8_t> png(g.bin.begin() + std::ptrdiff_t(at),
                                        g.bin.begin() + std::ptrdiff_t(at + length));
    auto decoded = dot3::decode_image(png);
    ASSERT_TRUE(decoded);
    const auto webp = webp_of(*decoded);
    auto back = dot3::decode_image(webp);
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_EQ(back->rgba, decoded->rgba); // lossless

    const auto add_image = [](Glb &glb, const std::vector<std::uint8_t> &bytes, const char *mime) {
        glb.bin.resize((glb.bin.size() + 3) / 4 * 4);
        glb.gltf["bufferViews"].push_back(
            {{"buffer", 0}, {"byteOffset", glb.bin.size()}, {"byteLength", bytes.size()}});
        glb.bin.insert(glb.bin.end(), bytes.begin(), bytes.end());
        glb.gltf["buffers"][0]["byteLength"] = glb.bin.size();
        glb.gltf["images"].push_back(
            {{"bufferView", glb.gltf["bufferViews"].size() - 1}, {"mimeType", mime}});
        return int(glb.gltf["images"].size() - 1);
    };
    Glb w = g;
    const int wi = add_image(w, webp, "image/webp");
    w.gltf["textures"][0].erase("source");
    w.gltf["textures"][0]["extensions"]["EXT_texture_webp"] = {{"source", wi}};
    w.gltf["extensionsUsed"].push_back("EXT_texture_webp");
    w.gltf["extensionsRequired"].push_back("EXT_texture_webp");
    write(kWork / "box-webp.glb", join(w)); // a fuzz seed (tests/fuzz/corpus/gltf)
    auto image = render_bytes(join(w));
    ASSERT_TRUE(image) << image.error().message;
    EXPECT_LT(rmse(*original, *image), 0.01);

    // KTX2 bytes dot3 cannot transcode, with the PNG as fallback source: the PNG is shown.
    const std::vector<std::uint8_t> ktx2 = {0xAB, 'K',  'T',  'X',  ' ',  '2',
                                            '0',  0xBB, '\r', '\n', 0x1A, '\n'};
    Glb k = g;
    const int ki = add_image(k, ktx2, "image/ktx2");
    k.gltf["textures"][0]["extensions"]["KHR_texture_basisu"] = {{"source", ki}};
    k.gltf["extensionsUsed"].push_back("KHR_texture_basisu");
    auto fallback = render_bytes(join(k));
    ASSERT_TRUE(fallback) << fallback.error().message;
    EXPECT_LT(rmse(*original, *fallback), 0.01);
    k.gltf["textures"][0].erase("source");
    k.gltf["extensionsRequired"] = {"KHR_texture_basisu"};
    auto refused = dot3::load_gltf(join(k));
    ASSERT_FALSE(refused);
    EXPECT_EQ(refused.error().code, dot3::ErrorCode::unusable);
    EXPECT_NE(refused.error().message.find("textures[0] is KHR_texture_basisu"), std::string::npos)
        << refused.error().message;
}

// Two materials and KHR_materials_variants: the default, each variant by name or index, and an
// unknown name answered with the list.
TEST_F(Compressed, MaterialVariantsChooseTheMaterial) {
    auto a = dot3::test::asset_from_mesh(dot3::test::sphere(16, 8));
    a.json["materials"] = {
        {{"name", "red"}, {"pbrMetallicRoughness", {{"baseColorFactor", {1, 0, 0, 1}}}}},
        {{"name", "green"}, {"pbrMetallicRoughness", {{"baseColorFactor", {0, 1, 0, 1}}}}},
        {{"name", "blue"}, {"pbrMetallicRoughness", {{"baseColorFactor", {0, 0, 1, 1}}}}}};
    a.json["meshes"][0]["primitives"][0]["material"] = 0;
    a.json["meshes"][0]["primitives"][0]["extensions"]["KHR_materials_variants"] = {
        {"mappings", {{{"material", 1}, {"variants", {1}}}, {{"material", 2}, {"variants", {2}}}}}};
    a.json["extensions"]["KHR_materials_variants"] = {
        {"variants", {{{"name", "classic"}}, {{"name", "forest"}}, {{"name", "ocean"}}}}};
    a.json["extensionsUsed"] = {"KHR_materials_variants"};
    const auto glb = a.glb();
    write(kWork / "variants.glb", glb);
    // The centre pixel's dominant channel: red by default and for "classic" (it maps nothing).
    const auto dominant = [&](const std::map<std::string, std::string, std::less<>> &params) {
        auto image = render_bytes(glb, params);
        EXPECT_TRUE(image) << (image ? "" : image.error().message);
        if (!image) {
            return -1;
        }
        const std::uint8_t *p = image->at(image->width / 2, image->height / 2);
        return int(std::max_element(p, p + 3) - p);
    };
    EXPECT_EQ(dominant({}), 0);
    EXPECT_EQ(dominant({{"variant", "classic"}}), 0);
    EXPECT_EQ(dominant({{"variant", "forest"}}), 1);
    EXPECT_EQ(dominant({{"variant", "ocean"}}), 2);
    EXPECT_EQ(dominant({{"variant", "2"}}), 2);
    dot3::JobInput job;
    job.kind = dot3::JobInput::Kind::glb;
    job.body = glb;
    job.params["variant"] = "desert";
    auto unknown = dot3::load_job(job);
    ASSERT_FALSE(unknown);
    EXPECT_EQ(unknown.error().code, dot3::ErrorCode::unusable);
    EXPECT_NE(unknown.error().message.find("'classic', 'forest', 'ocean'"), std::string::npos)
        << unknown.error().message;
}

// dot3 tangents on Draco and meshopt input writes an uncompressed GLB that the Khronos validator
// passes; lint reads compressed input like any other.
TEST_F(Compressed, TangentsAndLintOnCompressedInput) {
    const fs::path box = kRoot / "BoxTextured-glTF-Binary/BoxTextured.glb";
    for (const char *command : {"draco", "meshopt"}) {
        const fs::path out = kWork / (std::string("box-tangents-") + command + ".glb");
        ASSERT_TRUE(transform(command, box, out));
        auto glb = dot3::add_tangents(read(out));
        ASSERT_TRUE(glb) << command << ": " << glb.error().message;
        const Glb parts = split(*glb);
        EXPECT_NE(parts.gltf["asset"]["extras"].value("dot3_decoded", "").find("decoded by dot3"),
                  std::string::npos)
            << parts.gltf.dump();
        json rest = parts.gltf; // everything but the note names no compression extension
        rest["asset"].erase("extras");
        const std::string text = rest.dump(); // KHR_mesh_quantization may stay
        EXPECT_EQ(text.find("KHR_draco_mesh_compression"), std::string::npos);
        EXPECT_EQ(text.find("EXT_meshopt_compression"), std::string::npos);
        const json report = dot3::test::khronos_report(*glb);
        ASSERT_FALSE(report.is_discarded()) << "validator did not run";
        EXPECT_EQ(report["numErrors"], 0) << command << ": " << report.dump(2);
        auto scene = dot3::load_gltf(*glb);
        ASSERT_TRUE(scene) << scene.error().message;
        ASSERT_FALSE(scene->primitives.empty());
        EXPECT_EQ(scene->primitives[0].tangents.size(), scene->primitives[0].vertex_count() * 4);
        auto compressed = dot3::load_gltf(read(out));
        ASSERT_TRUE(compressed);
        const auto report_lint = dot3::lint_scene(*compressed);
        EXPECT_TRUE(report_lint.ok()) << command;
    }
}

// Hostile compressed streams: truncated, lying counts, huge declared sizes. Each is a typed
// error naming the view or primitive, quickly.
TEST_F(Compressed, HostileStreamsAreRefusedQuickly) {
    const fs::path box = kRoot / "BoxTextured-glTF-Binary/BoxTextured.glb";
    ASSERT_TRUE(transform("draco", box, kWork / "hostile-draco.glb"));
    ASSERT_TRUE(transform("meshopt", box, kWork / "hostile-meshopt.glb"));
    const Glb draco = split(read(kWork / "hostile-draco.glb"));
    const Glb meshopt = split(read(kWork / "hostile-meshopt.glb"));
    struct Case {
        const char *name;
        Glb glb;
        dot3::ErrorCode code;
        const char *mention;
    };
    std::vector<Case> cases;
    const auto &dp = draco.gltf["meshes"][0]["primitives"][0];
    const std::size_t draco_view = dp["extensions"]["KHR_draco_mesh_compression"]["bufferView"];
    const std::size_t position = dp["attributes"]["POSITION"];
    {
        Glb g = draco; // the Draco stream cut short
        g.gltf["bufferViews"][draco_view]["byteLength"] =
            g.gltf["bufferViews"][draco_view]["byteLength"].get<std::size_t>() / 2;
        cases.push_back({"draco truncated", g, dot3::ErrorCode::unusable,
                         "meshes[0].primitives[0] KHR_draco_mesh_compression"});
    }
    {
        Glb g = draco; // bytes flipped in the middle of the stream
        const std::size_t at = g.gltf["bufferViews"][draco_view].value("byteOffset", 0);
        for (std::size_t i = 16; i < 48; ++i) {
            g.bin[at + i] ^= 0x5a;
        }
        cases.push_back(
            {"draco corrupt", g, dot3::ErrorCode::unusable, "KHR_draco_mesh_compression"});
    }
    {
        Glb g = draco; // declares fewer vertices than the stream holds
        for (const auto &[name, accessor] : dp["attributes"].items()) {
            g.gltf["accessors"][accessor.get<std::size_t>()]["count"] = 3;
        }
        cases.push_back(
            {"draco lying count", g, dot3::ErrorCode::unusable, "decodes to 24 vertices"});
    }
    {
        Glb g = draco; // declares fewer faces: refused from the stream's header, before decoding
        g.gltf["accessors"][dp["indices"].get<std::size_t>()]["count"] = 6;
        cases.push_back({"draco lying faces", g, dot3::ErrorCode::unusable,
                         "the Draco stream's header claims 12 faces"});
    }
    {
        Glb g = draco; // declares two billion vertices
        for (const auto &[name, accessor] : dp["attributes"].items()) {
            g.gltf["accessors"][accessor.get<std::size_t>()]["count"] = 2000000000;
        }
        cases.push_back({"draco huge count", g, dot3::ErrorCode::too_large, ""});
    }
    (void)position;
    std::size_t meshopt_view = 0;
    for (std::size_t i = 0; i < meshopt.gltf["bufferViews"].size(); ++i) {
        if (meshopt.gltf["bufferViews"][i].contains("extensions")) {
            meshopt_view = i;
            break;
        }
    }
    {
        Glb g = meshopt; // the compressed bytes cut short
        auto &e = g.gltf["bufferViews"][meshopt_view]["extensions"]["EXT_meshopt_compression"];
        e["byteLength"] = e["byteLength"].get<std::size_t>() / 2;
        cases.push_back(
            {"meshopt truncated", g, dot3::ErrorCode::unusable, "EXT_meshopt_compression: the"});
    }
    {
        Glb g = meshopt; // more elements than the view holds
        auto &e = g.gltf["bufferViews"][meshopt_view]["extensions"]["EXT_meshopt_compression"];
        e["count"] = e["count"].get<std::size_t>() * 64;
        cases.push_back(
            {"meshopt lying count", g, dot3::ErrorCode::unusable, "do not fit the view"});
    }
    {
        Glb g = meshopt; // a fallback buffer of a terabyte
        for (auto &b : g.gltf["buffers"]) {
            if (!b.contains("uri") && b.contains("extensions")) {
                b["byteLength"] = 1ull << 40;
            }
        }
        cases.push_back({"meshopt huge fallback", g, dot3::ErrorCode::too_large, ""});
    }
    for (const auto &c : cases) {
        const auto start = std::chrono::steady_clock::now();
        auto r = dot3::load_gltf(join(c.glb));
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        ASSERT_FALSE(r) << c.name;
        EXPECT_EQ(r.error().code, c.code) << c.name << ": " << r.error().message;
        EXPECT_NE(r.error().message.find(c.mention), std::string::npos)
            << c.name << ": " << r.error().message;
        EXPECT_LT(seconds, 5.0) << c.name; // a hang guard, not a speed test
    }
}

} // namespace
