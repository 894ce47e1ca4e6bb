// Animation: keyframe sampling against hand-computed values, the deck's basis interpolation
// against exact slerp and lengths, skinned bases against bases recomputed from the deformed mesh,
// morph targets with and without TANGENT deltas, and frame sheets — on the real EGL renderer.

#include "dot3/animation.hpp"
#include "dot3/basis.hpp"
#include "dot3/image.hpp"
#include "dot3/render.hpp"

#include "gltf_builder.hpp"
#include "meshes.hpp"
#include "shared_context.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>

namespace {

using dot3::AnimationSampler;
using dot3::Image;
using dot3::RenderOptions;
using dot3::Scene;

constexpr double kPi = 3.14159265358979323846;

dot3::RenderContext &context() {
    return dot3::test::shared_context();
}

Scene load(dot3::test::GltfAsset asset) {
    asset.finish();
    auto s = dot3::load_gltf(asset.glb());
    EXPECT_TRUE(s) << s.error().message;
    return std::move(s.value());
}

Image draw(const Scene &scene, const RenderOptions &o) {
    auto image = dot3::render(context(), scene, o);
    EXPECT_TRUE(image) << image.error().message;
    return image ? std::move(image.value()) : Image{};
}

// Writes a test's image where a person can look at it: DOT3_TEST_OUTPUT, default the build's
// test-artifacts/ (never the working tree, whatever directory the test runs in).
void save(const Image &image, const std::string &name) {
    const char *dir = std::getenv("DOT3_TEST_OUTPUT");
    const std::string folder = dir ? dir : DOT3_TEST_ARTIFACTS;
    std::error_code ignored;
    std::filesystem::create_directories(folder, ignored);
    const std::string path = folder + "/" + name + ".png";
    if (auto png = dot3::encode_png(image)) {
        std::ofstream(path, std::ios::binary)
            .write(reinterpret_cast<const char *>(png->data()), std::streamsize(png->size()));
    }
}

const std::uint8_t *pixel(const Image &im, int x, int y) {
    return &im.rgba[(std::size_t(y) * std::size_t(im.width) + std::size_t(x)) * 4];
}

int max_difference(const Image &a, const Image &b) {
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    int d = 0;
    for (std::size_t i = 0; i < a.rgba.size() && i < b.rgba.size(); ++i) {
        d = std::max(d, std::abs(int(a.rgba[i]) - int(b.rgba[i])));
    }
    return d;
}

RenderOptions options(int size = 96) {
    RenderOptions o = dot3::default_options();
    o.shading = dot3::Shading::dot3; // the expected values are the DOT3 equation's
    o.width = o.height = size;
    o.camera.position = dot3::Vec3f{0, 0.5f, 7};
    o.camera.target = dot3::Vec3f{0, 0.5f, 0};
    return o;
}

double angle_degrees(const float *a, const float *b) {
    const double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    const double la = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]),
                 lb = std::sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
    return std::acos(std::clamp(d / (la * lb), -1.0, 1.0)) * 180 / kPi;
}

AnimationSampler sampler(AnimationSampler::Interpolation mode, std::vector<float> times,
                         std::vector<float> values, int width = 1) {
    AnimationSampler s;
    s.interpolation = mode;
    s.times = std::move(times);
    s.values = std::move(values);
    s.width = width;
    return s;
}

float at(const AnimationSampler &s, float t) {
    float v = 0;
    dot3::sample(s, t, false, &v);
    return v;
}

TEST(Sampler, LinearInterpolatesAndHoldsTheEnds) {
    const auto s = sampler(AnimationSampler::Interpolation::linear, {0, 1, 3}, {2, 4, 10});
    EXPECT_FLOAT_EQ(at(s, 0.5f), 3);
    EXPECT_FLOAT_EQ(at(s, 2), 7);
    EXPECT_FLOAT_EQ(at(s, 1), 4);
    EXPECT_FLOAT_EQ(at(s, -1), 2);
    EXPECT_FLOAT_EQ(at(s, 5), 10);
    const auto v3 =
        sampler(AnimationSampler::Interpolation::linear, {0, 2}, {0, 0, 0, 2, -4, 6}, 3);
    float out[3];
    dot3::sample(v3, 0.5f, false, out);
    EXPECT_FLOAT_EQ(out[0], 0.5f);
    EXPECT_FLOAT_EQ(out[1], -1);
    EXPECT_FLOAT_EQ(out[2], 1.5f);
}

