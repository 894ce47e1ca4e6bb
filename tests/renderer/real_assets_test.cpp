// Real-world glTF files that dot3 did not write: the Khronos samples and broken cases that
// Debian's assimp-testmodels package ships (scripts/test installs it).

#include "dot3/basis.hpp"
#include "dot3/image.hpp"
#include "dot3/render.hpp"
#include "dot3/scene.hpp"
#include "dot3/tangents.hpp"

#include "meshes.hpp"
#include "oracle.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>

namespace {

namespace fs = std::filesystem;
const fs::path kRoot = "/usr/share/assimp/models/glTF2";

std::vector<std::uint8_t> read(const fs::path &p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A glTF with the files it names from its folder, as the CLI gathers them.
dot3::Result<dot3::Scene> load(const fs::path &p) {
    const auto bytes = read(p);
    dot3::FileMap files;
    for (const auto &entry : fs::directory_iterator(p.parent_path())) {
        if (entry.is_regular_file() && entry.path() != p) {
            files.emplace(entry.path().filename().string(), read(entry.path()));
        }
    }
    return dot3::load_gltf(bytes, files);
}

class RealAssets : public ::testing::Test {
  protected:
    void SetUp() override {
        ASSERT_TRUE(fs::exists(kRoot))
            << kRoot << " is missing: scripts/test installs assimp-testmodels";
    }
};

TEST_F(RealAssets, SamplesLoad) {
    const char *samples[] = {"BoxTextured-glTF/BoxTextured.gltf",
                             "BoxTextured-glTF-Binary/BoxTextured.glb",
                             "BoxTextured-glTF-Embedded/BoxTextured.gltf",
                             "2CylinderEngine-glTF-Binary/2CylinderEngine.glb",
                             "BoxTexcoords-glTF/boxTexcoords.gltf",
                             "textureTransform/TextureTransformTest.gltf",
                             "cameras/Cameras.gltf",
                             "glTF-Sample-Models/AnimatedMorphCube-glTF/AnimatedMorphCube.gltf",
                             "simple_skin/simple_skin.gltf",
                             "draco/2CylinderEngine.gltf"}; // KHR_draco_mesh_compression
    for (const char *s : samples) {
        auto r = load(kRoot / s);
        ASSERT_TRUE(r) << s << ": " << r.error().message;
        EXPECT_FALSE(r->primitives.empty()) << s;
    }
    auto engine = load(kRoot / "2CylinderEngine-glTF-Binary/2CylinderEngine.glb");
    std::size_t triangles = 0;
    for (const auto &p : engine->primitives) {
        triangles += p.indices.size() / 3;
    }
    EXPECT_GT(triangles, 100000u);
    auto cameras = load(kRoot / "cameras/Cameras.gltf");
    EXPECT_FALSE(cameras->cameras.empty());
}

TEST_F(RealAssets, PrimitiveModesFromTheAssetGenerator) {
    int loaded = 0;
    for (const auto &entry :
         fs::directory_iterator(kRoot / "glTF-Asset-Generator/Mesh_PrimitiveMode")) {
        if (entry.path().extension() != ".gltf") {
            continue;
        }
        auto r = load(entry.path());
        ASSERT_TRUE(r) << entry.path() << ": " << r.error().message;
        ++loaded;
        // Points and lines are skipped with a note; triangles, strips and fans become triangles.
        for (const auto &p : r->primitives) {
            EXPECT_EQ(p.indices.size() % 3, 0u);
        }
        if (r->primitives.empty()) {
            EXPECT_FALSE(r->notes.empty()) << entry.path();
        }
    }
    EXPECT_GE(loaded, 10);
}

TEST_F(RealAssets, BrokenSamplesGetTypedErrors) {
    struct Case {
        const char *path;
        dot3::ErrorCode code;
        const char *mention;
    };
    const Case cases[] = {
        {"IndexOutOfRange/IndexOutOfRange.gltf", dot3::ErrorCode::unusable, "index_out_of_range"},
        {"IndexOutOfRange/AllIndicesOutOfRange.gltf", dot3::ErrorCode::unusable,
         "index_out_of_range"},
        {"RecursiveNodes/RecursiveNodes.gltf", dot3::ErrorCode::unusable, "reached twice"},
        {"BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb", dot3::ErrorCode::unusable,
         "nonfinite"},
    };
    for (const Case &c : cases) {
        auto r = load(kRoot / c.path);
        ASSERT_FALSE(r) << c.path;
        EXPECT_EQ(r.error().code, c.code) << c.path << ": " << r.error().message;
        EXPECT_NE(r.error().message.find(c.mention), std::string::npos)
            << c.path << ": " << r.error().message;
    }
    // The .bin the glTF names is not beside it.
    const auto bytes = read(kRoot / "MissingBin/BoxTextured.gltf");
    auto missing = dot3::load_gltf(bytes, {});
    ASSERT_FALSE(missing);
    EXPECT_EQ(missing.error().code, dot3::ErrorCode::missing_file);
    // Schema failures and wrong types are refused, never crash.
    for (const char *p : {"SchemaFailures/sceneWrongType.gltf", "wrongTypes/badArray.gltf",
                          "wrongTypes/badNumber.gltf", "TestNoRootNode/NoScene.gltf"}) {
        auto r = load(kRoot / p);
        if (!r) {
            EXPECT_NE(r.error().code, dot3::ErrorCode::internal) << p;
        }
    }
}

TEST_F(RealAssets, MikktspaceAgreesWithTheReferenceOnRealMeshes) {
    for (const char *s :
         {"BoxTextured-glTF-Binary/BoxTextured.glb", "ClearCoat-glTF/ClearCoatTest.gltf"}) {
        auto scene = load(kRoot / s);
        ASSERT_TRUE(scene) << s << ": " << scene.error().message;
        std::vector<double> angles;
        std::size_t sign_mismatches = 0;
        for (const auto &p : scene->primitives) {
            if (p.uvs.empty() || p.normals.empty()) {
                continue;
            }
            dot3::test::TestMesh m;
            m.positions = p.positions;
            m.normals = p.normals;
            m.uvs = p.uvs[0];
            m.indices = p.indices;
            for (std::size_t v = 0; v < m.vertex_count(); ++v) {
                float *n = &m.normals[v * 3];
                const float l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
                for (int k = 0; k < 3; ++k)
                    n[k] /= l; // the reference takes normals as given: give unit ones
            }
            std::string error;
            const auto ref = dot3::test::reference_mikktspace(m, error);
            ASSERT_TRUE(error.empty()) << error;
            auto b = dot3::compute_basis({m.positions, m.normals, m.uvs, m.indices}, {});
            ASSERT_TRUE(b);
            for (std::size_t k = 0; k < m.indices.size(); ++k) {
                const std::uint32_t v = b->indices[k];
                if (b->fallback[v]) {
                    continue;
                }
                const float *a = &b->tangents[v * 4], *r = &ref[k * 4];
                sign_mismatches += a[3] != r[3];
                const double cx = double(a[1]) * r[2] - double(a[2]) * r[1],
                             cy = double(a[2]) * r[0] - double(a[0]) * r[2],
                             cz = double(a[0]) * r[1] - double(a[1]) * r[0];
                const double d = double(a[0]) * r[0] + double(a[1]) * r[1] + double(a[2]) * r[2];
                angles.push_back(std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), d) * 180 /
                                 M_PI);
            }
        }
        ASSERT_FALSE(angles.empty()) << s;
        std::sort(angles.begin(), angles.end());
        const double p99 = angles[std::size_t(double(angles.size()) * 0.99)];
        std::printf("%-50s corners %7zu p99 %.5f max %.5f deg\n", s, angles.size(), p99,
                    angles.back());
        EXPECT_EQ(sign_mismatches, 0u) << s;
        EXPECT_LE(p99, 0.1) << s;
        EXPECT_LE(angles.back(), 1.0) << s;
    }
}

