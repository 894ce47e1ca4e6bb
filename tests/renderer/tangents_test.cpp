// dot3 tangents: TANGENT added, everything else unchanged, and the Khronos glTF-Validator
// (npm gltf-validator) finds no error in the result.

#include "dot3/basis.hpp"
#include "dot3/scene.hpp"
#include "dot3/tangents.hpp"

#include "gltf_builder.hpp"
#include "meshes.hpp"
#include "oracle.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <unistd.h>

namespace {

using nlohmann::json;

dot3::test::GltfAsset mirrored_asset() {
    // A mirror seam with shared vertices (needs splitting), a normal texture and a material.
    auto a =
        dot3::test::asset_from_mesh(dot3::test::plane(4, [](float x, float y, float &u, float &v) {
            u = std::fabs(x);
            v = (1 - y) / 2;
        }));
    const int tex = a.add_texture(dot3::test::solid_png(4, 4, 128, 128, 255));
    a.json["materials"] = {{{"normalTexture", {{"index", tex}}}, {"name", "keep me"}}};
    a.json["meshes"][0]["primitives"][0]["material"] = 0;
    a.json["meshes"][0]["name"] = "seam";
    return a;
}

TEST(Tangents, AddsTangentsAndPassesTheValidator) {
    for (dot3::BasisMethod method : {dot3::BasisMethod::mikktspace, dot3::BasisMethod::seed}) {
        auto input = mirrored_asset();
        auto r = dot3::add_tangents(input.glb(), {}, method);
        ASSERT_TRUE(r) << r.error().message;
        const json report = dot3::test::khronos_report(*r);
        ASSERT_FALSE(report.is_discarded()) << "validator did not run";
        EXPECT_EQ(report["numErrors"], 0) << report.dump(2);
        // Loads back with tangents and everything else in place.
        auto scene = dot3::load_gltf(*r);
        ASSERT_TRUE(scene) << scene.error().message;
        ASSERT_EQ(scene->primitives.size(), 1u);
        const auto &p = scene->primitives[0];
        ASSERT_EQ(p.tangents.size(), p.vertex_count() * 4);
        EXPECT_EQ(p.vertex_count(), 25u + 5u); // the 5 seam vertices are split
        EXPECT_EQ(p.name, "seam");
        ASSERT_EQ(scene->materials.size(), 1u);
        EXPECT_EQ(scene->materials[0].normal_texture.texture, 0);
        EXPECT_EQ(scene->textures[0].image.width, 4);
        for (std::size_t t = 0; t < p.indices.size() / 3; ++t) {
            float cx = 0;
            for (int c = 0; c < 3; ++c) {
                cx += p.positions[p.indices[t * 3 + std::size_t(c)] * 3];
            }
            for (int c = 0; c < 3; ++c) {
                EXPECT_EQ(p.tangents[p.indices[t * 3 + std::size_t(c)] * 4 + 3],
                          cx > 0 ? 1.0f : -1.0f);
            }
        }
    }
}

TEST(Tangents, UnsplitMeshKeepsItsVerticesAndGltfWithFiles) {
    auto a = dot3::test::asset_from_mesh(dot3::test::sphere(12, 6));
    a.finish();
    json j = a.json;
    j["buffers"][0]["uri"] = "sphere.bin";
    const std::string text = j.dump();
    dot3::FileMap files{{"sphere.bin", a.bin}};
    auto r = dot3::add_tangents(std::vector<std::uint8_t>(text.begin(), text.end()), files);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(dot3::test::khronos_report(*r)["numErrors"], 0);
    auto scene = dot3::load_gltf(*r);
    ASSERT_TRUE(scene) << scene.error().message;
    EXPECT_FALSE(scene->primitives[0].tangents.empty());
}

TEST(Tangents, NoNormalsGetsFlatNormalsWithItsTangents) {
    dot3::test::TestMesh m = dot3::test::plane(2);
    m.normals.clear();
    auto r = dot3::add_tangents(dot3::test::asset_from_mesh(m).glb());
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(dot3::test::khronos_report(*r)["numErrors"], 0);
    auto scene = dot3::load_gltf(*r);
    ASSERT_TRUE(scene);
    EXPECT_FALSE(scene->primitives[0].normals.empty());
    EXPECT_FALSE(scene->primitives[0].tangents.empty());
}

// A NORMAL of zero length or not finite takes the area-weighted normal of its triangles, as a
// render's does (the loader's rule): the TANGENT written is the one a render's basis computes
// against that normal, the GLB's NORMAL holds it, and a note says so.
TEST(Tangents, InvalidNormalsTakeTheRendersFallback) {
    constexpr int kSegments = 12;
    dot3::test::TestMesh mesh = dot3::test::sphere(kSegments, 6);
    // Off the equator and off u = 0, where a tangent against +Z (what a zero normal became) is
    // far from one against the surface's normal.
    const std::size_t zero = 2 * (kSegments + 1) + 2, nan = 3 * (kSegments + 1) + 5;
    std::fill_n(&mesh.normals[zero * 3], 3, 0.0f);
    mesh.normals[nan * 3 + 1] = std::nanf("");
    const auto input = dot3::test::asset_from_mesh(mesh).glb();
    // What a render computes: the loader's normals, then the basis.
    auto rendered = dot3::load_gltf(input);
    ASSERT_TRUE(rendered) << rendered.error().message;
    const auto &rp = rendered->primitives[0];
    auto basis = dot3::compute_basis({rp.positions, rp.normals, rp.uvs[0], rp.indices});
    ASSERT_TRUE(basis) << basis.error().message;
    for (dot3::BasisMethod method : {dot3::BasisMethod::mikktspace, dot3::BasisMethod::seed}) {
        std::vector<std::string> notes;
        auto r = dot3::add_tangents(input, {}, method, {}, 1, &notes);
        ASSERT_TRUE(r) << r.error().message;
        ASSERT_EQ(notes.size(), 1u);
        EXPECT_NE(notes[0].find("2 NORMALs are of zero length or not finite"), std::string::npos)
            << notes[0];
        // The input's NORMAL accessor stays in the file, unused (as every re-indexed accessor
        // does), so the validator still finds its NaN; the primitive's NORMAL is a new one.
        auto out = dot3::load_gltf(*r);
        ASSERT_TRUE(out) << out.error().message;
        const auto &p = out->primitives[0];
        EXPECT_TRUE(p.invalid_normals.empty());
        ASSERT_EQ(p.tangents.size(), p.vertex_count() * 4);
        for (const std::size_t v : {zero, nan}) {
            const float *n = &rp.normals[v * 3];
            const float *t = &p.tangents[v * 4];
            for (int k = 0; k < 3; ++k) {
                EXPECT_NEAR(p.normals[v * 3 + std::size_t(k)], n[k], 1e-6f) << "vertex " << v;
            }
            // Orthogonal to the fallback normal within 1e-5 (float rounding of unit vectors).
            EXPECT_NEAR(t[0] * n[0] + t[1] * n[1] + t[2] * n[2], 0.0f, 1e-5f) << "vertex " << v;
            if (method == dot3::BasisMethod::mikktspace) {
                for (int k = 0; k < 4; ++k) {
                    EXPECT_NEAR(t[k], basis->tangents[v * 4 + std::size_t(k)], 1e-5f)
                        << "vertex " << v << " component " << k;
                }
            }
        }
    }
}

TEST(Tangents, HostileInputIsRefused) {
    auto a = dot3::test::asset_from_mesh(dot3::test::plane(1));
    a.finish();
    a.json["buffers"][0]["uri"] = "../secret.bin";
    const std::string text = a.json.dump();
    auto r = dot3::add_tangents(std::vector<std::uint8_t>(text.begin(), text.end()));
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, dot3::ErrorCode::forbidden_uri);
}

} // namespace

