// The DOT3 renderer on the real EGL context (Mesa llvmpipe on CI), checked against analytic
// values, invariances, the debug views' documented colours and reference images.

#include "dot3/encode.hpp"
#include "dot3/image.hpp"
#include "dot3/render.hpp"
#include "dot3/scene.hpp"

#include "gltf_builder.hpp"
#include "meshes.hpp"
#include "seam_scene.hpp"
#include "shared_context.hpp"

#include <gtest/gtest.h>
#include <png.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

namespace {

using dot3::Image;
using dot3::Light;
using dot3::RenderOptions;
using dot3::Scene;
using dot3::test::TestMesh;

constexpr float kPi = 3.14159265358979f;

dot3::RenderContext &context() {
    return dot3::test::shared_context();
}

int srgb8(float linear) {
    const float c = std::clamp(linear, 0.0f, 1.0f);
    const float s = c <= 0.0031308f ? c * 12.92f : 1.055f * std::pow(c, 1 / 2.4f) - 0.055f;
    return int(std::lround(s * 255));
}

dot3::Texture solid_texture(std::uint8_t r, std::uint8_t g, std::uint8_t b, int size = 8) {
    dot3::Texture t;
    t.image.width = t.image.height = size;
    for (int i = 0; i < size * size; ++i) {
        t.image.rgba.insert(t.image.rgba.end(), {r, g, b, 255});
    }
    return t;
}

Scene scene_of(const TestMesh &m, dot3::Material material = {}) {
    Scene s;
    dot3::Primitive p;
    p.positions = m.positions;
    p.normals = m.normals;
    p.uvs = {m.uvs};
    p.indices = m.indices;
    p.material = 0;
    s.primitives.push_back(std::move(p));
    s.materials.push_back(material);
    return s;
}

dot3::Material matte(float albedo) {
    dot3::Material m;
    m.base_color = {albedo, albedo, albedo, 1};
    m.specular = {0, 0, 0};
    return m;
}

RenderOptions options(int size = 64) {
    RenderOptions o;
    o.width = o.height = size;
    o.ambient = {0, 0, 0};
    o.background = {0, 0, 0, 0};
    return o;
}

Light directional(float x, float y, float z, float intensity = 1) {
    Light l;
    const float len = std::sqrt(x * x + y * y + z * z);
    l.direction = {x / len, y / len, z / len};
    l.intensity = intensity;
    return l;
}

Image draw(const Scene &s, const RenderOptions &o) {
    auto r = dot3::render(context(), s, o);
    EXPECT_TRUE(r) << (r ? "" : r.error().message);
    return r ? std::move(r.value()) : Image{};
}

const std::uint8_t *centre(const Image &i) {
    return i.at(i.width / 2, i.height / 2);
}

TEST(Render, FlatSurfaceGivesAlbedoTimesCosine) {
    Scene s = scene_of(dot3::test::plane(4), matte(0.5f));
    s.textures.push_back(solid_texture(128, 128, 255));
    s.materials[0].normal_texture.texture = 0;
    for (float degrees : {0.0f, 30.0f, 60.0f, 75.0f}) {
        const float t = degrees * kPi / 180;
        RenderOptions o = options();
        o.lights = {directional(-std::sin(t), 0, -std::cos(t))};
        o.lights_given = true;
        const Image image = draw(s, o);
        ASSERT_EQ(image.width, 64);
        // The map's (128,128,255) is n = (0.0039, 0.0039, 1): albedo * n.L to within 2/255.
        const float n[3] = {128 / 127.5f - 1, 128 / 127.5f - 1, 1};
        const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        const float ndl = (n[0] * std::sin(t) + n[2] * std::cos(t)) / len;
        const int want = srgb8(0.5f * ndl);
        for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(centre(image)[c], want, 2) << degrees << " degrees, channel " << c;
        }
        EXPECT_EQ(centre(image)[3], 255);
    }
}

// A glTF whose NORMALs are all of zero length (undefined in glTF; normalized, black) is lit as
// its face: the loader gives each vertex its triangles' area-weighted normal, here +Z.
TEST(Render, ZeroLengthNormalsAreLitAsTheFaceNormal) {
    dot3::test::TestMesh m = dot3::test::plane(4);
    std::fill(m.normals.begin(), m.normals.end(), 0.0f);
    auto loaded = dot3::load_gltf(dot3::test::asset_from_mesh(m).glb());
    ASSERT_TRUE(loaded) << loaded.error().message;
    Scene s = std::move(loaded.value());
    s.materials = {matte(0.5f)};
    s.primitives.at(0).material = 0;
    const float t = 60 * kPi / 180;
    RenderOptions o = options();
    o.lights = {directional(-std::sin(t), 0, -std::cos(t))};
    o.lights_given = true;
    const Image image = draw(s, o);
    ASSERT_EQ(image.width, 64);
    // albedo * n.L with n = +Z: 0.5 cos 60 = 0.25 linear, to within 2/255 as the flat surface.
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(centre(image)[c], srgb8(0.5f * std::cos(t)), 2) << "channel " << c;
    }
    EXPECT_EQ(centre(image)[3], 255);
}

TEST(Render, TransparentBackgroundHasZeroAlpha) {
    Scene s = scene_of(dot3::test::plane(1), matte(0.5f));
    const Image image = draw(s, options());
    EXPECT_EQ(image.at(0, 0)[3], 0);
    EXPECT_EQ(centre(image)[3], 255);
    RenderOptions o = options();
    o.background = {1, 0, 0, 1};
    const Image red = draw(s, o);
    EXPECT_EQ(red.at(0, 0)[0], 255);
    EXPECT_EQ(red.at(0, 0)[3], 255);
}