TEST(Sampler, StepHoldsEachKeyUntilTheNext) {
    const auto s = sampler(AnimationSampler::Interpolation::step, {0, 1, 3}, {2, 4, 10});
    EXPECT_FLOAT_EQ(at(s, 0.99f), 2);
    EXPECT_FLOAT_EQ(at(s, 1), 4);
    EXPECT_FLOAT_EQ(at(s, 2.9f), 4);
    EXPECT_FLOAT_EQ(at(s, 3), 10);
}

TEST(Sampler, CubicSplineIsTheHermiteOfGltfAppendixC) {
    // Keys at 0 and 2: value 1 with out-tangent 2, value 3 with in-tangent -1 (in, value, out).
    const auto s =
        sampler(AnimationSampler::Interpolation::cubic_spline, {0, 2}, {0, 1, 2, -1, 3, 0});
    // u = 0.5, dt = 2: 0.5*1 + 0.125*2*2 + 0.5*3 + (-0.125)*2*(-1) = 2.75
    EXPECT_NEAR(at(s, 1), 2.75f, 1e-6f);
    // u = 0.25: h00 = 0.84375, h10 = 0.140625, h01 = 0.15625, h11 = -0.046875
    EXPECT_NEAR(at(s, 0.5f), 0.84375f * 1 + 0.140625f * 2 * 2 + 0.15625f * 3 + -0.046875f * 2 * -1,
                1e-6f);
    EXPECT_FLOAT_EQ(at(s, 0), 1);
    EXPECT_FLOAT_EQ(at(s, 2), 3);
    EXPECT_FLOAT_EQ(at(s, 9), 3);
}

TEST(Sampler, RotationSlerpsAlongTheShorterArc) {
    const float h = float(std::sin(kPi / 4)), c = float(std::cos(kPi / 4));
    for (float sign : {1.0f, -1.0f}) { // q and -q are the same rotation
        const auto s = sampler(AnimationSampler::Interpolation::linear, {0, 1},
                               {0, 0, 0, 1, 0, 0, sign * h, sign * c}, 4);
        float q[4];
        dot3::sample(s, 0.5f, true, q);
        EXPECT_NEAR(q[0], 0, 1e-6);
        EXPECT_NEAR(q[1], 0, 1e-6);
        EXPECT_NEAR(std::fabs(q[2]), std::sin(kPi / 8), 1e-6) << "45 degrees about Z";
        EXPECT_NEAR(std::fabs(q[3]), std::cos(kPi / 8), 1e-6);
        EXPECT_GT(q[2] * q[3], 0) << "the same rotation either way";
        dot3::sample(s, 0.25f, true, q);
        EXPECT_NEAR(std::fabs(q[2]), std::sin(kPi / 16), 1e-6) << "uniform angular speed";
    }
}

// The deck's interpolation of keyframed bases: lerp, normalize, rescale by the lerped length.
TEST(BasisInterpolation, LerpNormalizeRescaleAgainstExactSlerpAndLengths) {
    for (double theta_deg : {20.0, 60.0}) {
        const double theta = theta_deg * kPi / 180;
        double worst = 0;
        for (int i = 0; i <= 20; ++i) {
            const float u = float(i) / 20;
            // Unit vectors: the direction against slerp's (angle u * theta).
            const auto r = dot3::interpolate_basis_vector(
                {1, 0, 0}, {float(std::cos(theta)), float(std::sin(theta)), 0}, u);
            const double got = std::atan2(r[1], r[0]) * 180 / kPi;
            worst = std::max(worst, std::fabs(got - u * theta_deg));
            EXPECT_NEAR(std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]), 1.0, 1e-6);
            // Lengths 1 and 3: the result's length is the lerped length, exactly.
            const auto s = dot3::interpolate_basis_vector(
                {1, 0, 0}, {3 * float(std::cos(theta)), 3 * float(std::sin(theta)), 0}, u);
            EXPECT_NEAR(std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]), (1 - u) * 1 + u * 3,
                        1e-5);
        }
        // Stated bounds of lerp-normalize against slerp: 0.05 degrees for keys 20 degrees apart,
        // 1.2 degrees for 60; exact at the midpoint.
        EXPECT_LT(worst, theta_deg == 20 ? 0.05 : 1.2) << theta_deg;
        const auto mid = dot3::interpolate_basis_vector(
            {1, 0, 0}, {float(std::cos(theta)), float(std::sin(theta)), 0}, 0.5f);
        EXPECT_NEAR(std::atan2(mid[1], mid[0]) * 180 / kPi, theta_deg / 2, 1e-4);
    }
    const auto zero = dot3::interpolate_basis_vector({1, 0, 0}, {-1, 0, 0}, 0.5f);
    EXPECT_EQ(zero[0], 0.0f) << "a vanishing lerp gives zero, not NaN";
}

