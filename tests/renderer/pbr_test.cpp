// Shading pbr on the real EGL context (Mesa llvmpipe on CI): glTF's metallic-roughness BRDF, the
// prefiltered environment and tone mapping, each checked against analytic values with a stated
// tolerance (8-bit sRGB output: tolerances are in output codes, decoded where noted).

#include "dot3/image.hpp"
#include "dot3/render.hpp"

#include "hdr_writer.hpp"
#include "meshes.hpp"
#include "shared_context.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

namespace {

using dot3::Image;
using dot3::RenderOptions;
using dot3::Scene;
using dot3::test::TestMesh;

constexpr float kPi = 3.14159265358979f;

int srgb8(float linear) {
    const float c = std::clamp(linear, 0.0f, 1.0f);
    const float s = c <= 0.0031308f ? c * 12.92f : 1.055f * std::pow(c, 1 / 2.4f) - 0.055f;
    return int(std::lround(s * 255));
}

float linear_of(int code) {
    const float s = float(code) / 255;
    return s <= 0.04045f ? s / 12.92f : std::pow((s + 0.055f) / 1.055f, 2.4f);
}

dot3::Texture solid_texture(std::uint8_t r, std::uint8_t g, std::uint8_t b, int size = 8) {
    dot3::Texture t;
    t.image.width = t.image.height = size;
    t.image.rgba.reserve(std::size_t(size * size * 4));
    for (int i = 0; i < size * size; ++i) {
        t.image.rgba.push_back(r);
        t.image.rgba.push_back(g);
        t.image.rgba.push_back(b);
        t.image.rgba.push_back(255);
    }
    return t;
}

dot3::Material material(float base, float metallic, float roughness) {
    dot3::Material m;
    m.base_color = {base, base, base, 1};
    m.metallic = metallic;
    m.roughness = roughness;
    return m;
}

Scene scene_of(const TestMesh &m, const dot3::Material &mat) {
    Scene s;
    dot3::Primitive p;
    p.positions = m.positions;
    p.normals = m.normals;
    p.uvs = {m.uvs};
    p.indices = m.indices;
    p.material = 0;
    s.primitives.push_back(std::move(p));
    s.materials.push_back(mat);
    return s;
}

// An environment of one radiance everywhere.
std::shared_ptr<const dot3::EnvironmentImage> uniform_environment(float radiance) {
    auto e = std::make_shared<dot3::EnvironmentImage>();
    e->width = 32;
    e->height = 16;
    e->rgb.assign(std::size_t(e->width * e->height * 3), radiance);
    return e;
}

// pbr, no tone mapping (a clamp), no lights, no background.
RenderOptions pbr_options(int size = 96) {
    RenderOptions o;
    o.width = o.height = size;
    o.shading = dot3::Shading::pbr;
    o.tone_mapping = dot3::ToneMapping::none;
    o.lights_given = true; // and none: only the environment (or emission) lights the scene
    return o;
}

Image draw(const Scene &s, const RenderOptions &o, const std::string &artifact = {}) {
    auto r = dot3::render(dot3::test::shared_context(), s, o);
    EXPECT_TRUE(r) << (r ? "" : r.error().message);
    if (!r) {
        return Image{};
    }
    if (!artifact.empty()) {
        const std::filesystem::path dir = std::filesystem::path(DOT3_TEST_ARTIFACTS) / "pbr";
        std::filesystem::create_directories(dir);
        auto png = dot3::encode_png(*r);
        std::ofstream(dir / (artifact + ".png"), std::ios::binary)
            .write(reinterpret_cast<const char *>(png->data()), std::streamsize(png->size()));
    }
    return std::move(r.value());
}

// The sphere's silhouette radius in pixels along the centre row (the first transparent pixel).
int disc_radius(const Image &image) {
    const int cx = image.width / 2, cy = image.height / 2;
    int r = 0;
    while (cx + r < image.width && image.at(cx + r, cy)[3] != 0) {
        ++r;
    }
    return r;
}

TEST(Pbr, WhiteFurnaceGivesBackTheEnvironment) {
    // A white surface that neither absorbs nor emits, in a uniform environment, reflects exactly
    // the environment's radiance whatever its roughness or metalness: 0.5 here, so a wrong
    // energy balance shows in either direction (single scattering alone loses up to ~40% at
    // roughness 1). Tolerance: 4 codes of 8-bit sRGB (~2.5%), everywhere on the sphere up to
    // 80% of its radius.
    const TestMesh sphere = dot3::test::sphere(64, 32);
    for (const auto &[metallic, roughness] : std::vector<std::pair<float, float>>{
             {0.0f, 1.0f}, {1.0f, 1.0f}, {0.0f, 0.5f}, {1.0f, 0.5f}}) {
        RenderOptions o = pbr_options();
        o.environment_image = uniform_environment(1);
        o.environment_intensity = 0.5f;
        const Image image = draw(scene_of(sphere, material(1, metallic, roughness)), o,
                                 "furnace-m" + std::to_string(int(metallic)) + "-r" +
                                     std::to_string(int(roughness * 10)));
        const int r = disc_radius(image);
        ASSERT_GT(r, 20);
        const int cx = image.width / 2, cy = image.height / 2;
        for (int dx = 0; dx <= r * 8 / 10; dx += std::max(1, r / 10)) {
            for (int c = 0; c < 3; ++c) {
                EXPECT_NEAR(image.at(cx + dx, cy)[c], srgb8(0.5f), 4)
                    << "metallic " << metallic << " roughness " << roughness << " at " << dx;
            }
        }
    }
}

TEST(Pbr, FresnelRisesTowardGrazing) {
    // A black dielectric reflects only its Fresnel term: F0 = 0.04 facing the camera (within
    // 0.01, decoded), rising monotonically toward the rim (one code of slack), where it is
    // several times brighter.
    RenderOptions o = pbr_options(128);
    o.environment_image = uniform_environment(1);
    const Image image =
        draw(scene_of(dot3::test::sphere(64, 32), material(0, 0, 0.3f)), o, "fresnel");
    const int r = disc_radius(image);
    ASSERT_GT(r, 30);
    const auto at = [&](int dx) { return image.at(image.width / 2 + dx, image.height / 2)[1]; };
    EXPECT_NEAR(linear_of(at(0)), 0.04f, 0.01f);
    int previous = at(0);
    for (int dx = 1; dx < r * 95 / 100; ++dx) {
        EXPECT_GE(at(dx) + 1, previous) << "at " << dx << " of " << r;
        previous = std::max(previous, int(at(dx)));
    }
    EXPECT_GT(linear_of(at(r * 95 / 100)), 3 * linear_of(at(0)));
}

// KHR_materials_ior and KHR_materials_specular: a black dielectric facing the camera in a
// uniform white environment reflects its F0 (within 0.01 decoded, as above): ((ior - 1) /
// (ior + 1))^2 * specularColorFactor, times specularFactor.
TEST(Pbr, IorAndSpecularSetTheDielectricsFresnel) {
    RenderOptions o = pbr_options(96);
    o.environment_image = uniform_environment(1);
    const auto head_on = [&](const dot3::Material &m, const char *name) {
        const Image image = draw(scene_of(dot3::test::sphere(48, 24), m), o, name);
        const std::uint8_t *p = image.at(image.width / 2, image.height / 2);
        return std::array<float, 3>{linear_of(p[0]), linear_of(p[1]), linear_of(p[2])};
    };
    dot3::Material m = material(0, 0, 0.3f);
    EXPECT_NEAR(head_on(m, "ior_default")[1], 0.04f, 0.01f);
    m.ior = 2.0f; // F0 = 1/9
    EXPECT_NEAR(head_on(m, "ior_2")[1], 0.111f, 0.015f);
    m.ior = 1.5f;
    m.specular_factor = 0; // no specular at all: black
    EXPECT_LT(head_on(m, "specular_0")[1], 0.004f);
    m.specular_factor = 1;
    m.specular_color_factor = {1, 0, 0}; // only red reflects
    const auto red = head_on(m, "specular_red");
    EXPECT_NEAR(red[0], 0.04f, 0.01f);
    EXPECT_LT(red[1], 0.004f);
    EXPECT_LT(red[2], 0.004f);
}

// KHR_materials_unlit: the base colour comes back as it is, whatever lights and environment.
TEST(Pbr, UnlitWritesItsBaseColourWithoutLight) {
    RenderOptions o = pbr_options(64);
    o.environment_image = uniform_environment(4);
    o.lights_given = false; // the key light too
    dot3::Material m = material(0.25f, 1, 0.2f);
    m.base_color = {0.5f, 0.25f, 0.125f, 1};
    m.unlit = true;
    const Image image = draw(scene_of(dot3::test::sphere(48, 24), m), o, "unlit");
    int covered = 0;
    for (int y = 0; y < image.height; ++y) {
        for (int x = 0; x < image.width; ++x) {
            const std::uint8_t *p = image.at(x, y);
            if (p[3] != 255) {
                continue;
            }
            ++covered;
            ASSERT_NEAR(p[0], srgb8(0.5f), 1) << x << "," << y;
            ASSERT_NEAR(p[1], srgb8(0.25f), 1) << x << "," << y;
            ASSERT_NEAR(p[2], srgb8(0.125f), 1) << x << "," << y;
        }
    }
    EXPECT_GT(covered, 1000);
}

TEST(Pbr, HighlightPeakIsGgxAndWidensWithRoughness) {
    // A white metal plate facing the camera, lit head-on: at the centre N = V = L = H, where the
    // BRDF is D V = 1 / (pi alpha^2) * 1/4. The light's intensity is set so that comes to 0.8
    // (within 3 codes); the highlight's area above half that grows with roughness.
    int previous_area = 0;
    for (float roughness : {0.2f, 0.3f, 0.4f, 0.5f}) {
        const float alpha = roughness * roughness;
        RenderOptions o = pbr_options(128);
        o.camera.pitch = 0; // viewed head-on, from +Z: at the centre V = N
        o.environment = dot3::EnvironmentChoice::none;
        dot3::Light l;
        l.direction = {0, 0, -1};
        l.intensity = 0.8f * 4 * kPi * alpha * alpha;
        o.lights = {l};
        const Image image = draw(scene_of(dot3::test::plane(16), material(1, 1, roughness)), o,
                                 "highlight-r" + std::to_string(int(roughness * 100)));
        const std::uint8_t *centre = image.at(image.width / 2, image.height / 2);
        EXPECT_NEAR(centre[0], srgb8(0.8f), 3) << "roughness " << roughness;
        int area = 0;
        for (int y = 0; y < image.height; ++y) {
            for (int x = 0; x < image.width; ++x) {
                area += image.at(x, y)[3] != 0 && image.at(x, y)[0] >= srgb8(0.4f) ? 1 : 0;
            }
        }
        EXPECT_GT(area, previous_area) << "roughness " << roughness;
        previous_area = area;
    }
}

TEST(Pbr, OcclusionDarkensOnlyIndirectLight) {
    // A matte white plate with an occlusion map of 0.5 (code 128: 0.502) at strength 1: the
    // environment's light is halved (within 3 codes), a punctual light's is untouched (the same
    // bytes).
    const TestMesh plane = dot3::test::plane(4);
    Scene plain = scene_of(plane, material(1, 0, 1));
    Scene occluded = plain;
    occluded.textures.push_back(solid_texture(128, 128, 128));
    occluded.materials[0].occlusion_texture.texture = 0;

    RenderOptions ibl = pbr_options(64);
    ibl.environment_image = uniform_environment(1);
    ibl.environment_intensity = 0.8f;
    const Image lit = draw(plain, ibl), dark = draw(occluded, ibl, "occlusion-ibl");
    const int c = 32;
    EXPECT_NEAR(lit.at(c, c)[0], srgb8(0.8f), 3);
    EXPECT_NEAR(dark.at(c, c)[0], srgb8(0.8f * 128 / 255), 3);

    RenderOptions direct = pbr_options(64);
    direct.environment = dot3::EnvironmentChoice::none;
    direct.lights_given = false; // the key light
    const Image a = draw(plain, direct), b = draw(occluded, direct, "occlusion-direct");
    EXPECT_GT(a.at(c, c)[0], 100);
    EXPECT_EQ(a.rgba, b.rgba);
}

TEST(Pbr, EmissiveAddsExactlyItsValue) {
    // No environment and no lights: a black surface shows its emission alone, each channel
    // within one code of the sRGB encoding of its value; with a base colour texture the
    // emission texture multiplies it.
    dot3::Material m = material(0, 0, 1);
    m.emissive = {0.25f, 0.5f, 0.125f};
    RenderOptions o = pbr_options(64);
    o.environment = dot3::EnvironmentChoice::none;
    const Image image = draw(scene_of(dot3::test::plane(2), m), o);
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(image.at(32, 32)[c], srgb8(m.emissive[std::size_t(c)]), 1) << c;
    }
    Scene textured = scene_of(dot3::test::plane(2), m);
    textured.textures.push_back(solid_texture(255, 188, 0)); // sRGB 188: linear 0.5
    textured.materials[0].emissive_texture.texture = 0;
    const Image t = draw(textured, o);
    EXPECT_NEAR(t.at(32, 32)[0], srgb8(0.25f), 1);
    EXPECT_NEAR(t.at(32, 32)[1], srgb8(0.5f * linear_of(188)), 1);
    EXPECT_EQ(t.at(32, 32)[2], 0);
}