namespace {

// An integer accessor's min/max outside int's range are written back as the numbers they were:
// tinygltf's writer casts them to int (undefined behaviour; on x86 they came out -2147483648).
TEST(Tangents, IntegerBoundsPastIntAreWrittenAsGiven) {
    for (const double big : {3.0e9, -1.0e300}) {
        auto input = mirrored_asset();
        const int indices = input.json["meshes"][0]["primitives"][0]["indices"];
        input.json["accessors"][indices]["min"] = {0};
        input.json["accessors"][indices]["max"] = {big};
        auto r = dot3::add_tangents(input.glb());
        ASSERT_TRUE(r) << r.error().message;
        std::uint32_t json_length = 0;
        std::memcpy(&json_length, r->data() + 12, 4);
        const json root =
            json::parse(r->begin() + 20, r->begin() + 20 + long(json_length), nullptr, false);
        ASSERT_FALSE(root.is_discarded());
        const auto &a = root["accessors"][indices];
        EXPECT_EQ(a["min"], json::array({0})) << a.dump();
        ASSERT_TRUE(a["max"].is_array()) << a.dump();
        EXPECT_EQ(a["max"][0].get<double>(), big) << a.dump();
        if (big == 3.0e9) {
            EXPECT_TRUE(a["max"][0].is_number_integer()) << a.dump();
        }
    }
}

TEST(Tangents, SkinnedAssetKeepsIntegerJointsAndItsAnimation) {
    // The bending cylinder has a UV seam: vertices are split, so JOINTS_0 and WEIGHTS_0 are
    // re-indexed too, and joints must stay unsigned integers.
    auto input = dot3::test::bending_cylinder(16, 4, 45);
    input.finish();
    auto r = dot3::add_tangents(input.glb(), {}, dot3::BasisMethod::mikktspace);
    ASSERT_TRUE(r) << r.error().message;
    const json report = dot3::test::khronos_report(*r);
    ASSERT_FALSE(report.is_discarded()) << "validator did not run";
    EXPECT_EQ(report["numErrors"], 0) << report.dump(2);
    auto scene = dot3::load_gltf(*r);
    ASSERT_TRUE(scene) << scene.error().message;
    ASSERT_TRUE(scene->rig);
    EXPECT_EQ(scene->rig->animations.size(), 1u);
    const auto &p = scene->primitives[0];
    EXPECT_EQ(p.joints.size(), p.vertex_count() * 4);
    EXPECT_EQ(p.tangents.size(), p.vertex_count() * 4);
}

} // namespace