TEST(Pose, TheBendingCylindersTipTurnsAboutZ) {
    const Scene scene = load(dot3::test::bending_cylinder(16, 8, 60));
    ASSERT_TRUE(scene.rig);
    ASSERT_EQ(scene.rig->animations.size(), 1u);
    EXPECT_EQ(scene.rig->animations[0].name, "bend");
    EXPECT_FLOAT_EQ(scene.rig->animations[0].end, 1);
    const auto pose = dot3::evaluate_pose(*scene.rig, 0, 0.5f);
    const auto &tip = pose.world[2];
    EXPECT_NEAR(tip[0], std::cos(kPi / 6), 1e-6); // 30 degrees at half time
    EXPECT_NEAR(tip[1], std::sin(kPi / 6), 1e-6);
    EXPECT_NEAR(tip[13], 0, 1e-9) << "the tip joint sits at y = 0";
    auto found = dot3::find_animation(*scene.rig, "bend");
    ASSERT_TRUE(found);
    EXPECT_EQ(*found, 0);
    auto missing = dot3::find_animation(*scene.rig, "walk");
    ASSERT_FALSE(missing);
    EXPECT_NE(missing.error().message.find("\"bend\""), std::string::npos)
        << missing.error().message;
    const auto times = dot3::frame_times(scene.rig->animations[0], 5);
    EXPECT_EQ(times, (std::vector<float>{0, 0.25f, 0.5f, 0.75f, 1}));
}

// The skinned basis (rest bases through the bone matrices, the vertex shader's math) against
// bases recomputed from the deformed mesh: equal where the bend is rigid.
TEST(SkinnedBasis, MatchesTheRecomputedBasisWhereTheBendIsRigid) {
    const int rings = 16;
    const Scene scene = load(dot3::test::bending_cylinder(32, rings, 60));
    const auto &p = scene.primitives[0];
    const auto rest_pose = dot3::evaluate_pose(*scene.rig, -1, 0);
    const auto pose = dot3::evaluate_pose(*scene.rig, 0, 1.0f);
    const auto pp = dot3::primitive_pose(*scene.rig, pose, rest_pose, p);
    const dot3::Primitive moved = dot3::deform(p, pp);
    auto rest = dot3::compute_basis({p.positions, p.normals, p.uvs[0], p.indices}, {});
    auto recomputed =
        dot3::compute_basis({moved.positions, moved.normals, moved.uvs[0], moved.indices}, {});
    ASSERT_TRUE(rest && recomputed);
    ASSERT_EQ(rest->indices.size(), recomputed->indices.size());
    double rigid_worst = 0, blend_worst = 0;
    int rigid = 0;
    const float step = 2.0f / rings;
    // Corner by corner (the two may split vertices differently at the seam).
    for (std::size_t c = 0; c < rest->indices.size(); ++c) {
        const std::uint32_t v = rest->indices[c], rv = recomputed->indices[c];
        const std::uint32_t s = rest->source_vertex[v];
        ASSERT_EQ(s, recomputed->source_vertex[rv]);
        float m[16] = {};
        for (int k = 0; k < 4; ++k) {
            const float w = p.weights[s * 4 + std::size_t(k)];
            for (int i = 0; i < 16; ++i)
                m[i] +=
                    w * pp.matrices[std::size_t(p.joints[s * 4 + std::size_t(k)])][std::size_t(i)];
        }
        const float *t = &rest->tangents[v * 4];
        float st[3] = {m[0] * t[0] + m[4] * t[1] + m[8] * t[2],
                       m[1] * t[0] + m[5] * t[1] + m[9] * t[2],
                       m[2] * t[0] + m[6] * t[1] + m[10] * t[2]};
        const float *n = &moved.normals[s * 3];
        const float d = st[0] * n[0] + st[1] * n[1] + st[2] * n[2];
        for (int k = 0; k < 3; ++k)
            st[k] -= d * n[k];
        const double a = angle_degrees(st, &recomputed->tangents[rv * 4]);
        EXPECT_EQ(rest->tangents[v * 4 + 3], recomputed->tangents[rv * 4 + 3])
            << "handedness survives the bend";
        // Rigid: the vertex and its neighbours (one ring either way) follow one joint.
        const float y = p.positions[s * 3 + 1];
        if (std::fabs(y) >= 0.25f + step - 1e-4f) {
            rigid_worst = std::max(rigid_worst, a);
            ++rigid;
        } else {
            blend_worst = std::max(blend_worst, a);
        }
    }
    EXPECT_GT(rigid, 0);
    // Stated bound where the bend is rigid: 0.05 degrees, float rounding (an angle from the dot
    // product of float unit vectors resolves about 0.03 degrees).
    EXPECT_LT(rigid_worst, 0.05);
    // In the blend zone the linear blend shears the surface; the skinned frame stays within ten
    // degrees of the recomputed one (measured 7.0 degrees at 60 degrees of bend with this mesh).
    EXPECT_LT(blend_worst, 10.0);
    std::printf("skinned vs recomputed tangent: rigid max %.5f deg, blend zone max %.3f deg\n",
                rigid_worst, blend_worst);
}