TEST(Pbr, ToneMappingFollowsTheReferenceCurves) {
    // Grey emission through each curve. The expected values are the reference formulas'
    // (Khronos PBR Neutral: the specification's GLSL; ACES: Hill's fit with its input and output
    // matrices, whose rows sum to 1, so grey stays grey), each within one code of its sRGB
    // encoding.
    struct Point {
        float in, neutral, aces;
    };
    const Point points[] = {{0.05f, 0.01562f, 0.01388f}, {0.18f, 0.14f, 0.10559f},
                            {0.5f, 0.46f, 0.37431f},     {1.0f, 0.86909f, 0.61912f},
                            {2.0f, 0.96f, 0.80356f},     {4.0f, 0.98326f, 0.90901f}};
    for (const Point &p : points) {
        dot3::Material m = material(0, 0, 1);
        m.emissive = {p.in, p.in, p.in};
        RenderOptions o = pbr_options(32);
        o.environment = dot3::EnvironmentChoice::none;
        o.tone_mapping = dot3::ToneMapping::neutral;
        const Scene s = scene_of(dot3::test::plane(2), m);
        EXPECT_NEAR(draw(s, o).at(16, 16)[0], srgb8(p.neutral), 1) << "neutral " << p.in;
        o.tone_mapping = dot3::ToneMapping::aces;
        EXPECT_NEAR(draw(s, o).at(16, 16)[0], srgb8(p.aces), 1) << "aces " << p.in;
    }
    // A coloured input: neutral keeps the hue while compressing the peak.
    dot3::Material m = material(0, 0, 1);
    m.emissive = {1.0f, 0.5f, 0.2f};
    RenderOptions o = pbr_options(32);
    o.environment = dot3::EnvironmentChoice::none;
    o.tone_mapping.reset(); // pbr's default: neutral
    const Image image = draw(scene_of(dot3::test::plane(2), m), o);
    EXPECT_NEAR(image.at(16, 16)[0], srgb8(0.86909f), 1);
    EXPECT_NEAR(image.at(16, 16)[1], srgb8(0.42253f), 1);
    EXPECT_NEAR(image.at(16, 16)[2], srgb8(0.15459f), 1);
}