// A translucent background keeps its colour: the read-back is premultiplied (sRGB colour times
// alpha) and the PNG holds the colour as given. ff880080: sRGB (255, 136, 0), alpha 128. The clear
// had been straight, so the encoder's division by alpha saturated green to 255.
TEST(Render, TranslucentBackgroundKeepsItsColourInThePng) {
    Scene s = scene_of(dot3::test::plane(1), matte(0.5f));
    RenderOptions o = options();
    const auto lin = [](float c) { return std::pow((c + 0.055f) / 1.055f, 2.4f); };
    o.background = {1.0f, lin(136.0f / 255.0f), 0.0f, 128.0f / 255.0f};
    const Image image = draw(s, o);
    const std::uint8_t *corner = image.at(0, 0);
    EXPECT_NEAR(corner[0], 128, 1); // 255 * 128 / 255
    EXPECT_NEAR(corner[1], 68, 1);  // 136 * 128 / 255 = 68.3
    EXPECT_EQ(corner[2], 0);
    EXPECT_EQ(corner[3], 128);
    const auto png = dot3::encode_image(image, dot3::EncodeOptions{});
    ASSERT_TRUE(png);
    const auto back = dot3::decode_image(*png);
    ASSERT_TRUE(back);
    const std::uint8_t *t = back->at(0, 0);
    EXPECT_NEAR(t[0], 255, 2);
    EXPECT_NEAR(t[1], 136, 2);
    EXPECT_EQ(t[2], 0);
    EXPECT_EQ(t[3], 128);
}

// The budget counts the encoded answer as it will be made: a 16-bit PNG holds twice the 8-bit
// bytes, WebP a straight copy and its encoder's ARGB besides. 1024x1024 at msaa 1: 16 bytes a
// pixel for 8-bit PNG, 20 for 16-bit, 24 for WebP; the plane itself is a few hundred bytes.
TEST(Render, BudgetCountsTheAnswersFormat) {
    const Scene s = scene_of(dot3::test::plane(1), matte(0.5f));
    RenderOptions o = options();
    o.width = o.height = 1024;
    o.msaa = 1;
    const std::size_t pixels = 1024 * 1024;
    o.budget.max_bytes = pixels * 16 + (1u << 20);
    EXPECT_TRUE(dot3::check_render_budget(s, o));
    o.bit_depth = 16;
    auto r = dot3::check_render_budget(s, o);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, dot3::ErrorCode::too_large);
    o.bit_depth = 8;
    o.format = dot3::ImageFormat::webp;
    r = dot3::check_render_budget(s, o);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, dot3::ErrorCode::too_large);
    o.budget.max_bytes = pixels * 24 + (1u << 20);
    EXPECT_TRUE(dot3::check_render_budget(s, o));
}

// A raw view at bit_depth 16 draws into a 16-bit colour buffer and reads back 16 bits besides
// the 8-bit copy: 4 (depth) + 8 (colour) + 12 (read-back) + 8 (answer) = 32 bytes a pixel at
// msaa 1, against the shaded view's 20.
TEST(Render, BudgetCountsTheSixteenBitFramebufferOfRawViews) {
    const Scene s = scene_of(dot3::test::plane(1), matte(0.5f));
    RenderOptions o = options();
    o.width = o.height = 1024;
    o.msaa = 1;
    o.bit_depth = 16;
    const std::size_t pixels = 1024 * 1024;
    o.budget.max_bytes = pixels * 20 + (1u << 20);
    EXPECT_TRUE(dot3::check_render_budget(s, o)); // shaded: 8-bit read-back, widened
    o.view = dot3::View::normal;
    auto r = dot3::check_render_budget(s, o);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, dot3::ErrorCode::too_large);
    o.budget.max_bytes = pixels * 32 + (1u << 20);
    EXPECT_TRUE(dot3::check_render_budget(s, o));
}