TEST(SkinnedRender, TheExampleAssetIsTheTestAsset) {
    // examples/animated/bending_cylinder.glb is this builder's output (the README's frame sheet).
    auto a = dot3::test::bending_cylinder(48, 16, 90);
    a.finish();
    const auto glb = a.glb();
    std::ifstream in(std::string(DOT3_SOURCE_DIR) + "/examples/animated/bending_cylinder.glb",
                     std::ios::binary);
    const std::vector<std::uint8_t> committed((std::istreambuf_iterator<char>(in)),
                                              std::istreambuf_iterator<char>());
    if (std::getenv("DOT3_UPDATE_REFERENCES")) {
        std::ofstream(std::string(DOT3_SOURCE_DIR) + "/examples/animated/bending_cylinder.glb",
                      std::ios::binary)
            .write(reinterpret_cast<const char *>(glb.data()), std::streamsize(glb.size()));
        return;
    }
    EXPECT_EQ(committed, glb) << "regenerate with DOT3_UPDATE_REFERENCES=1";
}

TEST(SkinnedRender, AtTimeZeroEqualsTheStaticRender) {
    const Scene rigged = load(dot3::test::bending_cylinder(32, 8, 60));
    const Scene plain = load(dot3::test::bending_cylinder(32, 8, 60, false));
    ASSERT_FALSE(plain.rig);
    RenderOptions o = options();
    const Image still = draw(plain, o);
    o.time = 0;
    const Image at_zero = draw(rigged, o);
    EXPECT_LE(max_difference(still, at_zero), 1);
    o.time.reset();
    EXPECT_LE(max_difference(still, draw(rigged, o)), 1) << "no time: the rest pose";
    // Without an exact camera the rest pose is framed as the static asset is; a time on the
    // animation is framed over the whole motion (as its frame sheet is: sheet_test), wider.
    RenderOptions framed = dot3::default_options();
    framed.shading = dot3::Shading::dot3;
    framed.width = framed.height = 64;
    const Image framed_plain = draw(plain, framed);
    EXPECT_LE(max_difference(framed_plain, draw(rigged, framed)), 1);
    framed.time = 0;
    EXPECT_GT(max_difference(framed_plain, draw(rigged, framed)), 32);
    save(at_zero, "animation_bend_t0");
}

TEST(SkinnedRender, ARigidTurnShadesLikeTheRecomputedBasis) {
    // Every vertex on the tip joint: the whole cylinder turns 60 degrees, rigidly.
    const Scene scene = load(dot3::test::bending_cylinder(32, 8, 60, true, 0.5f, true));
    RenderOptions o = options();
    o.time = 1;
    for (dot3::View view : {dot3::View::tangent, dot3::View::normal, dot3::View::shaded}) {
        o.view = view;
        o.animate = RenderOptions::Animate::skin;
        const Image skin = draw(scene, o);
        o.animate = RenderOptions::Animate::recompute;
        const Image recomputed = draw(scene, o);
        // Rigid: the same frame either way, up to 8-bit rounding and rasterization.
        EXPECT_LE(max_difference(skin, recomputed), 3) << dot3::to_string(view);
        if (view == dot3::View::tangent) {
            save(skin, "animation_rigid_tangent_skin");
        }
    }
}