TEST(Pbr, ExposureDoublesLinearRadiance) {
    // One stop up doubles the linear value before tone mapping: 0.125 at +1 is 0.25, 0.5 at -1
    // is 0.25 (the same bytes as 0.25 at 0, within one code).
    const auto shade = [](float emissive, float exposure) {
        dot3::Material m = material(0, 0, 1);
        m.emissive = {emissive, emissive, emissive};
        RenderOptions o = pbr_options(32);
        o.environment = dot3::EnvironmentChoice::none;
        o.exposure = exposure;
        return int(draw(scene_of(dot3::test::plane(2), m), o).at(16, 16)[0]);
    };
    const int reference = shade(0.25f, 0);
    EXPECT_EQ(reference, srgb8(0.25f));
    EXPECT_NEAR(shade(0.125f, 1), reference, 1);
    EXPECT_NEAR(shade(0.5f, -1), reference, 1);
    EXPECT_NEAR(shade(0.0625f, 2), reference, 1);
}

TEST(Pbr, EnvironmentRotationTurnsTheReflection) {
    // A mirror sphere in an environment that is red toward +X and blue toward -X (split at the
    // plane x = 0): seen from +Z, the sphere's centre reflects +Z itself, on the boundary; with
    // the environment turned 90 degrees about +Y (+X toward -Z), the direction +Z reads what was
    // at -X... so the centre turns blue; -90 turns it red.
    auto e = std::make_shared<dot3::EnvironmentImage>();
    e->width = 256;
    e->height = 128;
    for (int y = 0; y < e->height; ++y) {
        for (int x = 0; x < e->width; ++x) {
            const float phi = 2 * kPi * ((float(x) + 0.5f) / float(e->width) - 0.5f);
            const bool plus_x = std::cos(phi) > 0;
            e->rgb.push_back(plus_x ? 0.8f : 0.0f);
            e->rgb.push_back(0.0f);
            e->rgb.push_back(plus_x ? 0.0f : 0.8f);
        }
    }
    const Scene s = scene_of(dot3::test::sphere(64, 32), material(1, 1, 0));
    RenderOptions o = pbr_options(96);
    o.environment_image = e;
    const Image straight = draw(s, o, "mirror");
    const int r = disc_radius(straight);
    // Left of centre the surface faces -X and reflects toward -X: blue; right: red.
    EXPECT_GT(straight.at(48 + r / 2, 48)[0], 200);
    EXPECT_LT(straight.at(48 + r / 2, 48)[2], 30);
    EXPECT_GT(straight.at(48 - r / 2, 48)[2], 200);
    EXPECT_LT(straight.at(48 - r / 2, 48)[0], 30);
    o.environment_rotation = 90;
    const Image turned = draw(s, o, "mirror-turned");
    EXPECT_GT(turned.at(48, 48)[2], 200);
    EXPECT_LT(turned.at(48, 48)[0], 30);
    o.environment_rotation = -90;
    EXPECT_GT(draw(s, o).at(48, 48)[0], 200);
}