// A square pyramid, apex toward the camera, each face with its own exact normal: (0, -+0.6,
// 0.8) and (-+0.6, 0, 0.8). Their encodings n * 0.5 + 0.5 hold 0.5 and 0.9, each half-way
// between two 8-bit levels, so an 8-bit read-back is off by 1/510 in those channels wherever the
// face is; read back at 16 bits they are within 1/131070.
Scene pyramid() {
    TestMesh m;
    const float corners[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
    for (int f = 0; f < 4; ++f) {
        const float *a = corners[f], *b = corners[(f + 1) % 4];
        const float nx = 0.6f * (a[1] == b[1] ? 0 : a[0]), ny = 0.6f * (a[0] == b[0] ? 0 : a[1]);
        for (const float *p : {a, b}) {
            m.positions.insert(m.positions.end(), {p[0], p[1], 0});
        }
        m.positions.insert(m.positions.end(), {0, 0, 0.75f});
        for (int v = 0; v < 3; ++v) {
            m.normals.insert(m.normals.end(), {nx, ny, 0.8f});
            m.uvs.insert(m.uvs.end(),
                         {m.positions[m.positions.size() - 9 + std::size_t(v) * 3] * 0.5f + 0.5f,
                          0.5f - m.positions[m.positions.size() - 8 + std::size_t(v) * 3] * 0.5f});
            m.indices.push_back(std::uint32_t(f * 3 + v));
        }
    }
    return scene_of(m, matte(0.5f));
}

// The largest difference, over the covered pixels of a 16-bit PNG of the pyramid's normal view,
// between a channel (as a fraction of 65535) and the nearest face's encoding; and how many
// pixels each face covers.
// A 16-bit RGBA PNG's samples in host order, read with libpng's low-level API (no gamma or
// format conversion); empty when it is not one. Not OpenImageIO: its allocations need ASan's slow
// unwinder for tests/lsan.supp, which deadlocks against llvmpipe's JIT in this GL test.
struct PngSource {
    const std::vector<std::uint8_t> *bytes;
    std::size_t at;
};

void read_from_memory(png_structp read, png_bytep out, png_size_t n) {
    auto *src = static_cast<PngSource *>(png_get_io_ptr(read));
    if (src->at + n > src->bytes->size()) {
        png_error(read, "truncated");
    }
    std::copy_n(src->bytes->data() + src->at, n, out);
    src->at += n;
}

// libpng's header, then its rows into `rows` (width * 4 samples each) once `rows` is given: each
// in a frame of its own holding nothing with a destructor, as libpng's longjmp on an error needs.
bool png16_header(png_structp read, png_infop info, png_uint_32 &w, png_uint_32 &h) {
    if (setjmp(png_jmpbuf(read))) {
        return false;
    }
    png_read_info(read, info);
    if (png_get_bit_depth(read, info) != 16 ||
        png_get_color_type(read, info) != PNG_COLOR_TYPE_RGB_ALPHA) {
        return false;
    }
    png_set_swap(read); // big-endian samples to host order
    png_read_update_info(read, info);
    w = png_get_image_width(read, info);
    h = png_get_image_height(read, info);
    return true;
}

bool png16_rows(png_structp read, std::uint16_t *rows, png_uint_32 w, png_uint_32 h) {
    if (setjmp(png_jmpbuf(read))) {
        return false;
    }
    for (png_uint_32 y = 0; y < h; ++y) {
        png_read_row(read, reinterpret_cast<png_bytep>(rows + std::size_t(y) * w * 4), nullptr);
    }
    return true;
}

std::vector<std::uint16_t> read_png16(const std::vector<std::uint8_t> &png) {
    png_structp read = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = read ? png_create_info_struct(read) : nullptr;
    PngSource source{&png, 0};
    std::vector<std::uint16_t> samples;
    png_uint_32 w = 0, h = 0;
    if (info != nullptr) {
        png_set_read_fn(read, &source, read_from_memory);
        if (png16_header(read, info, w, h)) {
            samples.resize(std::size_t(w) * h * 4);
            if (!png16_rows(read, samples.data(), w, h)) {
                samples.clear();
            }
        }
    }
    png_destroy_read_struct(&read, &info, nullptr);
    return samples;
}

std::pair<double, std::array<int, 4>> pyramid_normal_error(const std::vector<std::uint8_t> &png) {
    const std::vector<std::uint16_t> samples = read_png16(png);
    EXPECT_FALSE(samples.empty()) << "not a 16-bit RGBA PNG";
    if (samples.empty()) {
        return {1.0, {}};
    }
    const double faces[4][3] = {{0.5, 0.2, 0.9}, {0.8, 0.5, 0.9}, {0.5, 0.8, 0.9}, {0.2, 0.5, 0.9}};
    double worst = 0;
    std::array<int, 4> covered{};
    for (std::size_t p = 0; p < samples.size(); p += 4) {
        if (samples[p + 3] != 65535) {
            continue; // the background
        }
        double best = 1;
        int face = 0;
        for (int f = 0; f < 4; ++f) {
            double e = 0;
            for (int c = 0; c < 3; ++c) {
                e = std::max(e, std::fabs(samples[p + std::size_t(c)] / 65535.0 - faces[f][c]));
            }
            if (e < best) {
                best = e;
                face = f;
            }
        }
        worst = std::max(worst, best);
        ++covered[std::size_t(face)];
    }
    return {worst, covered};
}

TEST(Render, NormalViewAtSixteenBitsHoldsTheNormalsWithoutEightBitSteps) {
    const Scene s = pyramid();
    RenderOptions o = options(96);
    o.view = dot3::View::normal;
    o.msaa = 1; // every covered pixel one face's normal, no edge blends
    o.camera.pitch = 0;
    o.bit_depth = 16;
    auto image = dot3::render(context(), s, o);
    ASSERT_TRUE(image) << image.error().message;
    ASSERT_EQ(image->rgba16.size(), image->rgba.size()); // read back at 16 bits
    dot3::EncodeOptions e;
    e.bit_depth = 16;
    const auto png16 = dot3::encode_image(*image, e);
    ASSERT_TRUE(png16);
    const auto [error16, covered] = pyramid_normal_error(*png16);
    for (int n : covered) {
        EXPECT_GT(n, 500); // each face fills a good part of the 96 x 96 frame
    }
    EXPECT_LT(error16, 1.0 / 1024) << "16-bit read-back, max error " << error16;
    EXPECT_LT(error16, 2.0 / 65535); // the 16-bit rounding, and a float normal's last bits
    // The 8-bit read-back widened to 16 bits misses by half an 8-bit step.
    o.bit_depth = 8;
    auto image8 = dot3::render(context(), s, o);
    ASSERT_TRUE(image8);
    EXPECT_TRUE(image8->rgba16.empty());
    const auto png8 = dot3::encode_image(*image8, e);
    ASSERT_TRUE(png8);
    const double error8 = pyramid_normal_error(*png8).first;
    EXPECT_GT(error8, 1.0 / 1024) << "8-bit read-back, max error " << error8;
    std::printf("pyramid normals: max error %.3g with the 16-bit read-back, %.3g with 8 bits\n",
                error16, error8);
}

std::vector<std::uint8_t> read_bytes(const std::string &path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

struct AngleStats {
    double mean = 0, p95 = 0;
    std::size_t compared = 0, coverage_differs = 0;
};

// Angles between two 16-bit normal images (RGB = n * 0.5 + 0.5, A = coverage) over the pixels
// both cover whose four neighbours both cover too: a silhouette pixel's centre may fall on
// either side of an edge in two rasterizers.
AngleStats normal_angles(const std::vector<std::uint16_t> &a, const std::vector<std::uint16_t> &b,
                         int size) {
    AngleStats stats;
    const auto covered = [&](int x, int y) {
        const std::size_t p = (std::size_t(y) * std::size_t(size) + std::size_t(x)) * 4 + 3;
        return x >= 0 && y >= 0 && x < size && y < size && a[p] > 32767 && b[p] > 32767;
    };
    std::vector<double> angles;
    for (int y = 0; y < size; ++y) {
        for (int x = 0; x < size; ++x) {
            const std::size_t p = (std::size_t(y) * std::size_t(size) + std::size_t(x)) * 4;
            stats.coverage_differs += (a[p + 3] > 32767) != (b[p + 3] > 32767);
            if (!covered(x, y) || !covered(x - 1, y) || !covered(x + 1, y) || !covered(x, y - 1) ||
                !covered(x, y + 1)) {
                continue;
            }
            double na[3], nb[3], la = 0, lb = 0, dot = 0;
            for (std::size_t c = 0; c < 3; ++c) {
                na[c] = a[p + c] / 65535.0 * 2 - 1;
                nb[c] = b[p + c] / 65535.0 * 2 - 1;
                la += na[c] * na[c];
                lb += nb[c] * nb[c];
                dot += na[c] * nb[c];
            }
            angles.push_back(std::acos(std::clamp(dot / std::sqrt(la * lb), -1.0, 1.0)) * 180 /
                             3.14159265358979);
        }
    }
    stats.compared = angles.size();
    if (angles.empty()) {
        return stats;
    }
    for (double d : angles) {
        stats.mean += d / double(angles.size());
    }
    std::sort(angles.begin(), angles.end());
    stats.p95 = angles[angles.size() * 95 / 100];
    return stats;
}

// tests/tools/blender_normals.py made the fixture with Blender 3.4's Cycles: a UV sphere whose
// normal map Blender baked from a displaced copy in MikkTSpace tangent space, exported without
// TANGENT (dot3 computes MikkTSpace), and Blender's own world normals of that mesh and map
// through the exported camera, one sample at each pixel's centre. dot3's normal view must
// rebuild the same normal: MikkTSpace's per-pixel bitangent, and the map filtered finely enough
// (at 8 bits llvmpipe's filtering alone cost 0.2 degrees on average).
void expect_normals_match_blender(const std::string &layout) {
    const std::string dir = std::string(DOT3_SOURCE_DIR) + "/tests/reference/blender_normals/";
    const auto glb = read_bytes(dir + layout + ".glb");
    const auto expected = read_png16(read_bytes(dir + layout + "_normals.png"));
    ASSERT_FALSE(glb.empty());
    constexpr int kSize = 256;
    ASSERT_EQ(expected.size(), std::size_t(kSize) * kSize * 4);
    auto scene = dot3::load_gltf(glb);
    ASSERT_TRUE(scene) << scene.error().message;
    RenderOptions o = options(kSize);
    o.view = dot3::View::normal;
    o.asset_camera = 0;
    o.msaa = 1; // each pixel's centre, as Blender sampled it
    o.bit_depth = 16;
    auto image = dot3::render(context(), *scene, o);
    ASSERT_TRUE(image) << image.error().message;
    dot3::EncodeOptions e;
    e.bit_depth = 16;
    const auto png = dot3::encode_image(*image, e);
    ASSERT_TRUE(png);
    const auto got = read_png16(*png);
    ASSERT_EQ(got.size(), expected.size());
    const AngleStats stats = normal_angles(got, expected, kSize);
    EXPECT_GT(stats.compared, 25000u); // the sphere fills a good part of the frame
    EXPECT_LT(stats.coverage_differs, 8u) << "the cameras differ";
    EXPECT_LE(stats.mean, 0.3) << layout;
    EXPECT_LE(stats.p95, 1.0) << layout;
    std::printf("%s UVs against Blender: %zu pixels, mean %.3f deg, p95 %.3f deg\n", layout.c_str(),
                stats.compared, stats.mean, stats.p95);
}

TEST(RenderNormals, MatchBlendersRenderOfItsOwnBake) {
    expect_normals_match_blender("native");
}

TEST(RenderNormals, MatchBlendersRenderOfItsOwnBakeOnMirroredUvs) {
    expect_normals_match_blender("mirrored");
}

TEST(Render, TiltedTexelOnRotatedUvsLeansTheRightWay) {
    // The texel leans toward +u (n = (0.5, 0, 0.87)); u runs down the plane, so the world normal
    // leans toward -Y: in the normal view green is below the middle and red stays in the middle.
    TestMesh m = dot3::test::plane(2, [](float x, float y, float &u, float &v) {
        u = (1 - y) / 2;
        v = (1 - x) / 2;
    });
    Scene s = scene_of(m, matte(0.5f));
    s.textures.push_back(solid_texture(std::uint8_t(0.5f * 127.5f + 127.5f), 128,
                                       std::uint8_t(0.866f * 127.5f + 127.5f)));
    s.materials[0].normal_texture.texture = 0;
    RenderOptions o = options();
    o.view = dot3::View::normal;
    const Image image = draw(s, o);
    EXPECT_NEAR(centre(image)[0], 128, 3);
    EXPECT_NEAR(centre(image)[1], std::lround((-0.5f * 0.5f + 0.5f) * 255), 3);
    // And shaded: a light from below is brighter than the same light from above.
    RenderOptions below = options(), above = options();
    below.lights = {directional(0, 0.7f, -0.7f)};
    above.lights = {directional(0, -0.7f, -0.7f)};
    below.lights_given = above.lights_given = true;
    EXPECT_GT(centre(draw(s, below))[0], centre(draw(s, above))[0] + 40);
}

// A glTF sampler's wrap modes: u runs 0..2 across the plane over a texture red on its left half
// and blue on its right. Sampled at u = 0.37, 0.79, 1.21 and 1.63, REPEAT reads red, blue, red,
// blue; CLAMP_TO_EDGE keeps the last column (blue) past 1; MIRRORED_REPEAT reads 1.21 as 0.79
// and 1.63 as 0.37.
TEST(Render, SamplerWrapModesRepeatClampAndMirror) {
    TestMesh m = dot3::test::plane(8, [](float x, float, float &u, float &v) {
        u = 1 + x;
        v = 0.5f;
    });
    Scene s = scene_of(m, matte(1));
    dot3::Texture t;
    t.image.width = 8;
    t.image.height = 8;
    for (int y = 0; y < 8; ++y) {
        for (int x = 0; x < 8; ++x) {
            t.image.rgba.insert(t.image.rgba.end(), {std::uint8_t(x < 4 ? 255 : 0), 0,
                                                     std::uint8_t(x < 4 ? 0 : 255), 255});
        }
    }
    s.textures.push_back(t);
    s.materials[0].base_color_texture.texture = 0;
    RenderOptions o = options(128);
    o.ambient = {1, 1, 1};
    o.lights_given = true; // none: the ambient term alone, the texture as it is
    o.camera.pitch = 0;
    const struct {
        int mode;
        const char *reads; // r or b at the four samples
    } cases[] = {{10497, "rbrb"}, {33071, "rbbb"}, {33648, "rbbr"}};
    for (const auto &c : cases) {
        s.materials[0].base_color_texture.wrap_s = c.mode;
        const Image image = draw(s, o);
        for (int i = 0; i < 4; ++i) {
            // x = -0.63, -0.21, 0.21, 0.63 across the framed plane.
            const int px = int(std::lround((0.5 + (-0.63 + 0.42 * i) * 0.475) * 128));
            const std::uint8_t *p = image.at(px, 64);
            const bool red = c.reads[i] == 'r';
            EXPECT_EQ(p[0] > 200 && p[2] < 50, red) << "wrap " << c.mode << " sample " << i;
            EXPECT_EQ(p[2] > 200 && p[0] < 50, !red) << "wrap " << c.mode << " sample " << i;
        }
    }
}

TEST(Render, MirroredUvsKeepGreenPointingImageUp) {
    // Green up (n = (0, 0.5, 0.87)) means toward decreasing v, which is world +Y here whether or
    // not u is mirrored.
    for (bool mirrored : {false, true}) {
        TestMesh m = dot3::test::plane(2, [&](float x, float, float &u, float &) {
            u = mirrored ? (1 - x) / 2 : (1 + x) / 2;
        });
        Scene s = scene_of(m, matte(0.5f));
        s.textures.push_back(solid_texture(128, std::uint8_t(0.5f * 127.5f + 127.5f),
                                           std::uint8_t(0.866f * 127.5f + 127.5f)));
        s.materials[0].normal_texture.texture = 0;
        RenderOptions o = options();
        o.view = dot3::View::normal;
        const Image image = draw(s, o);
        EXPECT_NEAR(centre(image)[0], 128, 3) << "mirrored " << mirrored;
        EXPECT_NEAR(centre(image)[1], std::lround((0.5f * 0.5f + 0.5f) * 255), 3)
            << "mirrored " << mirrored;
    }
}

TEST(Render, NormalYDownEqualsTheGreenFlippedMap) {
    TestMesh m = dot3::test::sphere(24, 12);
    Scene a = scene_of(m, matte(0.6f)), b = scene_of(m, matte(0.6f));
    dot3::Texture map = solid_texture(0, 0, 0, 16), flipped = map;
    // A smooth map: mip rounding of g and 255 - g differ by one level, which sharp noise would
    // turn into visible differences.
    for (int i = 0; i < 16 * 16; ++i) {
        const int x = i % 16, y = i / 16;
        map.image.rgba[std::size_t(i) * 4] = std::uint8_t(128 + 60 * std::sin(x * kPi / 8));
        map.image.rgba[std::size_t(i) * 4 + 1] =
            std::uint8_t(128 + 60 * std::sin(y * kPi / 8 + 0.5f));
        map.image.rgba[std::size_t(i) * 4 + 2] = 220;
    }
    flipped.image.rgba = map.image.rgba;
    for (int i = 0; i < 16 * 16; ++i) {
        flipped.image.rgba[std::size_t(i) * 4 + 1] =
            std::uint8_t(255 - map.image.rgba[std::size_t(i) * 4 + 1]);
    }
    a.textures.push_back(map);
    a.materials[0].normal_texture.texture = 0;
    a.materials[0].normal_y_down = true;
    b.textures.push_back(flipped);
    b.materials[0].normal_texture.texture = 0;
    const Image ia = draw(a, options()), ib = draw(b, options());
    ASSERT_EQ(ia.rgba.size(), ib.rgba.size());
    int worst = 0;
    for (std::size_t i = 0; i < ia.rgba.size(); ++i) {
        worst = std::max(worst, std::abs(int(ia.rgba[i]) - int(ib.rgba[i])));
    }
    EXPECT_LE(worst, 3); // 255 - g and the shader's -y differ by mip rounding alone
}

TEST(Render, SpecularPeakUnderHeadOnLight) {
    dot3::Material m = matte(0.2f);
    m.specular = {0.5f, 0.5f, 0.5f};
    m.shininess = 32;
    Scene s = scene_of(dot3::test::plane(8), m);
    RenderOptions o = options(65);
    o.camera.pitch = 0; // viewed head-on, from +Z: at the centre V = N
    o.lights = {directional(0, 0, -1)};
    o.lights_given = true;
    const Image image = draw(s, o);
    // Centre: N.L = N.H = 1, so 0.2 + 0.5.
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(centre(image)[c], srgb8(0.7f), 2);
    }
    // Off-centre the highlight falls off: dimmer, but still at least the diffuse part.
    const std::uint8_t *side = image.at(image.width / 2 + 12, image.height / 2);
    EXPECT_LT(side[0], centre(image)[0] - 3);
    EXPECT_GE(side[0], srgb8(0.2f * 0.9f) - 2);
}

TEST(Render, InverseSquarePointLight) {
    for (float d : {1.5f, 3.0f}) {
        Scene s = scene_of(dot3::test::plane(16), matte(0.5f));
        RenderOptions o = options(65);
        Light l;
        l.type = Light::Type::point;
        l.position = {0, 0, d};
        l.attenuation = {0, 0, 1};
        l.intensity = 2;
        o.lights = {l};
        o.lights_given = true;
        const Image image = draw(s, o);
        for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(centre(image)[c], srgb8(0.5f * 2 / (d * d)), 2) << "distance " << d;
        }
    }
}