TEST(SkinnedRender, TheBendMovesTheMeshAndSkinAndRecomputeAgreeClosely) {
    const Scene scene = load(dot3::test::bending_cylinder(32, 16, 60));
    RenderOptions o = options();
    o.view = dot3::View::tangent;
    o.time = 0;
    const Image start = draw(scene, o);
    o.time = 1;
    const Image skin = draw(scene, o);
    o.animate = RenderOptions::Animate::recompute;
    const Image recomputed = draw(scene, o);
    EXPECT_GT(max_difference(start, skin), 64) << "the tip moved";
    // Compare where both drew: mean difference small, the blend zone aside.
    double sum = 0;
    int n = 0, far = 0;
    for (std::size_t i = 0; i < skin.rgba.size(); i += 4) {
        if (skin.rgba[i + 3] == 255 && recomputed.rgba[i + 3] == 255) {
            for (int k = 0; k < 3; ++k) {
                const int d = std::abs(int(skin.rgba[i + std::size_t(k)]) -
                                       int(recomputed.rgba[i + std::size_t(k)]));
                sum += d;
                far += d > 12;
                ++n;
            }
        }
    }
    ASSERT_GT(n, 1000);
    EXPECT_LT(sum / n, 1.5);
    EXPECT_LT(double(far) / n, 0.05);
    save(skin, "animation_bend_t1_tangent_skin");
    save(recomputed, "animation_bend_t1_tangent_recompute");
    o.view = dot3::View::shaded;
    o.animate = RenderOptions::Animate::skin;
    save(draw(scene, o), "animation_bend_t1_shaded");
}

// A quad with provided TANGENT (1, 0, 0) and a morph target whose TANGENT delta turns it to
// (0, 1, 0); its weight animated 0 -> 1 over a second.
dot3::test::GltfAsset morph_quad(bool tangent_deltas) {
    auto m = dot3::test::plane(1);
    auto a = dot3::test::asset_from_mesh(m, tangent_deltas);
    // The normal map tilts toward +u: n = (0.5, 0, 0.866).
    const int normal = a.add_texture(dot3::test::solid_png(4, 4, 191, 128, 238));
    a.json["materials"] = {{{"normalTexture", {{"index", normal}}}}};
    auto &prim = a.json["meshes"][0]["primitives"][0];
    prim["material"] = 0;
    nlohmann::json target;
    if (tangent_deltas) {
        std::vector<float> dt;
        for (std::size_t v = 0; v < m.vertex_count(); ++v)
            dt.insert(dt.end(), {-1, 1, 0});
        target["TANGENT"] = a.add_accessor(dt, "VEC3", 3);
    } else {
        // Positions turned 90 degrees about +Z: the texture (and the computed basis) turn too.
        std::vector<float> dp;
        for (std::size_t v = 0; v < m.vertex_count(); ++v) {
            const float x = m.positions[v * 3], y = m.positions[v * 3 + 1];
            dp.insert(dp.end(), {-y - x, x - y, 0});
        }
        target["POSITION"] = a.add_accessor(dp, "VEC3", 3);
    }
    prim["targets"] = {target};
    a.json["meshes"][0]["weights"] = {0.0};
    const int input = a.add_accessor({0.0f, 1.0f}, "SCALAR", 1);
    const int output = a.add_accessor({0.0f, 1.0f}, "SCALAR", 1);
    a.json["animations"] = {
        {{"samplers", {{{"input", input}, {"output", output}}}},
         {"channels", {{{"sampler", 0}, {"target", {{"node", 0}, {"path", "weights"}}}}}}}};
    return a;
}

int to_byte(double x) {
    return int(std::lround((x * 0.5 + 0.5) * 255));
}