// The CLI computes bases on every core: the GLB must be the bytes one thread writes, and
// write_tangents's pieces, concatenated, the GLB add_tangents returns.
TEST(Tangents, ThreadsAndPiecesGiveTheSameBytes) {
    auto mesh = dot3::test::torus(300, 150); // passes split at this size (kParallelMinimum)
    for (std::size_t v = 0; v < mesh.uvs.size() / 2; ++v) {
        if (mesh.uvs[v * 2] > 0.5f) {
            mesh.uvs[v * 2] = 1.0f - mesh.uvs[v * 2]; // a mirror seam: vertices split
        }
    }
    auto asset = dot3::test::asset_from_mesh(mesh);
    const int tex = asset.add_texture(dot3::test::solid_png(4, 4, 128, 128, 255));
    asset.json["materials"] = {{{"normalTexture", {{"index", tex}}}}};
    asset.json["meshes"][0]["primitives"][0]["material"] = 0;
    const auto glb = asset.glb();
    for (dot3::BasisMethod method : {dot3::BasisMethod::mikktspace, dot3::BasisMethod::seed}) {
        auto one = dot3::add_tangents(glb, {}, method, {}, 1);
        auto two = dot3::add_tangents(glb, {}, method, {}, 2);
        ASSERT_TRUE(one && two);
        EXPECT_GT(one->size(), glb.size());
        EXPECT_TRUE(*one == *two) << "2 threads wrote other bytes";
        std::vector<std::uint8_t> joined;
        int calls = 0;
        auto s = dot3::write_tangents(
            glb,
            [&](dot3::GlbPieces pieces) -> dot3::Status {
                ++calls;
                for (const auto &p : pieces) {
                    joined.insert(joined.end(), p.begin(), p.end());
                }
                return dot3::Ok{};
            },
            {}, method, {}, 2);
        ASSERT_TRUE(s) << s.error().message;
        EXPECT_EQ(calls, 1);
        EXPECT_TRUE(joined == *one) << "the pieces are not add_tangents's GLB";
        const json report = dot3::test::khronos_report(joined);
        ASSERT_FALSE(report.is_discarded()) << "validator did not run";
        EXPECT_EQ(report["numErrors"], 0) << report.dump(2);
    }
}