TEST(Pbr, AUserHdrEnvironmentLightsAMirrorSphere) {
    // A mirror sphere lit only by a decoded .hdr whose upper half (+Y) is red and lower half
    // blue, seen level from +Z: above the centre the surface reflects upward (red), below it
    // downward (blue); the centre row reflects the horizon. Through the whole path: the RLE
    // bytes, decode_environment, the content-keyed prefilter cache, the GL upload.
    const float red[3] = {0.8f, 0, 0}, blue[3] = {0, 0, 0.8f};
    auto decoded = dot3::decode_environment(dot3::test::two_tone_hdr(256, red, blue));
    ASSERT_TRUE(decoded) << decoded.error().message;
    const Scene s = scene_of(dot3::test::sphere(64, 32), material(1, 1, 0));
    RenderOptions o = pbr_options(96);
    o.camera.pitch = 0;
    o.environment_image = std::make_shared<const dot3::EnvironmentImage>(std::move(*decoded));
    const Image image = draw(s, o, "user-hdr-mirror");
    const int r = disc_radius(image);
    ASSERT_GT(r, 20);
    // 0.8 linear is sRGB code 231; within 25 codes (the prefilter's lowest level and 8 bits).
    for (const int dy : {-r / 2, -r / 4}) {
        const std::uint8_t *top = image.at(48, 48 + dy), *bottom = image.at(48, 48 - dy);
        EXPECT_NEAR(top[0], srgb8(0.8f), 25) << dy;
        EXPECT_LT(top[2], 30) << dy;
        EXPECT_NEAR(bottom[2], srgb8(0.8f), 25) << dy;
        EXPECT_LT(bottom[0], 30) << dy;
    }
    // The intensity scales it: a quarter of 0.8 is 0.2 linear (code 124).
    o.environment_intensity = 0.25f;
    const int red_row = 48 - r / 2;
    const int quarter = draw(s, o).at(48, red_row)[0];
    EXPECT_NEAR(quarter, srgb8(0.2f), 25);
}

TEST(Pbr, NeutralStudioLightsAMetalSphereAndATexturedBox) {
    // The built-in studio by eye (the images are test artifacts): here, that a rough white
    // dielectric comes back mid-to-light grey on average (0.35..0.95 decoded, after tone mapping;
    // model-viewer's own render of a white matte sphere in its neutral room averages 0.91) and a
    // smooth metal sphere shows the studio's lights (a range of at least 150 codes).
    RenderOptions o = pbr_options(128);
    o.tone_mapping.reset();
    const Image matte =
        draw(scene_of(dot3::test::sphere(64, 32), material(1, 0, 1)), o, "neutral-white-matte");
    double sum = 0;
    int n = 0;
    for (int y = 0; y < matte.height; ++y) {
        for (int x = 0; x < matte.width; ++x) {
            if (matte.at(x, y)[3] == 255) {
                sum += linear_of(matte.at(x, y)[1]);
                ++n;
            }
        }
    }
    ASSERT_GT(n, 1000);
    EXPECT_GT(sum / n, 0.35);
    EXPECT_LT(sum / n, 0.95);
    const Image metal =
        draw(scene_of(dot3::test::sphere(64, 32), material(0.95f, 1, 0.15f)), o, "neutral-metal");
    int lo = 255, hi = 0;
    for (int y = 0; y < metal.height; ++y) {
        for (int x = 0; x < metal.width; ++x) {
            if (metal.at(x, y)[3] == 255) {
                lo = std::min<int>(lo, metal.at(x, y)[1]);
                hi = std::max<int>(hi, metal.at(x, y)[1]);
            }
        }
    }
    EXPECT_GT(hi - lo, 150);
}

TEST(Pbr, Dot3ShadingIsUnchangedUnlessToneMappingIsAsked) {
    // The same scene with shading dot3 given explicitly and by default: the same bytes; asking
    // dot3 for tone mapping changes them.
    Scene s = scene_of(dot3::test::sphere(32, 16), material(0.8f, 0, 0.5f));
    RenderOptions o;
    o.width = o.height = 48;
    const Image a = draw(s, o);
    o.shading = dot3::Shading::dot3;
    EXPECT_EQ(draw(s, o).rgba, a.rgba);
    o.exposure = 1;
    o.exposure_given = true;
    EXPECT_NE(draw(s, o).rgba, a.rgba);
}