TEST(MorphTargets, TangentDeltasTurnTheBasisLerpedAndNormalized) {
    Scene scene = load(morph_quad(true));
    ASSERT_TRUE(scene.rig);
    ASSERT_EQ(scene.primitives[0].targets.size(), 1u);
    RenderOptions o = options(64);
    o.camera.position = dot3::Vec3f{0, 0, 4};
    o.camera.target = dot3::Vec3f{0, 0, 0};
    o.view = dot3::View::tangent;
    o.basis = dot3::BasisChoice::provided;
    for (float t : {0.0f, 0.5f, 1.0f}) {
        o.time = t;
        const Image im = draw(scene, o);
        const std::uint8_t *c = pixel(im, 32, 32);
        // T = normalize((1, 0, 0) + t * (-1, 1, 0)).
        const double l = std::sqrt((1 - t) * (1 - t) + t * t);
        EXPECT_NEAR(c[0], to_byte((1 - t) / l), 2) << t;
        EXPECT_NEAR(c[1], to_byte(t / l), 2) << t;
        EXPECT_NEAR(c[2], 128, 2) << t;
    }
    // Shaded, light from +x: n = T * 0.5 + N * 0.866, so N.L falls as T turns away from +x.
    scene.materials[0].specular = {0, 0, 0};
    o.view = dot3::View::shaded;
    o.ambient = {0, 0, 0};
    dot3::Light l;
    l.direction = {float(-1 / std::sqrt(2.0)), 0, float(-1 / std::sqrt(2.0))};
    o.lights = {l};
    o.lights_given = true;
    for (float t : {0.0f, 1.0f}) {
        o.time = t;
        const Image im = draw(scene, o);
        const double tx = 1 - t, len = std::sqrt((1 - t) * (1 - t) + t * t);
        const double ndl = ((0.5 * tx / len) + 0.866) / std::sqrt(2.0);
        const double srgb = ndl <= 0.0031308 ? ndl * 12.92 : 1.055 * std::pow(ndl, 1 / 2.4) - 0.055;
        EXPECT_NEAR(pixel(im, 32, 32)[0], std::lround(srgb * 255), 2) << t;
    }
}

TEST(MorphTargets, WithoutTangentDeltasTheBasisFollowsTheMorphedGeometry) {
    const Scene scene = load(morph_quad(false));
    RenderOptions o = options(64);
    o.camera.position = dot3::Vec3f{0, 0, 4};
    o.camera.target = dot3::Vec3f{0, 0, 0};
    o.view = dot3::View::tangent;
    o.time = 0;
    const Image rest = draw(scene, o);
    EXPECT_NEAR(pixel(rest, 32, 32)[0], 255, 2);
    EXPECT_NEAR(pixel(rest, 32, 32)[1], 128, 2);
    o.time = 1;
    const Image turned = draw(scene, o);
    // The quad turned 90 degrees about +Z: its T (along +u) now points along +y.
    EXPECT_NEAR(pixel(turned, 32, 32)[0], 128, 2);
    EXPECT_NEAR(pixel(turned, 32, 32)[1], 255, 2);
    o.animate = RenderOptions::Animate::recompute;
    EXPECT_LE(max_difference(turned, draw(scene, o)), 3)
        << "the keyframed basis equals the recomputed one";
}

TEST(FrameSheet, FramesRowByRowEachEqualToItsSingleRender) {
    const Scene scene = load(dot3::test::bending_cylinder(24, 8, 90));
    RenderOptions o = options();
    o.width = 40;
    o.height = 30;
    o.frames = 5;
    o.columns = 2;
    dot3::RenderStats stats;
    auto sheet = dot3::render(context(), scene, o, &stats);
    ASSERT_TRUE(sheet) << sheet.error().message;
    EXPECT_EQ(sheet->width, 80);
    EXPECT_EQ(sheet->height, 90);
    EXPECT_EQ(stats.frames, 5u);
    save(*sheet, "animation_sheet");
    const std::vector<float> times{0, 0.25f, 0.5f, 0.75f, 1};
    RenderOptions single = o;
    single.frames = 0;
    single.columns = 0;
    for (int f = 0; f < 6; ++f) {
        const int cx = (f % 2) * 40, cy = (f / 2) * 30;
        if (f == 5) {
            for (int y = 0; y < 30; ++y) {
                for (int x = 0; x < 40; ++x) {
                    ASSERT_EQ(pixel(*sheet, cx + x, cy + y)[3], 0) << "the sixth cell stays empty";
                }
            }
            continue;
        }
        single.time = times[std::size_t(f)];
        const Image one = draw(scene, single);
        int worst = 0;
        for (int y = 0; y < 30; ++y) {
            for (int x = 0; x < 40; ++x) {
                for (int k = 0; k < 4; ++k) {
                    worst = std::max(worst, std::abs(int(pixel(*sheet, cx + x, cy + y)[k]) -
                                                     int(pixel(one, x, y)[k])));
                }
            }
        }
        EXPECT_LE(worst, 1) << "frame " << f;
    }
    // Default columns: ceil(sqrt(frames)).
    o.columns = 0;
    o.frames = 5;
    auto square = dot3::render(context(), scene, o);
    ASSERT_TRUE(square);
    EXPECT_EQ(square->width, 120);
    EXPECT_EQ(square->height, 60);
    // A sheet past 4096 pixels a side is too large, naming the size.
    o.width = o.height = 2048;
    o.frames = 4;
    o.columns = 4;
    auto big = dot3::render(context(), scene, o);
    ASSERT_FALSE(big);
    EXPECT_EQ(big.error().code, dot3::ErrorCode::too_large);
    EXPECT_NE(big.error().message.find("8192x2048"), std::string::npos) << big.error().message;
}