TEST(Render, DecalIsDecodedFromSrgb) {
    dot3::Material m = matte(1.0f);
    m.base_color_texture.texture = 0;
    Scene s = scene_of(dot3::test::plane(2), m);
    s.textures.push_back(solid_texture(200, 100, 50));
    RenderOptions o = options();
    o.lights = {directional(0, 0, -1)};
    o.lights_given = true;
    const Image image = draw(s, o);
    // Head-on white light on albedo 1: the decal comes back as it went in.
    EXPECT_NEAR(centre(image)[0], 200, 2);
    EXPECT_NEAR(centre(image)[1], 100, 2);
    EXPECT_NEAR(centre(image)[2], 50, 2);
}

TEST(Render, RotatingModelAndLightsTogetherGivesTheSameImage) {
    const TestMesh m = dot3::test::sphere(48, 24);
    Scene s = scene_of(m, matte(0.6f));
    dot3::Texture bumps = solid_texture(0, 0, 0, 32);
    for (int y = 0; y < 32; ++y) {
        for (int x = 0; x < 32; ++x) {
            std::uint8_t *p = bumps.image.rgba.data() + (y * 32 + x) * 4;
            p[0] = std::uint8_t(128 + 90 * std::sin(x * kPi / 4));
            p[1] = std::uint8_t(128 + 90 * std::cos(y * kPi / 4));
            p[2] = 200;
        }
    }
    s.textures.push_back(bumps);
    s.materials[0].normal_texture.texture = 0;
    s.materials[0].specular = {0.3f, 0.3f, 0.3f};
    RenderOptions a = options(96);
    a.lights = {directional(0.4f, -0.3f, -1)};
    a.lights_given = true;
    // Rotate everything 90 degrees about +Y: x' = z, z' = -x (positions, normals, light), and the
    // camera orbits with it (yaw +90).
    TestMesh r = m;
    for (std::size_t v = 0; v < r.vertex_count(); ++v) {
        for (auto *arr : {&r.positions, &r.normals}) {
            const float x = (*arr)[v * 3], z = (*arr)[v * 3 + 2];
            (*arr)[v * 3] = z;
            (*arr)[v * 3 + 2] = -x;
        }
    }
    Scene sr = scene_of(r, s.materials[0]);
    sr.textures = s.textures;
    RenderOptions b = a;
    b.lights = {directional(-1, -0.3f, -0.4f)};
    b.camera.yaw = 90;
    const Image ia = draw(s, a), ib = draw(sr, b);
    double sum = 0;
    for (std::size_t i = 0; i < ia.rgba.size(); ++i) {
        const double d = double(ia.rgba[i]) - double(ib.rgba[i]);
        sum += d * d;
    }
    const double rmse = std::sqrt(sum / double(ia.rgba.size()));
    EXPECT_LT(rmse, 1.5) << "RMSE in 8-bit levels";
}