// A 64 x 64 texture: colour a where u < 0.5, b where u >= 0.5.
dot3::Texture halves(std::array<std::uint8_t, 3> a, std::array<std::uint8_t, 3> b) {
    dot3::Texture t;
    t.image.width = t.image.height = 64;
    for (int y = 0; y < 64; ++y) {
        for (int x = 0; x < 64; ++x) {
            const auto &c = x < 32 ? a : b;
            t.image.rgba.insert(t.image.rgba.end(), {c[0], c[1], c[2], 255});
        }
    }
    return t;
}

int max_difference(const Image &a, const Image &b) {
    EXPECT_EQ(a.rgba.size(), b.rgba.size());
    int d = 0;
    for (std::size_t i = 0; i < a.rgba.size() && i < b.rgba.size(); ++i) {
        d = std::max(d, std::abs(int(a.rgba[i]) - int(b.rgba[i])));
    }
    return d;
}

TEST(Pbr, TheUniformRoughnessShortcutsMatchTheGeneralPath) {
    // A material with no normal map and one roughness gets its diffuse environment light per
    // vertex and its reflection from a specular slice (an octahedral resample of the chain at its
    // roughness); the same material with a white metallic-roughness texture and a normal map of
    // scale 0 (the same values, read per pixel) goes the general way: per-pixel harmonics, the
    // chain's trilinear equirectangular read. A 64 x 32 sphere reflects every direction, the
    // slice's folded borders included. Tolerance: a mean under 0.25 codes over the image, and at
    // most 8 codes anywhere (a few pixels on the edges of the studio's lights in a smooth metal
    // differ by 4-6: the resample's bilinear reconstruction), in the neutral studio, tone mapped.
    RenderOptions o = pbr_options(128);
    o.tone_mapping.reset();
    for (const dot3::Material &m :
         {material(0.95f, 1, 0.2f), material(0.9f, 1, 0.55f), material(0.8f, 0, 0.6f)}) {
        Scene shortcut = scene_of(dot3::test::sphere(64, 32), m);
        Scene general = shortcut;
        general.textures = {solid_texture(255, 255, 255), solid_texture(128, 128, 255)};
        general.materials[0].gloss_texture.texture = 0;
        general.materials[0].gloss_from_roughness = true;
        general.materials[0].normal_texture.texture = 1;
        general.materials[0].normal_scale = 0;
        const Image a = draw(shortcut, o), b = draw(general, o);
        ASSERT_EQ(a.rgba.size(), b.rgba.size());
        double sum = 0;
        for (std::size_t i = 0; i < a.rgba.size(); ++i) {
            sum += std::abs(int(a.rgba[i]) - int(b.rgba[i]));
        }
        EXPECT_LE(max_difference(a, b), 8) << "roughness " << m.roughness;
        EXPECT_LT(sum / double(a.rgba.size()), 0.25) << "roughness " << m.roughness;
        std::printf("roughness %.2f: max %d, mean %.4f codes\n", double(m.roughness),
                    max_difference(a, b), sum / double(a.rgba.size()));
    }
}

TEST(Pbr, GeometryWideningFloorsANearMirrorAndFadesOutIntoTheSlice) {
    // pbr_shaders.hpp's kGeometryWidening: a roughness is at least 0.0525 plus the geometry
    // normal's change across the pixel, in full up to 0.1, fading to none at 0.2. So a mirror
    // (roughness 0) and roughness 0.0525 are shaded alike, byte for byte; roughness 0.199 (the
    // chain, widened by a thousandth of the normal's change) and 0.2 (its slice, not widened)
    // differ only as the slice and the chain do (the tolerance of
    // TheUniformRoughnessShortcutsMatchTheGeneralPath: at most 8 codes, a mean under 0.25).
    RenderOptions o = pbr_options(128);
    const auto sphere = [](float roughness) {
        return scene_of(dot3::test::sphere(64, 32), material(0.95f, 1, roughness));
    };
    const Image mirror = draw(sphere(0), o), floor = draw(sphere(0.0525f), o);
    EXPECT_EQ(mirror.rgba, floor.rgba);
    const Image below = draw(sphere(0.199f), o), at = draw(sphere(0.2f), o);
    double sum = 0;
    for (std::size_t i = 0; i < below.rgba.size() && i < at.rgba.size(); ++i) {
        sum += std::abs(int(below.rgba[i]) - int(at.rgba[i]));
    }
    EXPECT_LE(max_difference(below, at), 8);
    EXPECT_LT(sum / double(below.rgba.size()), 0.25);
}

