// Lint: each finding on a purpose-built asset, and none on a clean, isotropic, unmirrored one.

#include "dot3/lint.hpp"

#include "meshes.hpp"
#include "seam_scene.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <regex>
#include <set>
#include <string>

namespace {

using dot3::Severity;

dot3::Scene scene_of(const dot3::test::TestMesh &m, bool normal_map = true) {
    dot3::Scene s;
    dot3::Primitive p;
    p.positions = m.positions;
    p.normals = m.normals;
    if (!m.uvs.empty()) {
        p.uvs = {m.uvs};
    }
    p.indices = m.indices;
    p.material = 0;
    s.primitives.push_back(p);
    dot3::Material mat;
    if (normal_map) {
        mat.normal_texture.texture = 0;
        dot3::Texture t;
        t.image.width = t.image.height = 1;
        t.image.rgba = {128, 128, 255, 255};
        s.textures.push_back(t);
    }
    s.materials.push_back(mat);
    return s;
}

const dot3::LintIssue *find(const dot3::LintReport &r, const std::string &code) {
    for (const auto &i : r.issues) {
        if (i.code == code) {
            return &i;
        }
    }
    return nullptr;
}

void with_tangents(dot3::Scene &s, float w = 1) {
    auto &p = s.primitives[0];
    p.tangents.clear();
    for (std::size_t v = 0; v < p.vertex_count(); ++v) {
        p.tangents.insert(p.tangents.end(), {1, 0, 0, w});
    }
}

// kLintCodes (the CLI's JUnit test cases) and the README's table of lint codes name the same
// codes, so a new check cannot be missing from either.
TEST(Lint, CodeTableIsTheReadmes) {
    std::ifstream readme(DOT3_SOURCE_DIR "/README.md");
    ASSERT_TRUE(readme) << "README.md not found";
    std::set<std::string> documented;
    const std::regex row(R"(^\| `([a-z_]+)` \| (error|warning|info)[ |])");
    for (std::string line; std::getline(readme, line);) {
        std::smatch m;
        if (std::regex_search(line, m, row)) {
            documented.insert(m[1]);
        }
    }
    const std::set<std::string> table(dot3::kLintCodes.begin(), dot3::kLintCodes.end());
    EXPECT_EQ(table.size(), dot3::kLintCodes.size()) << "a code is listed twice";
    EXPECT_EQ(documented, table);
}

TEST(Lint, CleanIsotropicUnmirroredMappingHasNoWarning) {
    dot3::Scene s = scene_of(dot3::test::plane(4));
    with_tangents(s);
    const auto r = dot3::lint_scene(s);
    EXPECT_TRUE(r.ok());
    EXPECT_EQ(r.errors, 0u);
    EXPECT_EQ(r.warnings, 0u);
    EXPECT_EQ(r.infos, 0u) << dot3::lint_json(r);
}

TEST(Lint, MirroredTrianglesAreListed) {
    const auto r = dot3::lint_scene(scene_of(
        dot3::test::plane(2, [](float x, float, float &u, float &) { u = std::fabs(x); })));
    const auto *i = find(r, "uv_mirrored");
    ASSERT_NE(i, nullptr) << dot3::lint_json(r);
    EXPECT_EQ(i->severity, Severity::warning);
    EXPECT_EQ(i->count, 4u); // the left half: 2 quads, 4 triangles
    EXPECT_EQ(i->triangles.size(), 4u);
}

TEST(Lint, DegenerateStretchedAndSkewedMappings) {
    // Stretched: u grows 8 times faster than v.
    auto stretched =
        dot3::lint_scene(scene_of(dot3::test::plane(2, [](float x, float y, float &u, float &v) {
            u = x * 4;
            v = -y / 2;
        })));
    ASSERT_NE(find(stretched, "uv_stretched"), nullptr) << dot3::lint_json(stretched);
    // Skewed: v follows u (u = x + y, v = -y): S and T at 135 degrees.
    auto skewed =
        dot3::lint_scene(scene_of(dot3::test::plane(2, [](float x, float y, float &u, float &v) {
            u = (x + y) / 2;
            v = -y / 2;
        })));
    ASSERT_NE(find(skewed, "uv_skewed"), nullptr) << dot3::lint_json(skewed);
    // Zero UV area, and zero geometric area.
    dot3::test::TestMesh m = dot3::test::plane(1);
    // Triangle 0 is (0, 2, 1): give vertices 1 and 2 vertex 0's UV.
    m.uvs[2] = m.uvs[0];
    m.uvs[3] = m.uvs[1];
    m.uvs[4] = m.uvs[0];
    m.uvs[5] = m.uvs[1];
    auto uvd = dot3::lint_scene(scene_of(m));
    ASSERT_NE(find(uvd, "uv_degenerate"), nullptr) << dot3::lint_json(uvd);
    dot3::test::TestMesh g = dot3::test::plane(1);
    g.positions[3] = g.positions[0], g.positions[4] = g.positions[1],
    g.positions[5] = g.positions[2];
    auto geo = dot3::lint_scene(scene_of(g));
    ASSERT_NE(find(geo, "geometry_degenerate"), nullptr) << dot3::lint_json(geo);
    // Custom thresholds: the stretched mapping passes when the limit is 10.
    dot3::LintThresholds lenient;
    lenient.stretch = 10;
    const auto lenient_report =
        dot3::lint_scene(scene_of(dot3::test::plane(2,
                                                    [](float x, float y, float &u, float &v) {
                                                        u = x * 4;
                                                        v = -y / 2;
                                                    })),
                         lenient);
    EXPECT_EQ(find(lenient_report, "uv_stretched"), nullptr);
}

TEST(Lint, TangentChecks) {
    dot3::Scene missing = scene_of(dot3::test::plane(1));
    const auto missing_report = dot3::lint_scene(missing); // find() points into it: keep it alive
    const auto *m = find(missing_report, "tangent_missing");
    ASSERT_NE(m, nullptr);
    EXPECT_EQ(m->severity, Severity::info);

    dot3::Scene invalid = scene_of(dot3::test::plane(1));
    with_tangents(invalid);
    invalid.primitives[0].tangents[0] = 2;    // not unit
    invalid.primitives[0].tangents[7] = 0.5f; // w not +-1
    const auto r = dot3::lint_scene(invalid);
    const auto *i = find(r, "tangent_invalid");
    ASSERT_NE(i, nullptr);
    EXPECT_EQ(i->severity, Severity::error);
    EXPECT_EQ(i->count, 2u);
    EXPECT_FALSE(r.ok());

    dot3::Scene mixed = scene_of(dot3::test::plane(1));
    with_tangents(mixed);
    mixed.primitives[0].tangents[3] = -1; // vertex 0's w
    const auto mixed_report = dot3::lint_scene(mixed);
    const auto *w = find(mixed_report, "tangent_w_inconsistent");
    ASSERT_NE(w, nullptr);
    EXPECT_EQ(w->count, 1u); // one triangle uses vertex 0
}

TEST(Lint, MissingUvsAndNormals) {
    dot3::test::TestMesh m = dot3::test::plane(1);
    m.uvs.clear();
    const auto r = dot3::lint_scene(scene_of(m));
    const auto *u = find(r, "uv_missing");
    ASSERT_NE(u, nullptr);
    EXPECT_EQ(u->severity, Severity::error);
    dot3::test::TestMesh n = dot3::test::plane(1);
    n.normals.clear();
    const auto normal_report = dot3::lint_scene(scene_of(n));
    const auto *nm = find(normal_report, "normal_missing");
    ASSERT_NE(nm, nullptr);
    EXPECT_EQ(nm->severity, Severity::warning);
}

TEST(Lint, ZeroLengthNormalsAreNormalInvalid) {
    dot3::test::TestMesh m = dot3::test::plane(2); // 9 vertices, 8 triangles
    dot3::Scene s = scene_of(m);
    // As the loader leaves a primitive whose NORMALs 4 (the centre, on triangles 1 to 6) and 8
    // (a corner, on triangle 7) were zero.
    s.primitives[0].invalid_normals = {4, 8};
    const auto r = dot3::lint_scene(s);
    const auto *n = find(r, "normal_invalid");
    ASSERT_NE(n, nullptr);
    EXPECT_EQ(n->severity, Severity::warning);
    EXPECT_EQ(n->count, 7u) << "triangles with a corner at vertex 4 or 8";
    EXPECT_EQ(n->triangles, (std::vector<std::size_t>{1, 2, 3, 4, 5, 6, 7}));
    EXPECT_EQ(n->message, "2 NORMALs are of zero length or not finite: each takes the "
                          "area-weighted normal of its triangles");
    EXPECT_EQ(find(dot3::lint_scene(scene_of(m)), "normal_invalid"), nullptr);
}

using dot3::test::kTilted;
using dot3::test::kTiltedGreenFlipped;
using dot3::test::seam_scene;

TEST(LintSeams, GreenFlippedOnOneSideIsVisible) {
    const auto r = dot3::lint_scene(seam_scene(kTilted, kTiltedGreenFlipped));
    const auto *seam = find(r, "seam_visible");
    ASSERT_NE(seam, nullptr);
    EXPECT_EQ(seam->severity, Severity::warning);
    // The seam edge x = 0 is shared by triangle 0 (the left quad's corners 0, 1, 2) and 3 (the
    // right quad's 4, 6, 7).
    EXPECT_EQ(seam->triangles, (std::vector<std::size_t>{0, 3}));
    EXPECT_EQ(seam->count, 2u);
    // (0.3, 0.3, 0.906) against (0.3, -0.3, 0.906), as 8-bit texels (0.302, +-0.302, 0.906):
    // 35.1 degrees apart.
    EXPECT_NE(seam->message.find("35.1 degrees"), std::string::npos) << seam->message;
    EXPECT_NE(seam->message.find("1 UV seam edges"), std::string::npos) << seam->message;
}

TEST(LintSeams, MatchingBakeIsNotReported) {
    EXPECT_EQ(find(dot3::lint_scene(seam_scene(kTilted, kTilted)), "seam_visible"), nullptr);
    // The same with MikkTSpace tangents instead of provided ones.
    EXPECT_EQ(find(dot3::lint_scene(seam_scene(kTilted, kTilted, false)), "seam_visible"), nullptr);
}

TEST(LintSeams, ComputedTangentsSeeTheMismatchToo) {
    EXPECT_NE(
        find(dot3::lint_scene(seam_scene(kTilted, kTiltedGreenFlipped, false)), "seam_visible"),
        nullptr);
}

TEST(LintSeams, ThresholdIsMaxSeam) {
    dot3::LintThresholds th;
    th.seam_degrees = 40;
    EXPECT_EQ(find(dot3::lint_scene(seam_scene(kTilted, kTiltedGreenFlipped), th), "seam_visible"),
              nullptr);
    th.seam_degrees = 30;
    EXPECT_NE(find(dot3::lint_scene(seam_scene(kTilted, kTiltedGreenFlipped), th), "seam_visible"),
              nullptr);
}

TEST(LintSeams, TheNormalMapIsSampledThroughItsTextureTransform) {
    // KHR_texture_transform scale 0.5 along u: the left quad reads u 0..0.2 and the right 0.3..0.5,
    // both in the map's left half, so both sides show the same bake. Read without the transform,
    // the right side would sample the green-flipped half and be reported.
    for (const bool provided : {true, false}) {
        auto s = seam_scene(kTilted, kTiltedGreenFlipped, provided);
        ASSERT_NE(find(dot3::lint_scene(s), "seam_visible"), nullptr);
        s.materials[0].normal_texture.scale = {0.5f, 1.0f};
        EXPECT_EQ(find(dot3::lint_scene(s), "seam_visible"), nullptr) << provided;
    }
}

TEST(LintSeams, AHardEdgeIsNotASeamToReport) {
    // Fold the right quad up to face +X: its normals differ, so the lighting is meant to jump.
    auto s = seam_scene(kTilted, kTiltedGreenFlipped);
    auto &p = s.primitives[0];
    for (std::size_t v = 4; v < 8; ++v) {
        p.positions[v * 3 + 2] = -p.positions[v * 3];
        p.positions[v * 3] = 0;
        p.normals[v * 3] = 1;
        p.normals[v * 3 + 2] = 0;
        p.tangents[v * 4] = 0;
        p.tangents[v * 4 + 2] = -1;
    }
    EXPECT_EQ(find(dot3::lint_scene(s), "seam_visible"), nullptr);
}

TEST(Lint, LoadErrorsBecomeFindings) {
    auto r = dot3::lint_load_error(
        {dot3::ErrorCode::unusable, "nonfinite: accessors[0] (POSITION) element 1 is NaN"});
    ASSERT_EQ(r.issues.size(), 1u);
    EXPECT_EQ(r.issues[0].code, "nonfinite");
    EXPECT_FALSE(r.ok());
    auto i = dot3::lint_load_error(
        {dot3::ErrorCode::unusable, "index_out_of_range: accessors[3] element 0 is 9"});
    EXPECT_EQ(i.issues[0].code, "index_out_of_range");
}

TEST(Lint, JsonReportShape) {
    const auto r = dot3::lint_scene(scene_of(
        dot3::test::plane(2, [](float x, float, float &u, float &) { u = std::fabs(x); })));
    auto j = nlohmann::json::parse(dot3::lint_json(r));
    EXPECT_TRUE(j["ok"].is_boolean());
    for (const char *k : {"errors", "warnings", "infos"}) {
        EXPECT_TRUE(j["summary"][k].is_number()) << k;
    }
    ASSERT_FALSE(j["issues"].empty());
    for (const char *k :
         {"code", "severity", "mesh", "primitive", "count", "triangles", "message"}) {
        EXPECT_TRUE(j["issues"][0].contains(k)) << k;
    }
}

} // namespace