// The lint view marks the triangles beside a seam_visible seam: the left quad's lower-right
// triangle and the right quad's upper-left one of dot3::test::seam_scene.
TEST(Render, LintViewShowsVisibleSeams) {
    RenderOptions o = options(64);
    o.view = dot3::View::lint;
    o.camera.pitch = 0;
    const auto count = [](const Image &image, const std::uint8_t *colour) {
        std::size_t n = 0;
        for (std::size_t i = 0; i + 3 < image.rgba.size(); i += 4) {
            n += image.rgba[i] == colour[0] && image.rgba[i + 1] == colour[1] &&
                 image.rgba[i + 2] == colour[2];
        }
        return n;
    };
    const Image mismatched =
        draw(dot3::test::seam_scene(dot3::test::kTilted, dot3::test::kTiltedGreenFlipped), o);
    const Image matching =
        draw(dot3::test::seam_scene(dot3::test::kTilted, dot3::test::kTilted), o);
    const std::size_t seam = count(mismatched, dot3::kLintSeam),
                      clean = count(mismatched, dot3::kLintClean);
    // Half the drawn area each (two of the four triangles), to a few pixels along the diagonals.
    EXPECT_GT(seam, 300u);
    EXPECT_NEAR(double(seam), double(clean), 0.1 * double(seam + clean));
    EXPECT_EQ(count(matching, dot3::kLintSeam), 0u);
    // MSAA blends the two colours along the diagonals, so those pixels are neither.
    EXPECT_NEAR(double(count(matching, dot3::kLintClean)), double(seam + clean),
                0.1 * double(seam + clean));
}