TEST(FrameSheet, WorkIsBoundedOverAllFrames) {
    // 100k triangles: 256 recomputed frames would re-base 25.6M triangles (the bound is 16M).
    const Scene scene = load(dot3::test::bending_cylinder(250, 200, 90));
    RenderOptions o = options(8);
    o.frames = 256;
    o.columns = 16;
    o.animate = RenderOptions::Animate::recompute;
    auto r = dot3::render(context(), scene, o);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, dot3::ErrorCode::too_large);
    EXPECT_NE(r.error().message.find("animate=skin"), std::string::npos) << r.error().message;
    o.frames = 16; // 1.6M: within the bound
    o.columns = 4;
    EXPECT_TRUE(dot3::render(context(), scene, o));
}

TEST(FrameSheet, AStaticAssetRepeatsItsPoseAndIgnoresTime) {
    const Scene plain = load(dot3::test::bending_cylinder(24, 8, 90, false));
    RenderOptions o = options(32);
    const Image one = draw(plain, o);
    o.time = 3;
    EXPECT_EQ(max_difference(one, draw(plain, o)), 0);
    o.frames = 2;
    const Image two = draw(plain, o);
    EXPECT_EQ(two.width, 64);
    EXPECT_EQ(two.height, 32);
}

TEST(AnimationInput, BrokenRigsAreClearErrors) {
    const auto expect_error = [](dot3::test::GltfAsset a, const std::string &fragment) {
        a.finish();
        auto s = dot3::load_gltf(a.glb());
        ASSERT_FALSE(s) << fragment;
        EXPECT_EQ(s.error().code, dot3::ErrorCode::unusable) << s.error().message;
        EXPECT_NE(s.error().message.find(fragment), std::string::npos) << s.error().message;
    };
    {
        auto a = dot3::test::bending_cylinder(8, 4, 30);
        a.json["skins"][0]["joints"] = {1};
        expect_error(a, "index_out_of_range");
    }
    {
        auto a = dot3::test::bending_cylinder(8, 4, 30);
        const int input = a.add_accessor({1.0f, 0.5f}, "SCALAR", 1);
        a.json["animations"][0]["samplers"][0]["input"] = input;
        expect_error(a, "not increasing");
    }
    {
        auto a = dot3::test::bending_cylinder(8, 4, 30);
        a.json["animations"][0]["channels"][0]["target"]["node"] = 99;
        expect_error(a, "target node does not exist");
    }
    {
        auto a = dot3::test::bending_cylinder(8, 4, 30);
        a.json["nodes"][2]["children"] = {1}; // root -> tip -> root
        expect_error(a, "cycle");
    }
    {
        auto a = dot3::test::bending_cylinder(8, 4, 30);
        const int output = a.add_accessor({0, 0, 0, 1}, "VEC4", 4);
        a.json["animations"][0]["samplers"][0]["output"] = output;
        expect_error(a, "expected");
    }
    const Scene scene = load(dot3::test::bending_cylinder(8, 4, 30));
    RenderOptions o = options(16);
    o.animation = "walk";
    auto r = dot3::render(context(), scene, o);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, dot3::ErrorCode::invalid_argument);
    o.animation = "0";
    EXPECT_TRUE(dot3::render(context(), scene, o));
    o.animation = "bend";
    EXPECT_TRUE(dot3::render(context(), scene, o));
}

} // namespace