// A GLB's BIN chunk is read and written where it lies: the writer's pieces include the input's
// own bytes (not a copy of them), `parsed` is never called, and the GLB is add_tangents's.
TEST(Tangents, GlbBinChunkIsWrittenFromTheInput) {
    const auto glb = mirrored_asset().glb();
    for (dot3::BasisMethod method : {dot3::BasisMethod::mikktspace, dot3::BasisMethod::seed}) {
        auto expected = dot3::add_tangents(glb, {}, method);
        ASSERT_TRUE(expected) << expected.error().message;
        std::vector<std::uint8_t> joined;
        bool from_input = false;
        int parsed = 0;
        auto s = dot3::write_tangents(
            glb,
            [&](dot3::GlbPieces pieces) -> dot3::Status {
                for (const auto &p : pieces) {
                    from_input = from_input || (p.size() > 64 && p.data() > glb.data() &&
                                                p.data() + p.size() <= glb.data() + glb.size());
                    joined.insert(joined.end(), p.begin(), p.end());
                }
                return dot3::Ok{};
            },
            {}, method, {}, 1, nullptr, [&] { ++parsed; });
        ASSERT_TRUE(s) << s.error().message;
        EXPECT_EQ(parsed, 0) << "a GLB's input is read until it is written";
        EXPECT_TRUE(from_input) << "the BIN chunk was copied";
        EXPECT_TRUE(joined == *expected);
    }
}

// A model that holds its own buffers (a glTF with a data: URI buffer): once write_tangents says
// the input is parsed, it never reads it again: scribbling over the input there leaves the GLB
// add_tangents writes (so the CLI may drop its mapping's pages).
TEST(Tangents, InputIsNotReadOnceParsed) {
    const std::string gltf = mirrored_asset().gltf_with_data_uri();
    const std::vector<std::uint8_t> text(gltf.begin(), gltf.end());
    for (dot3::BasisMethod method : {dot3::BasisMethod::mikktspace, dot3::BasisMethod::seed}) {
        auto expected = dot3::add_tangents(text, {}, method);
        ASSERT_TRUE(expected) << expected.error().message;
        std::vector<std::uint8_t> input = text, joined;
        int parsed = 0;
        auto s = dot3::write_tangents(
            input,
            [&](dot3::GlbPieces pieces) -> dot3::Status {
                for (const auto &p : pieces) {
                    joined.insert(joined.end(), p.begin(), p.end());
                }
                return dot3::Ok{};
            },
            {}, method, {}, 1, nullptr,
            [&] {
                ++parsed;
                std::fill(input.begin(), input.end(), std::uint8_t(0xA5));
            });
        ASSERT_TRUE(s) << s.error().message;
        EXPECT_EQ(parsed, 1);
        EXPECT_TRUE(joined == *expected) << "the output read the input after it was parsed";
    }
}