TEST(Render, DebugViewsGiveTheirDocumentedColours) {
    const TestMesh seam = dot3::test::plane(4, [](float x, float y, float &u, float &v) {
        u = std::fabs(x) / 2;
        v = (1 - y) / 2;
    });
    Scene s = scene_of(seam, matte(0.5f));
    RenderOptions o = options(64);
    const int left = 20, right = 44, mid = 32;
    o.view = dot3::View::handedness;
    Image h = draw(s, o);
    for (int c = 0; c < 3; ++c) {
        EXPECT_EQ(h.at(left, mid)[c], dot3::kHandednessNegative[c]);
        EXPECT_EQ(h.at(right, mid)[c], dot3::kHandednessPositive[c]);
    }
    o.view = dot3::View::lint;
    Image l = draw(s, o);
    for (int c = 0; c < 3; ++c) {
        EXPECT_EQ(l.at(left, mid)[c], dot3::kLintMirrored[c]);
        EXPECT_EQ(l.at(right, mid)[c], dot3::kLintClean[c]);
    }
    EXPECT_EQ(l.at(0, 0)[3], 0); // alpha stays 0 where nothing was drawn
    Scene flat = scene_of(dot3::test::plane(2), matte(0.5f));
    o.view = dot3::View::tangent;
    Image t = draw(flat, o);
    EXPECT_NEAR(t.at(mid, mid)[0], 255, 1);
    EXPECT_NEAR(t.at(mid, mid)[1], 128, 1);
    EXPECT_NEAR(t.at(mid, mid)[2], 128, 1);
    o.view = dot3::View::bitangent;
    Image b = draw(flat, o);
    EXPECT_NEAR(b.at(mid, mid)[0], 128, 1);
    EXPECT_NEAR(b.at(mid, mid)[1], 255, 1); // toward decreasing v: world +Y
    o.view = dot3::View::normal;
    Image n = draw(flat, o);
    EXPECT_NEAR(n.at(mid, mid)[2], 255, 1);
    o.view = dot3::View::uv;
    o.msaa = 1;
    Image uv = draw(flat, o);
    // Pixel (16, 16) is near uv (0.25, 0.25)... red = fract(u), green = fract(v).
    const std::uint8_t *q = uv.at(16, 48); // lower left quarter: u small, v large
    EXPECT_LT(q[0], 128);
    EXPECT_GT(q[1], 128);
}