TEST(Pbr, TextureTransformAndTexCoordPlaceTheEmissiveTexture) {
    // An emissive plate, no light: each pixel is the texel it reads. The texture is red left of
    // u = 0.5 and green right of it; pixels (16, 32) and (48, 32) read u ~ 0.26 and ~ 0.74, (32,
    // 20) and (32, 44) v ~ 0.3 and ~ 0.7 (away from the edges, so within 1 code of 255 or 0).
    dot3::Material m = material(0, 0, 1);
    m.emissive = {1, 1, 1};
    m.emissive_texture.texture = 0;
    Scene s = scene_of(dot3::test::plane(4), m);
    s.textures.push_back(halves({255, 0, 0}, {0, 255, 0}));
    RenderOptions o = pbr_options(64);
    o.environment = dot3::EnvironmentChoice::none;
    const auto expect = [](const Image &im, int x, int y, int r, int g, const char *what) {
        EXPECT_NEAR(im.at(x, y)[0], r, 1) << what << " at " << x << "," << y;
        EXPECT_NEAR(im.at(x, y)[1], g, 1) << what << " at " << x << "," << y;
    };
    const Image plain = draw(s, o);
    expect(plain, 16, 32, 255, 0, "untransformed");
    expect(plain, 48, 32, 0, 255, "untransformed");
    Scene offset = s; // u' = u + 0.5, wrapping (REPEAT): the halves swap
    offset.materials[0].emissive_texture.offset = {0.5f, 0};
    const Image o1 = draw(offset, o, "transform-offset");
    expect(o1, 16, 32, 0, 255, "offset");
    expect(o1, 48, 32, 255, 0, "offset");
    Scene mirrored = s; // u' = 1 - u
    mirrored.materials[0].emissive_texture.scale = {-1, 1};
    mirrored.materials[0].emissive_texture.offset = {1, 0};
    const Image o2 = draw(mirrored, o);
    expect(o2, 16, 32, 0, 255, "scale -1, offset 1");
    expect(o2, 48, 32, 255, 0, "scale -1, offset 1");
    Scene turned = s; // rotation pi/2: u' = v, so the halves run top (red) to bottom (green)
    turned.materials[0].emissive_texture.rotation = kPi / 2;
    const Image o3 = draw(turned, o, "transform-rotation");
    expect(o3, 32, 20, 255, 0, "rotation");
    expect(o3, 32, 44, 0, 255, "rotation");
    Scene second = s; // TEXCOORD_1 carries the mapping, TEXCOORD_0 is all 0.25 (red)
    second.primitives[0].uvs = {std::vector<float>(s.primitives[0].uvs[0].size(), 0.25f),
                                s.primitives[0].uvs[0]};
    second.materials[0].emissive_texture.texcoord = 1;
    const Image o4 = draw(second, o);
    expect(o4, 16, 32, 255, 0, "texCoord 1");
    expect(o4, 48, 32, 0, 255, "texCoord 1");
    second.materials[0].emissive_texture.texcoord = 0;
    expect(draw(second, o), 48, 32, 255, 0, "texCoord 0 of 0.25s");
}

TEST(Pbr, EveryTextureReadsThroughItsOwnTransformAndSet) {
    // Base colour, metallic-roughness and occlusion in the neutral studio: a texture offset
    // by its KHR_texture_transform (or read from TEXCOORD_1 that holds the offset UVs) draws what
    // the same texture draws over UVs offset on the mesh, within 1 code; without the offset the
    // picture differs by far more (each texture's halves differ strongly).
    const TestMesh plain = dot3::test::plane(4);
    const TestMesh shifted =
        dot3::test::plane(4, [](float, float, float &u, float &) { u += 0.5f; });
    RenderOptions o = pbr_options(64);
    struct Slot {
        const char *name;
        dot3::TextureRef dot3::Material::*ref;
        dot3::Texture texture;
    };
    const Slot slots[] = {
        {"base colour", &dot3::Material::base_color_texture, halves({255, 40, 40}, {40, 255, 40})},
        {"metallic-roughness", &dot3::Material::gloss_texture, halves({0, 255, 0}, {0, 50, 255})},
        {"occlusion", &dot3::Material::occlusion_texture, halves({255, 255, 255}, {40, 40, 40})},
    };
    for (const Slot &slot : slots) {
        SCOPED_TRACE(slot.name);
        dot3::Material m = material(0.8f, 0, 1);
        m.metallic = 1; // the metallic-roughness texture's blue scales it
        (m.*slot.ref).texture = 0;
        m.gloss_from_roughness = true;
        Scene reference = scene_of(shifted, m);
        reference.textures.push_back(slot.texture);
        const Image want = draw(reference, o);
        Scene transformed = scene_of(plain, m);
        transformed.textures.push_back(slot.texture);
        (transformed.materials[0].*slot.ref).offset = {0.5f, 0};
        EXPECT_LE(max_difference(draw(transformed, o), want), 1) << "KHR_texture_transform";
        Scene second = scene_of(plain, m);
        second.textures.push_back(slot.texture);
        second.primitives[0].uvs.push_back(shifted.uvs);
        (second.materials[0].*slot.ref).texcoord = 1;
        EXPECT_LE(max_difference(draw(second, o), want), 1) << "texCoord 1";
        Scene untransformed = scene_of(plain, m);
        untransformed.textures.push_back(slot.texture);
        EXPECT_GT(max_difference(draw(untransformed, o), want), 20);
    }
}

TEST(Pbr, VertexColourMultipliesTheBaseColour) {
    // COLOR_0 (1, 0.5, 0.25) on a white material draws what base colour factor (1, 0.5, 0.25)
    // draws, within 1 code; in a uniform environment, so the whole plate shows it.
    RenderOptions o = pbr_options(64);
    o.environment_image = uniform_environment(1);
    o.environment_intensity = 0.8f;
    const TestMesh plane = dot3::test::plane(4);
    dot3::Material tinted = material(1, 0, 1);
    tinted.base_color = {1, 0.5f, 0.25f, 1};
    const Image want = draw(scene_of(plane, tinted), o);
    Scene coloured = scene_of(plane, material(1, 0, 1));
    for (std::size_t v = 0; v < plane.vertex_count(); ++v) {
        coloured.primitives[0].colors.insert(coloured.primitives[0].colors.end(),
                                             {1, 0.5f, 0.25f, 1});
    }
    const Image got = draw(coloured, o, "vertex-colour");
    EXPECT_LE(max_difference(got, want), 1);
    EXPECT_LT(got.at(32, 32)[2], got.at(32, 32)[0] - 60) << "blue is a quarter of red, linear";
}

// --- KHR_materials_clearcoat, KHR_materials_specular's textures, KHR_materials_transmission ---

// An equirectangular environment: `front` toward +Z (z > 0), `back` toward -Z.
std::shared_ptr<const dot3::EnvironmentImage> front_back_environment(std::array<float, 3> front,
                                                                     std::array<float, 3> back) {
    auto e = std::make_shared<dot3::EnvironmentImage>();
    e->width = 256;
    e->height = 128;
    for (int y = 0; y < e->height; ++y) {
        for (int x = 0; x < e->width; ++x) {
            // three.js's layout: the centre column +X, three quarters across +Z.
            const float phi = 2 * kPi * ((float(x) + 0.5f) / float(e->width) - 0.5f);
            const auto &c = std::sin(phi) > 0 ? front : back;
            e->rgb.insert(e->rgb.end(), c.begin(), c.end());
        }
    }
    return e;
}