TEST_F(RealAssets, RenderAndTangentsOnRealAssets) {
    auto context = dot3::RenderContext::create();
    ASSERT_TRUE(context) << context.error().message;
    for (const char *s : {"BoxTextured-glTF-Binary/BoxTextured.glb",
                          "2CylinderEngine-glTF-Binary/2CylinderEngine.glb"}) {
        auto scene = load(kRoot / s);
        ASSERT_TRUE(scene);
        dot3::RenderOptions o;
        o.width = o.height = 128;
        o.camera.yaw = 30;
        o.camera.pitch = 20;
        auto image = dot3::render(**context, *scene, o);
        ASSERT_TRUE(image) << s << ": " << image.error().message;
        // The framed model covers a good part of the frame, and not all of it.
        std::size_t covered = 0;
        for (std::size_t i = 3; i < image->rgba.size(); i += 4) {
            covered += image->rgba[i] > 0;
        }
        const double share = double(covered) / (128.0 * 128.0);
        EXPECT_GT(share, 0.15) << s;
        EXPECT_LT(share, 0.95) << s;
        auto glb = dot3::add_tangents(read(kRoot / s));
        ASSERT_TRUE(glb) << s << ": " << glb.error().message;
        auto again = dot3::load_gltf(*glb);
        ASSERT_TRUE(again) << again.error().message;
        for (const auto &p : again->primitives) {
            if (!p.uvs.empty()) {
                EXPECT_EQ(p.tangents.size(), p.vertex_count() * 4) << s;
            }
        }
    }
}