// The lint view's classes are computed when that view asks (from the prepared vertices), not
// with every render's bases: each mapping still shows its class, whether the bases are
// MikkTSpace, seed or a TANGENT kept as given (with NORMALs of length 3, which the facts take
// unit), and whether the geometry was prepared for it or shared from an earlier render.
TEST(Render, LintViewClassesAreComputedForThatViewAlone) {
    struct Mapping {
        const char *name;
        void (*uv)(float x, float y, float &u, float &v);
        const std::uint8_t *colour;
    };
    const Mapping mappings[] = {
        {"standard", [](float x, float y, float &u, float &v) { u = (x + 1) / 2, v = (1 - y) / 2; },
         dot3::kLintClean},
        {"mirrored", [](float x, float y, float &u, float &v) { u = (1 - x) / 2, v = (1 - y) / 2; },
         dot3::kLintMirrored},
        {"stretched",
         [](float x, float y, float &u, float &v) { u = 2 * (x + 1), v = (1 - y) / 2; },
         dot3::kLintStretched},
        // S = (2, 0), T = (-2, 2): 135 degrees apart, |S| / |T| = 0.71.
        {"skewed", [](float x, float y, float &u, float &v) { u = (x + y) / 2, v = (1 - y) / 2; },
         dot3::kLintSkewed},
        {"degenerate", [](float, float, float &u, float &v) { u = 0.5f, v = 0.5f; },
         dot3::kLintDegenerate},
    };
    for (const Mapping &m : mappings) {
        Scene s = scene_of(dot3::test::plane(1, m.uv), matte(0.5f));
        Scene kept = s;
        dot3::Primitive &p = kept.primitives[0];
        for (float &n : p.normals) {
            n *= 3;
        }
        for (std::size_t v = 0; v < p.vertex_count(); ++v) {
            p.tangents.insert(p.tangents.end(), {1, 0, 0, 1});
        }
        RenderOptions o = options(64);
        o.msaa = 1;
        for (const auto basis : {dot3::BasisChoice::mikktspace, dot3::BasisChoice::seed,
                                 dot3::BasisChoice::provided}) {
            const Scene &scene = basis == dot3::BasisChoice::provided ? kept : s;
            o.basis = basis;
            o.view = dot3::View::lint;
            const Image lint = draw(scene, o);
            const std::uint8_t *c = lint.at(24, 40);
            for (int k = 0; k < 3; ++k) {
                EXPECT_EQ(c[k], m.colour[k])
                    << m.name << " basis " << int(basis) << " channel " << k;
            }
            // The same geometry, prepared once and shared with a shaded render first.
            auto geometry = dot3::prepare_geometry(scene, basis, false);
            ASSERT_TRUE(geometry);
            o.view = dot3::View::shaded;
            auto shaded = dot3::render(context(), scene, o, nullptr, geometry->get());
            ASSERT_TRUE(shaded);
            EXPECT_EQ(shaded->rgba, draw(scene, o).rgba) << m.name;
            o.view = dot3::View::lint;
            auto shared = dot3::render(context(), scene, o, nullptr, geometry->get());
            ASSERT_TRUE(shared);
            EXPECT_EQ(shared->rgba, lint.rgba) << m.name;
        }
    }
}