dot3::Texture rgba_texture(std::uint8_t r, std::uint8_t g, std::uint8_t b, std::uint8_t a) {
    dot3::Texture t = solid_texture(r, g, b);
    for (std::size_t i = 3; i < t.image.rgba.size(); i += 4) {
        t.image.rgba[i] = a;
    }
    return t;
}

std::array<float, 3> decoded_at(const Image &image, int x, int y) {
    const std::uint8_t *p = image.at(x, y);
    return {linear_of(p[0]), linear_of(p[1]), linear_of(p[2])};
}

TEST(Pbr, ClearcoatZeroRendersAsWithoutTheExtension) {
    // clearcoatFactor 0 (with a coat roughness and a coat normal map) leaves every byte as the
    // same material without the extension: in the environment and under a light.
    const TestMesh sphere = dot3::test::sphere(48, 24);
    RenderOptions o = pbr_options(96);
    o.environment_image = uniform_environment(1);
    o.environment_intensity = 0.6f;
    o.lights_given = false; // the key light as well
    const dot3::Material plain = material(0.6f, 0.3f, 0.4f);
    dot3::Material coated = plain;
    coated.has_clearcoat = true;
    coated.clearcoat = 0;
    coated.clearcoat_roughness = 0.1f;
    Scene s = scene_of(sphere, coated);
    s.textures.push_back(solid_texture(180, 128, 230));
    s.materials[0].clearcoat_normal_texture.texture = 0;
    const Image want = draw(scene_of(sphere, plain), o), got = draw(s, o, "clearcoat-0");
    EXPECT_EQ(max_difference(got, want), 0);
}

TEST(Pbr, ClearcoatAddsItsFresnelWeightedReflection) {
    // A rough black dielectric under a uniform white environment, coated (clearcoat 1, coat
    // roughness 0.2): facing the camera the coat reflects Fc = 0.04 and leaves the base 0.96 of
    // its light, so the coated sphere is base x 0.96 + what an uncoated black dielectric of the
    // coat's roughness (F0 0.04, the same DFG table) reflects, within 0.006 decoded (about two
    // codes there); toward the rim the coat's Fresnel makes it brighter than the base alone.
    RenderOptions o = pbr_options(128);
    o.camera.pitch = 0;
    o.environment_image = uniform_environment(1);
    const TestMesh sphere = dot3::test::sphere(64, 32);
    const Image base = draw(scene_of(sphere, material(0, 0, 1)), o, "clearcoat-base");
    const Image layer = draw(scene_of(sphere, material(0, 0, 0.2f)), o);
    dot3::Material m = material(0, 0, 1);
    m.has_clearcoat = true;
    m.clearcoat = 1;
    m.clearcoat_roughness = 0.2f;
    const Image coated = draw(scene_of(sphere, m), o, "clearcoat-1");
    const int r = disc_radius(coated), c = coated.width / 2;
    ASSERT_GT(r, 30);
    const float want = decoded_at(base, c, c)[1] * 0.96f + decoded_at(layer, c, c)[1];
    EXPECT_NEAR(decoded_at(coated, c, c)[1], want, 0.006f);
    EXPECT_GT(decoded_at(coated, c, c)[1], decoded_at(base, c, c)[1] + 0.02f);
    const int rim = c + r * 9 / 10;
    EXPECT_GT(decoded_at(coated, rim, c)[1], decoded_at(base, rim, c)[1] + 0.05f);
    EXPECT_GT(decoded_at(coated, rim, c)[1], 2 * decoded_at(coated, c, c)[1]);
}

TEST(Pbr, ClearcoatNormalMapMovesOnlyTheCoatsHighlight) {
    // A plate facing the camera, lit head-on, a rough black base under a coat of roughness 0.3:
    // at the centre N = V = L = H, so the coat's lobe is 0.04 D V = 0.04 / (4 pi alpha^2) and
    // the base's 0.04 / (4 pi), the base weighted by 1 - 0.04. The light is set so the sum is
    // 0.8 (within 3 codes). A coat normal map tilted by 15 degrees takes the coat's highlight
    // away from the centre (below 0.05) and leaves the uncoated plate's bytes as they were.
    const float alpha = 0.3f * 0.3f;
    RenderOptions o = pbr_options(128);
    o.camera.pitch = 0;
    o.environment = dot3::EnvironmentChoice::none;
    dot3::Light l;
    l.direction = {0, 0, -1};
    l.intensity = 0.8f * 4 * kPi / (0.04f * (1 / (alpha * alpha) + 0.96f));
    o.lights = {l};
    const TestMesh plane = dot3::test::plane(16);
    dot3::Material m = material(0, 0, 1);
    m.has_clearcoat = true;
    m.clearcoat = 1;
    m.clearcoat_roughness = 0.3f;
    const Image flat = draw(scene_of(plane, m), o, "clearcoat-highlight");
    EXPECT_NEAR(flat.at(64, 64)[0], srgb8(0.8f), 3);
    Scene tilted = scene_of(plane, m);
    // (160, 128, 245): x 0.255, z 0.92, about 15 degrees off the geometry's normal.
    tilted.textures.push_back(solid_texture(160, 128, 245));
    tilted.materials[0].clearcoat_normal_texture.texture = 0;
    const Image moved = draw(tilted, o, "clearcoat-highlight-tilted");
    EXPECT_LT(decoded_at(moved, 64, 64)[0], 0.05f);
    // Without a coat the same map changes nothing: it is the coat's alone.
    tilted.materials[0].clearcoat = 0;
    Scene bare = scene_of(plane, m);
    bare.materials[0].clearcoat = 0;
    EXPECT_EQ(max_difference(draw(tilted, o), draw(bare, o)), 0);
}