TEST_F(RealAssets, AnimatedSamplesMoveOverTime) {
    // Khronos AnimatedMorphCube (two morph targets, a weights animation) and the glTF tutorial's
    // simple_skin (two joints, a rotation animation): frames at different times differ, the sheet
    // has its cells, and both basis.animate modes render.
    auto context = dot3::RenderContext::create();
    ASSERT_TRUE(context) << context.error().message;
    for (const char *s : {"glTF-Sample-Models/AnimatedMorphCube-glTF/AnimatedMorphCube.gltf",
                          "simple_skin/simple_skin.gltf"}) {
        auto scene = load(kRoot / s);
        ASSERT_TRUE(scene) << s;
        ASSERT_TRUE(scene->rig) << s;
        ASSERT_FALSE(scene->rig->animations.empty()) << s;
        const auto &a = scene->rig->animations[0];
        EXPECT_GT(a.end, a.start) << s;
        dot3::RenderOptions o;
        o.width = o.height = 64;
        // From the side: the framed camera follows each pose, so AnimatedMorphCube's face that
        // moves straight away from the default view would not show.
        o.camera.yaw = 30;
        o.time = a.start;
        auto first = dot3::render(**context, *scene, o);
        o.time = a.start + (a.end - a.start) / 4; // simple_skin is back at rest half way
        auto middle = dot3::render(**context, *scene, o);
        ASSERT_TRUE(first && middle) << s;
        std::size_t covered = 0;
        for (std::size_t i = 3; i < middle->rgba.size(); i += 4)
            covered += middle->rgba[i] > 0;
        EXPECT_GT(covered, 200u) << s << ": the model is in view";
        EXPECT_NE(first->rgba, middle->rgba) << s << ": the asset moves";
        o.animate = dot3::RenderOptions::Animate::recompute;
        EXPECT_TRUE(dot3::render(**context, *scene, o)) << s;
        o.time.reset();
        o.frames = 4;
        o.columns = 2;
        auto sheet = dot3::render(**context, *scene, o);
        ASSERT_TRUE(sheet) << s;
        EXPECT_EQ(sheet->width, 128);
        EXPECT_EQ(sheet->height, 128);
    }
}

} // namespace

namespace {

// The covered pixels' bounding box of a PNG, against a transparent background: its width and
// height as fractions of the image's, and whether it keeps off every edge.
struct Coverage {
    double width = 0, height = 0;
    bool off_the_edges = false;
};

Coverage coverage_of_png(const std::vector<std::uint8_t> &png) {
    auto image = dot3::decode_image(png);
    EXPECT_TRUE(image) << (image ? "" : image.error().message);
    if (!image) {
        return {};
    }
    int x0 = image->width, y0 = image->height, x1 = -1, y1 = -1;
    for (int y = 0; y < image->height; ++y) {
        for (int x = 0; x < image->width; ++x) {
            if (image->at(x, y)[3] > 0) {
                x0 = std::min(x0, x);
                x1 = std::max(x1, x);
                y0 = std::min(y0, y);
                y1 = std::max(y1, y);
            }
        }
    }
    if (x1 < 0) {
        return {};
    }
    return {double(x1 - x0 + 1) / image->width, double(y1 - y0 + 1) / image->height,
            x0 > 0 && y0 > 0 && x1 < image->width - 1 && y1 < image->height - 1};
}

} // namespace