// Reference images: regenerated only on purpose, with DOT3_UPDATE_REFERENCES=1.
void compare_reference(const Image &image, const std::string &name, double max_rmse) {
    const std::string path = std::string(DOT3_SOURCE_DIR) + "/tests/reference/" + name + ".png";
    if (std::getenv("DOT3_UPDATE_REFERENCES")) {
        auto png = dot3::encode_png(image);
        std::ofstream(path, std::ios::binary)
            .write(reinterpret_cast<const char *>(png->data()), std::streamsize(png->size()));
        return;
    }
    std::ifstream in(path, std::ios::binary);
    ASSERT_TRUE(in) << "missing reference " << path << " (run with DOT3_UPDATE_REFERENCES=1)";
    std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                    std::istreambuf_iterator<char>());
    auto ref = dot3::decode_image(bytes);
    ASSERT_TRUE(ref) << ref.error().message;
    // Compare as PNGs: the framebuffer holds premultiplied alpha at silhouette edges, the PNG
    // (straight alpha) un-premultiplied values.
    auto own = dot3::decode_image(*dot3::encode_png(image));
    ASSERT_TRUE(own);
    const Image &mine = *own;
    ASSERT_EQ(ref->width, mine.width);
    ASSERT_EQ(ref->height, mine.height);
    double sum = 0;
    for (std::size_t i = 0; i < mine.rgba.size(); ++i) {
        const double d = double(mine.rgba[i]) - double(ref->rgba[i]);
        sum += d * d;
    }
    EXPECT_LE(std::sqrt(sum / double(mine.rgba.size())), max_rmse) << name;
}

Scene bumpy_sphere() {
    Scene s = scene_of(dot3::test::sphere(64, 32), matte(0.7f));
    s.materials[0].specular = {0.4f, 0.4f, 0.4f};
    s.materials[0].shininess = 48;
    dot3::Texture bumps = solid_texture(0, 0, 0, 64);
    for (int y = 0; y < 64; ++y) {
        for (int x = 0; x < 64; ++x) {
            const float cx = float(x % 16) - 7.5f, cy = float(y % 16) - 7.5f, r = 6;
            float n[3] = {0, 0, 1};
            if (cx * cx + cy * cy < r * r) {
                n[0] = cx / r;
                n[1] = -cy / r;
                n[2] = std::sqrt(std::max(0.0f, 1 - n[0] * n[0] - n[1] * n[1]));
            }
            std::uint8_t *p = bumps.image.rgba.data() + (y * 64 + x) * 4;
            for (int c = 0; c < 3; ++c) {
                p[c] = std::uint8_t(std::lround(n[c] * 127.5f + 127.5f));
            }
        }
    }
    s.textures.push_back(bumps);
    s.materials[0].normal_texture.texture = 0;
    for (auto &uv : s.primitives[0].uvs[0]) {
        uv *= 4;
    }
    return s;
}

TEST(Render, ReferenceBumpySphereShaded) {
    RenderOptions o = options(128);
    o.ambient = {0.03f, 0.03f, 0.03f};
    o.background = {0.05f, 0.05f, 0.08f, 1};
    o.camera.yaw = 30;
    o.camera.pitch = 15;
    compare_reference(draw(bumpy_sphere(), o), "bumpy_sphere_shaded", 1.0);
}

TEST(Render, ReferenceBumpySphereNormalView) {
    RenderOptions o = options(128);
    o.view = dot3::View::normal;
    compare_reference(draw(bumpy_sphere(), o), "bumpy_sphere_normal", 1.0);
}

TEST(Render, ViewPresetsLookAlongTheirAxes) {
    // The normal view of a plain sphere (raw n * 0.5 + 0.5, no sRGB): at the image's centre the
    // surface faces the camera, so its normal is the preset's direction towards the eye; a few
    // pixels above the centre it leans towards the image's up. Within 4 codes (the sphere is
    // 64 x 32 facets).
    struct Case {
        const char *preset;
        dot3::Vec3f towards_eye, screen_up;
    };
    const float d = 1 / std::sqrt(3.0f);
    const Case cases[] = {{"front", {0, 0, 1}, {0, 1, 0}},
                          {"back", {0, 0, -1}, {0, 1, 0}},
                          {"left", {-1, 0, 0}, {0, 1, 0}},
                          {"right", {1, 0, 0}, {0, 1, 0}},
                          {"top", {0, 1, 0}, {0, 0, -1}},
                          {"bottom", {0, -1, 0}, {0, 0, 1}},
                          {"iso", {d, d, d}, {-0.4082f, 0.8165f, -0.4082f}}};
    const Scene s = scene_of(dot3::test::sphere(64, 32));
    for (const Case &c : cases) {
        SCOPED_TRACE(c.preset);
        RenderOptions o = options(65);
        o.camera.yaw = 123; // the preset replaces yaw and pitch
        o.camera.pitch = -40;
        ASSERT_TRUE(dot3::apply_overrides(o, {{"view_preset", c.preset}, {"view", "normal"}}));
        const Image image = draw(s, o);
        for (std::size_t k = 0; k < 3; ++k) {
            EXPECT_NEAR(centre(image)[k], std::lround((c.towards_eye[k] * 0.5f + 0.5f) * 255), 4)
                << "channel " << k;
        }
        // 20 pixels up (of a 31-pixel radius): the normal has turned towards screen up (by about
        // 0.47 in perspective; a wrong up would give 0 or less).
        const std::uint8_t *above = image.at(image.width / 2, image.height / 2 - 20);
        float lean = 0;
        for (std::size_t k = 0; k < 3; ++k) {
            lean += (float(above[k]) / 255 * 2 - 1) * c.screen_up[k];
        }
        EXPECT_GT(lean, 0.3f);
    }
}

TEST(Render, SameInputGivesTheSameBytes) {
    RenderOptions o = options(96);
    auto a = dot3::encode_png(draw(bumpy_sphere(), o));
    auto b = dot3::encode_png(draw(bumpy_sphere(), o));
    ASSERT_TRUE(a && b);
    EXPECT_EQ(*a, *b);
}

TEST(Render, NormalMapWithoutUvsIsUvMissing) {
    Scene s = scene_of(dot3::test::plane(1), matte(0.5f));
    s.primitives[0].uvs.clear();
    s.textures.push_back(solid_texture(128, 128, 255));
    s.materials[0].normal_texture.texture = 0;
    auto r = dot3::render(context(), s, options());
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, dot3::ErrorCode::unusable);
    EXPECT_NE(r.error().message.find("uv_missing"), std::string::npos);
}

} // namespace