TEST(Pbr, SpecularTexturesEqualTheSameFactorsAsConstants) {
    // KHR_materials_specular: specularTexture's alpha 128 (0.502) and a specularColorTexture of
    // sRGB (255, 188, 137) (linear 1, 0.503, 0.250) with factors 1 draw what specularFactor 0.5
    // and specularColorFactor (1, 0.5, 0.25) draw, within 1 code everywhere; without the
    // textures the sphere differs by more than 5 codes.
    RenderOptions o = pbr_options(96);
    o.environment_image = uniform_environment(1);
    const TestMesh sphere = dot3::test::sphere(48, 24);
    dot3::Material factors = material(0.5f, 0, 0.3f);
    factors.ior = 3; // F0 0.25: the specular shows
    factors.specular_factor = 0.5f;
    factors.specular_color_factor = {1, 0.5f, 0.25f};
    const Image want = draw(scene_of(sphere, factors), o, "specular-factors");
    dot3::Material textured = material(0.5f, 0, 0.3f);
    textured.ior = 3;
    Scene s = scene_of(sphere, textured);
    const Image untextured = draw(s, o);
    s.textures.push_back(rgba_texture(0, 0, 0, 128));
    s.textures.push_back(rgba_texture(255, 188, 137, 255));
    s.materials[0].specular_texture.texture = 0;
    s.materials[0].specular_color_texture.texture = 1;
    EXPECT_LE(max_difference(draw(s, o, "specular-textures"), want), 1);
    EXPECT_GT(max_difference(untextured, want), 5);
}

TEST(Pbr, TransmissionShowsTheEnvironmentBehindTheSphere) {
    // A smooth white dielectric sphere, seen from +Z in an environment green behind it (-Z) and
    // red in front (+Z). Transmission 1: the sphere shows the green behind it (0.96 of 0.8, less
    // the coat-free Fresnel, within 0.05 decoded at the centre; above code 150 to half its
    // radius) with only its Fresnel reflection of red; transmission 0: its diffuse lobe shows the
    // red it faces.
    RenderOptions o = pbr_options(96);
    o.camera.pitch = 0;
    o.environment_image = front_back_environment({0.8f, 0, 0}, {0, 0.8f, 0});
    const TestMesh sphere = dot3::test::sphere(64, 32);
    dot3::Material m = material(1, 0, 0);
    m.transmission = 1;
    const Image through = draw(scene_of(sphere, m), o, "transmission-1");
    const int r = disc_radius(through), c = through.width / 2;
    ASSERT_GT(r, 20);
    EXPECT_NEAR(decoded_at(through, c, c)[1], 0.96f * 0.8f, 0.05f);
    EXPECT_LT(decoded_at(through, c, c)[0], 0.06f);
    for (const int d : {-r / 2, -r / 4, r / 4, r / 2}) {
        EXPECT_GT(through.at(c + d, c)[1], 150) << d;
        EXPECT_GT(through.at(c, c + d)[1], 150) << d;
        EXPECT_LT(through.at(c + d, c)[0], 80) << d;
    }
    m.transmission = 0;
    const Image opaque = draw(scene_of(sphere, m), o, "transmission-0");
    EXPECT_GT(opaque.at(c, c)[0], opaque.at(c, c)[1] + 100);
    EXPECT_EQ(opaque.at(c, c)[3], 255);
    EXPECT_EQ(through.at(c, c)[3], 255) << "drawn opaque";
}

// The smallest budget (bytes) check_render_budget lets `s` render within, by bisection.
std::size_t smallest_budget(const Scene &s, RenderOptions o) {
    std::size_t lo = 0, hi = std::size_t(1) << 34;
    while (hi - lo > 1) {
        o.budget.max_bytes = lo + (hi - lo) / 2;
        (dot3::check_render_budget(s, o) ? hi : lo) = o.budget.max_bytes;
    }
    return hi;
}

TEST(Pbr, BudgetCountsEveryExtensionTexture) {
    // One 1024^2 texture, in the scene either way (its decoded pixels are counted alike): named
    // by one extension reference, shading pbr uploads it with its mips (4 bytes a texel, a third
    // more, and the CPU's mips besides: 4 MiB x (4/3 + 1/3), 6.99 MB); under dot3 shading it is not
    // read and costs nothing more.
    dot3::TextureRef dot3::Material::*const refs[] = {
        &dot3::Material::specular_texture,         &dot3::Material::specular_color_texture,
        &dot3::Material::clearcoat_texture,        &dot3::Material::clearcoat_roughness_texture,
        &dot3::Material::clearcoat_normal_texture, &dot3::Material::transmission_texture};
    Scene plain = scene_of(dot3::test::plane(1), material(0.5f, 0, 0.5f));
    plain.textures.push_back(solid_texture(200, 100, 50, 1024));
    RenderOptions o = pbr_options(64);
    const std::size_t without = smallest_budget(plain, o);
    RenderOptions deck = o;
    deck.shading = dot3::Shading::dot3;
    const std::size_t deck_without = smallest_budget(plain, deck);
    for (const auto ref : refs) {
        Scene s = plain;
        s.materials[0].has_clearcoat = true;
        s.materials[0].transmission = 1;
        dot3::TextureRef r;
        r.texture = 0;
        s.materials[0].*ref = r;
        const std::size_t with = smallest_budget(s, o);
        EXPECT_GE(with, without + 6900000);
        EXPECT_LE(with, without + 7100000);
        EXPECT_EQ(smallest_budget(s, deck), deck_without);
    }
}

} // namespace