// The TANGENT bytes of a GLB's first primitive (the GLB as write_tangents makes it: JSON, BIN).
std::vector<std::uint8_t> tangent_bytes(const std::vector<std::uint8_t> &glb) {
    const auto u32 = [&](std::size_t at) {
        return std::uint32_t(glb[at]) | std::uint32_t(glb[at + 1]) << 8 |
               std::uint32_t(glb[at + 2]) << 16 | std::uint32_t(glb[at + 3]) << 24;
    };
    const std::size_t json_length = u32(12);
    const json root = json::parse(glb.begin() + 20, glb.begin() + 20 + long(json_length));
    const std::size_t bin = 20 + json_length + 8;
    const int accessor = root["meshes"][0]["primitives"][0]["attributes"]["TANGENT"];
    const auto &a = root["accessors"][accessor];
    const auto &view = root["bufferViews"][int(a["bufferView"])];
    const std::size_t at = bin + view.value("byteOffset", 0u) + a.value("byteOffset", 0u);
    const std::size_t bytes = std::size_t(a["count"]) * 16;
    return {glb.begin() + long(at), glb.begin() + long(at + bytes)};
}

// Accessors read where they lie (tightly packed floats, 32-bit indices) and accessors read through
// the general path (strided floats, 16-bit indices) give the same tangents to the bit.
TEST(Tangents, PackedAndStridedAccessorsGiveTheSameTangents) {
    const auto packed = mirrored_asset();
    auto strided = mirrored_asset();
    auto &attributes = strided.json["meshes"][0]["primitives"][0]["attributes"];
    for (const char *name : {"POSITION", "NORMAL", "TEXCOORD_0"}) {
        const int old = attributes[name];
        const auto &a = strided.json["accessors"][old];
        const int components = a["type"] == "VEC2" ? 2 : 3;
        const std::size_t count = a["count"];
        const auto &view = strided.json["bufferViews"][int(a["bufferView"])];
        const std::size_t from = view.value("byteOffset", 0u);
        // Each element followed by 4 unused bytes.
        const std::size_t stride = std::size_t(components) * 4 + 4;
        std::vector<std::uint8_t> bytes(count * stride, 0xEE);
        for (std::size_t i = 0; i < count; ++i) {
            std::memcpy(&bytes[i * stride], &strided.bin[from + i * std::size_t(components) * 4],
                        std::size_t(components) * 4);
        }
        json copy = a;
        copy["bufferView"] = strided.add_view(bytes.data(), bytes.size(), int(stride));
        strided.json["accessors"].push_back(copy);
        attributes[name] = int(strided.json["accessors"].size()) - 1;
    }
    auto &primitive = strided.json["meshes"][0]["primitives"][0];
    {
        const auto &a = strided.json["accessors"][int(primitive["indices"])];
        const std::size_t count = a["count"];
        const auto &view = strided.json["bufferViews"][int(a["bufferView"])];
        const std::size_t from = view.value("byteOffset", 0u);
        std::vector<std::uint16_t> shorts(count);
        for (std::size_t i = 0; i < count; ++i) {
            std::uint32_t v = 0;
            std::memcpy(&v, &strided.bin[from + i * 4], 4);
            shorts[i] = std::uint16_t(v);
        }
        json copy = a;
        copy["componentType"] = 5123;
        copy["bufferView"] = strided.add_view(shorts.data(), shorts.size() * 2);
        strided.json["accessors"].push_back(copy);
        primitive["indices"] = int(strided.json["accessors"].size()) - 1;
    }
    auto packed_glb = packed;
    auto strided_glb = strided;
    for (dot3::BasisMethod method : {dot3::BasisMethod::mikktspace, dot3::BasisMethod::seed}) {
        auto one = dot3::add_tangents(packed_glb.glb(), {}, method);
        auto two = dot3::add_tangents(strided_glb.glb(), {}, method);
        ASSERT_TRUE(one) << one.error().message;
        ASSERT_TRUE(two) << two.error().message;
        const auto a = tangent_bytes(*one), b = tangent_bytes(*two);
        EXPECT_FALSE(a.empty());
        EXPECT_TRUE(a == b) << "strided accessors gave other tangents";
    }
}

// A writer's failure is write_tangents's answer.
TEST(Tangents, WriterErrorIsReturned) {
    auto s = dot3::write_tangents(mirrored_asset().glb(), [](dot3::GlbPieces) -> dot3::Status {
        return dot3::Error{dot3::ErrorCode::io_failed, "disk full"};
    });
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().code, dot3::ErrorCode::io_failed);
}
