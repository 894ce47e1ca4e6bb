// dot3 tangents of a scene document: its mesh written as a glTF primitive with TANGENT (and its
// material and textures), its gltf written as that glTF alone would be; the result passes the
// Khronos glTF-Validator and loads back as what the document described.

#include "dot3/render.hpp"
#include "dot3/scene.hpp"
#include "dot3/tangents.hpp"

#include "gltf_builder.hpp"
#include "meshes.hpp"
#include "oracle.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>

namespace {

using nlohmann::json;

std::string png_uri(const std::vector<std::uint8_t> &png) {
    return "data:image/png;base64," + dot3::test::base64(png);
}

/// A unit quad facing +Z with u along +X and v down +Y (glTF's top-left UV origin), a
/// DirectX-style normal map, a material and render options.
json quad_document() {
    return {{"mesh",
             {{"positions", {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}},
              {"normals", {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1}},
              {"uvs", {0, 1, 1, 1, 1, 0, 0, 0}},
              {"indices", {0, 1, 2, 0, 2, 3}}}},
            {"textures",
             {{"normal", png_uri(dot3::test::solid_png(4, 4, 128, 64, 255))},
              {"base_color", png_uri(dot3::test::solid_png(4, 4, 200, 100, 50))},
              {"gloss", png_uri(dot3::test::solid_png(4, 4, 255, 255, 255))}}},
            {"material",
             {{"base_color", {0.5, 0.25, 1}},
              {"metallic", 0.25},
              {"roughness", 0.5},
              {"emissive", {2, 1, 0}},
              {"normal_scale", 0.75},
              {"normal_y", "down"},
              {"shininess", 16}}},
            {"lights", json::array({{{"type", "directional"}, {"direction", {0, 0, -1}}}})},
            {"camera", {{"yaw", 30}}}};
}

TEST(TangentsDocument, TheMeshBecomesAGltfPrimitiveWithTangentsMaterialAndTextures) {
    for (dot3::BasisMethod method : {dot3::BasisMethod::mikktspace, dot3::BasisMethod::seed}) {
        std::vector<std::string> notes;
        auto glb =
            dot3::add_tangents_to_document(quad_document().dump(), {}, method, {}, 1, &notes);
        ASSERT_TRUE(glb) << glb.error().message;
        const json report = dot3::test::khronos_report(*glb);
        ASSERT_TRUE(report.is_object()) << "validator gave no report";
        EXPECT_EQ(report["numErrors"], 0) << report.dump(1);

        auto scene = dot3::load_gltf(*glb);
        ASSERT_TRUE(scene) << scene.error().message;
        ASSERT_EQ(scene->primitives.size(), 1u);
        const auto &p = scene->primitives[0];
        ASSERT_EQ(p.vertex_count(), 4u);
        EXPECT_EQ(p.indices, (std::vector<std::uint32_t>{0, 1, 2, 0, 2, 3}));
        ASSERT_EQ(p.tangents.size(), 16u);
        for (std::size_t v = 0; v < 4; ++v) {
            // u grows along +X; v grows down -Y, so cross(N, T) = +Y is the bitangent with w = 1.
            EXPECT_NEAR(p.tangents[v * 4 + 0], 1, 1e-6) << v;
            EXPECT_NEAR(p.tangents[v * 4 + 1], 0, 1e-6) << v;
            EXPECT_NEAR(p.tangents[v * 4 + 2], 0, 1e-6) << v;
            EXPECT_EQ(p.tangents[v * 4 + 3], 1) << v;
        }

        const auto &m = scene->materials.at(std::size_t(p.material));
        EXPECT_NEAR(m.base_color[0], 0.5, 1e-6);
        EXPECT_NEAR(m.base_color[1], 0.25, 1e-6);
        EXPECT_NEAR(m.base_color[2], 1, 1e-6);
        EXPECT_NEAR(m.metallic, 0.25, 1e-6);
        EXPECT_NEAR(m.roughness, 0.5, 1e-6);
        // emissiveFactor (1, 0.5, 0) times KHR_materials_emissive_strength 2.
        EXPECT_NEAR(m.emissive[0], 2, 1e-6);
        EXPECT_NEAR(m.emissive[1], 1, 1e-6);
        EXPECT_NEAR(m.emissive[2], 0, 1e-6);
        EXPECT_NEAR(m.normal_scale, 0.75, 1e-6);
        EXPECT_FALSE(m.normal_y_down); // glTF has only green-up maps: the map itself was flipped
        ASSERT_GE(m.normal_texture.texture, 0);
        const auto &normal = scene->textures[std::size_t(m.normal_texture.texture)].image;
        EXPECT_EQ(normal.at(0, 0)[0], 128);
        EXPECT_EQ(normal.at(0, 0)[1], 255 - 64);
        EXPECT_EQ(normal.at(0, 0)[2], 255);
        ASSERT_GE(m.base_color_texture.texture, 0);
        const auto &base = scene->textures[std::size_t(m.base_color_texture.texture)].image;
        EXPECT_EQ(base.at(3, 3)[0], 200);
        EXPECT_EQ(base.at(3, 3)[1], 100);
        EXPECT_EQ(base.at(3, 3)[2], 50);
        EXPECT_LT(m.gloss_texture.texture, 0);

        EXPECT_EQ(notes,
                  (std::vector<std::string>{
                      "$.camera, $.lights: how to render, not part of the asset; not written",
                      "$.textures.gloss, $.material.shininess: glTF has no such material "
                      "field; not written to the GLB",
                      "$.textures.normal: written with its green flipped, since glTF reads "
                      "normal maps green-up (normal_y \"down\" in the document)"}));
    }
}

TEST(TangentsDocument, AMeshWithoutNormalsGetsTheFlatNormalsItsTangentsWereComputedAgainst) {
    json doc = quad_document();
    doc["mesh"].erase("normals");
    doc.erase("textures");
    auto glb = dot3::add_tangents_to_document(doc.dump());
    ASSERT_TRUE(glb) << glb.error().message;
    auto scene = dot3::load_gltf(*glb);
    ASSERT_TRUE(scene) << scene.error().message;
    const auto &p = scene->primitives.at(0);
    ASSERT_EQ(p.normals.size(), p.vertex_count() * 3);
    for (std::size_t v = 0; v < p.vertex_count(); ++v) {
        EXPECT_NEAR(p.normals[v * 3 + 2], 1, 1e-6) << v;
        EXPECT_NEAR(p.tangents[v * 4 + 0], 1, 1e-6) << v;
    }
}

TEST(TangentsDocument, TheGltfOfADocumentIsWrittenAsTheGltfAloneWouldBe) {
    auto asset = dot3::test::asset_from_mesh(dot3::test::sphere(16, 8));
    const auto model = asset.glb();
    auto alone = dot3::add_tangents(model);
    ASSERT_TRUE(alone) << alone.error().message;
    const json as_uri = {{"gltf", "data:model/gltf-binary;base64," + dot3::test::base64(model)},
                         {"output", {{"width", 64}}}};
    std::vector<std::string> notes;
    auto from_uri = dot3::add_tangents_to_document(as_uri.dump(), {}, dot3::BasisMethod::mikktspace,
                                                   {}, 1, &notes);
    ASSERT_TRUE(from_uri) << from_uri.error().message;
    EXPECT_EQ(*from_uri, *alone);
    EXPECT_EQ(notes, (std::vector<std::string>{
                         "$.output: how to render, not part of the asset; not written"}));

    const json inline_gltf = {{"gltf", json::parse(asset.gltf_with_data_uri())},
                              {"material", {{"base_color", {1, 0, 0}}}}};
    notes.clear();
    auto from_object = dot3::add_tangents_to_document(inline_gltf.dump(), {},
                                                      dot3::BasisMethod::mikktspace, {}, 1, &notes);
    ASSERT_TRUE(from_object) << from_object.error().message;
    auto a = dot3::load_gltf(*alone), b = dot3::load_gltf(*from_object);
    ASSERT_TRUE(a && b);
    EXPECT_EQ(a->primitives.at(0).tangents, b->primitives.at(0).tangents);
    EXPECT_EQ(notes, (std::vector<std::string>{
                         "$.gltf is written as it is: the document's textures and material, which "
                         "a render applies over it, are not"}));
}

TEST(TangentsDocument, ABadDocumentIsTheErrorARenderGives) {
    json doc = quad_document();
    doc["mesh"]["indices"] = {0, 1, 9};
    auto r = dot3::add_tangents_to_document(doc.dump());
    ASSERT_FALSE(r);
    auto render = dot3::parse_scene_document(doc.dump());
    ASSERT_FALSE(render);
    EXPECT_EQ(r.error().code, dot3::ErrorCode::unusable);
    EXPECT_EQ(r.error().message, render.error().message);
    EXPECT_NE(r.error().message.find("$.mesh.indices[2]"), std::string::npos);

    auto unknown = dot3::add_tangents_to_document(R"({"mesh": {"positions": [0,0,0]}, "x": 1})");
    ASSERT_FALSE(unknown);
    EXPECT_EQ(unknown.error().code, dot3::ErrorCode::invalid_scene);
}

} // namespace