TEST_F(RealAssets, FramingFills2CylinderEngineAlongItsLongerSide) {
    // Tight framing (docs/scene-document.md, "Framing"): the model's projection fills 95% of the
    // frame along the axis that limits it, whatever the view and the aspect ratio. The sphere
    // fit it replaced filled 79% of a square frame at yaw 30, pitch 20. Measured on the PNG, with
    // a tolerance of 5% of the frame for the rim pixels that coverage rounds either way.
    auto context = dot3::RenderContext::create();
    ASSERT_TRUE(context) << context.error().message;
    auto engine = load(kRoot / "2CylinderEngine-glTF-Binary/2CylinderEngine.glb");
    ASSERT_TRUE(engine) << engine.error().message;
    const std::pair<int, int> sizes[] = {{160, 160}, {240, 120}};
    const std::pair<float, float> views[] = {{0, 15},   {30, 20},   {90, 0},
                                             {-60, 45}, {180, -30}, {0, 90}};
    for (const auto &[width, height] : sizes) {
        for (const auto &[yaw, pitch] : views) {
            const std::string at = std::to_string(width) + "x" + std::to_string(height) + " yaw " +
                                   std::to_string(yaw) + " pitch " + std::to_string(pitch);
            dot3::RenderOptions o;
            o.width = width;
            o.height = height;
            o.camera.yaw = yaw;
            o.camera.pitch = pitch;
            auto image = dot3::render(**context, *engine, o);
            ASSERT_TRUE(image) << at << ": " << image.error().message;
            auto png = dot3::encode_png(*image);
            ASSERT_TRUE(png) << at;
            const Coverage c = coverage_of_png(*png);
            EXPECT_GE(std::max(c.width, c.height), 0.90) << at;
            EXPECT_LE(std::max(c.width, c.height), 0.97) << at << ": the margin is kept";
            EXPECT_TRUE(c.off_the_edges) << at;
        }
    }
}

TEST_F(RealAssets, AssetCameraOnlyWhenAsked) {
    // 2CylinderEngine's camera (node 81: a close-up, yfov 0.3143 rad) is used only with
    // camera=asset, and then exactly as the file places it; camera=asset:1 is past its one camera.
    auto context = dot3::RenderContext::create();
    ASSERT_TRUE(context) << context.error().message;
    auto engine = load(kRoot / "2CylinderEngine-glTF-Binary/2CylinderEngine.glb");
    ASSERT_TRUE(engine) << engine.error().message;
    ASSERT_EQ(engine->cameras.size(), 1u);
    dot3::RenderOptions framed;
    framed.width = framed.height = 96;
    dot3::RenderOptions asked = framed;
    asked.asset_camera = 0;
    // The node's matrix: eye its translation, looking down its -Z, up its +Y.
    dot3::RenderOptions by_hand = framed;
    by_hand.camera.position = dot3::Vec3f{1005.9874f, 766.31708f, 953.34558f};
    by_hand.camera.target =
        dot3::Vec3f{1005.9874f - 0.62469518f, 766.31708f - 0.46852115f, 953.34558f - 0.624695f};
    by_hand.camera.up = {-0.33129436f, 0.88345230f, -0.33129460f};
    by_hand.camera.yfov_degrees = float(0.3143463730812073 * 180 / M_PI);
    auto a = dot3::render(**context, *engine, framed);
    auto b = dot3::render(**context, *engine, asked);
    auto c = dot3::render(**context, *engine, by_hand);
    ASSERT_TRUE(a && b && c);
    EXPECT_NE(a->rgba, b->rgba) << "the default is the framed orbit camera";
    std::size_t differing = 0;
    for (std::size_t i = 0; i < b->rgba.size(); ++i) {
        differing += std::abs(int(b->rgba[i]) - int(c->rgba[i])) > 2;
    }
    EXPECT_LE(differing, b->rgba.size() / 1000) << "camera=asset is the file's camera";
    // The close-up crops the model: it touches the frame's edges.
    auto png = dot3::encode_png(*b);
    ASSERT_TRUE(png);
    EXPECT_FALSE(coverage_of_png(*png).off_the_edges);
    asked.asset_camera = 1;
    auto past = dot3::render(**context, *engine, asked);
    ASSERT_FALSE(past);
    EXPECT_EQ(past.error().code, dot3::ErrorCode::unusable);
    EXPECT_NE(past.error().message.find("camera=asset:1: the asset has 1 camera"),
              std::string::npos)
        << past.error().message;
}
