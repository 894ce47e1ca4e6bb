// Several-cell renders (dot3/sheet.hpp) on the real EGL renderer: contact sheets of views,
// turntables with the light on the camera or the world, animated WebP decoded back by libwebp's
// WebPAnimDecoder and APNG read chunk by chunk, each cell and frame against the single render it
// stands for; and single-time renders of an animation framed over the whole motion.

#include "dot3/encode.hpp"
#include "dot3/render.hpp"
#include "dot3/sheet.hpp"

#include "gltf_builder.hpp"
#include "meshes.hpp"
#include "shared_context.hpp"

#include <gtest/gtest.h>
#include <webp/demux.h>

#include <cmath>
#include <cstring>
#include <string>

namespace {

using dot3::Image;
using dot3::RenderOptions;
using dot3::Scene;
using dot3::ViewPreset;

dot3::RenderContext &context() {
    return dot3::test::shared_context();
}

// A lumpy, tilted torus: every view and yaw of it differs.
Scene lumpy() {
    dot3::test::TestMesh m = dot3::test::torus(32, 16, 1, 0.35f);
    dot3::test::transform(m, 1, 1, 0, 0.6f, 1.5f, 0.7f, 1.0f);
    Scene s;
    dot3::Primitive p;
    p.positions = m.positions;
    p.normals = m.normals;
    p.uvs = {m.uvs};
    p.indices = m.indices;
    p.material = 0;
    s.primitives.push_back(std::move(p));
    dot3::Material material;
    material.base_color = {0.7f, 0.5f, 0.3f, 1};
    s.materials.push_back(material);
    return s;
}

RenderOptions options(int size) {
    RenderOptions o = dot3::default_options();
    // The sheets' arithmetic is checked under the DOT3 equation (the key light on the camera);
    // a pbr turntable also turns the environment (sheet.cpp).
    o.shading = dot3::Shading::dot3;
    o.width = o.height = size;
    return o;
}

Image draw(const Scene &s, const RenderOptions &o) {
    auto r = dot3::render(context(), s, o);
    EXPECT_TRUE(r) << (r ? "" : r.error().message);
    return r ? std::move(r.value()) : Image{};
}

Image sheet_of(const Scene &s, const RenderOptions &o) {
    auto cells = dot3::render_cells(context(), s, o);
    EXPECT_TRUE(cells) << (cells ? "" : cells.error().message);
    auto layout = dot3::sheet_layout(o);
    EXPECT_TRUE(layout);
    return cells && layout ? dot3::compose_sheet(*cells, *layout, o) : Image{};
}

// The largest channel difference between `cell` and the sheet's pixels at (x0, y0).
int cell_difference(const Image &sheet, int x0, int y0, const Image &cell) {
    int worst = 0;
    for (int y = 0; y < cell.height; ++y) {
        for (int x = 0; x < cell.width; ++x) {
            for (int k = 0; k < 4; ++k) {
                worst = std::max(
                    worst, std::abs(int(sheet.at(x0 + x, y0 + y)[k]) - int(cell.at(x, y)[k])));
            }
        }
    }
    return worst;
}

int max_difference(const Image &a, const Image &b) {
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    return a.width == b.width && a.height == b.height ? cell_difference(a, 0, 0, b) : 255;
}

TEST(ContactSheet, EachCellIsTheSingleRenderOfItsView) {
    const Scene s = lumpy();
    RenderOptions o = options(48);
    o.views = {ViewPreset::front, ViewPreset::right, ViewPreset::top, ViewPreset::iso,
               ViewPreset::back};
    const Image sheet = sheet_of(s, o);
    // ceil(sqrt(5)) = 3 columns, 2 rows; 4 pixels between cells; an 11-pixel caption under each.
    ASSERT_EQ(sheet.width, 3 * 48 + 2 * 4);
    ASSERT_EQ(sheet.height, 2 * (48 + dot3::kCaptionHeight) + 4);
    std::vector<Image> singles;
    for (std::size_t i = 0; i < o.views.size(); ++i) {
        RenderOptions single = options(48);
        single.view_preset = o.views[i];
        singles.push_back(draw(s, single));
        const int x0 = int(i % 3) * 52, y0 = int(i / 3) * (48 + dot3::kCaptionHeight + 4);
        EXPECT_EQ(cell_difference(sheet, x0, y0, singles.back()), 0) << "view " << i;
    }
    EXPECT_GT(max_difference(singles[0], singles[1]), 32) << "the views differ";
    // The gap and an unused cell hold the (transparent) background; each caption has ink.
    for (int y = 0; y < sheet.height; ++y) {
        for (int x = 48; x < 52; ++x) {
            ASSERT_EQ(sheet.at(x, y)[3], 0) << x << "," << y;
        }
    }
    EXPECT_EQ(sheet.at(2 * 52 + 24, 59 + 24)[3], 0) << "the sixth cell is empty";
    for (int cell = 0; cell < 5; ++cell) {
        const int x0 = (cell % 3) * 52, y0 = (cell / 3) * 63 + 48;
        int ink = 0;
        for (int y = y0; y < y0 + dot3::kCaptionHeight; ++y) {
            for (int x = x0; x < x0 + 48; ++x) {
                ink += sheet.at(x, y)[3] == 255 && sheet.at(x, y)[0] == 128;
            }
        }
        EXPECT_GT(ink, 10) << "cell " << cell << "'s caption";
    }
    // Without labels or gap: cells abut, as a frame sheet's do.
    o.labels = 0;
    o.gap = 0;
    o.columns = 5;
    const Image strip = sheet_of(s, o);
    ASSERT_EQ(strip.width, 5 * 48);
    ASSERT_EQ(strip.height, 48);
    for (std::size_t i = 0; i < singles.size(); ++i) {
        EXPECT_EQ(cell_difference(strip, int(i) * 48, 0, singles[i]), 0) << "view " << i;
    }
}

TEST(ContactSheet, RawViewsAtSixteenBitsMakeASixteenBitSheet) {
    const Scene s = lumpy();
    RenderOptions o = options(40);
    o.view = dot3::View::normal;
    o.bit_depth = 16;
    o.views = {ViewPreset::front, ViewPreset::iso};
    const Image sheet = sheet_of(s, o);
    ASSERT_EQ(sheet.rgba16.size(), sheet.rgba.size()) << "the sheet kept the 16-bit read-back";
    int finer_than_8_bits = 0;
    for (std::size_t i = 0; i < o.views.size(); ++i) {
        RenderOptions single = options(40);
        single.view = dot3::View::normal;
        single.bit_depth = 16;
        single.view_preset = o.views[i];
        const Image cell = draw(s, single);
        ASSERT_EQ(cell.rgba16.size(), cell.rgba.size());
        const int x0 = int(i) * (40 + 4);
        for (int y = 0; y < 40; ++y) {
            for (int x = 0; x < 40; ++x) {
                for (std::size_t k = 0; k < 4; ++k) {
                    const std::uint16_t want =
                        cell.rgba16[(std::size_t(y) * 40 + std::size_t(x)) * 4 + k];
                    ASSERT_EQ(sheet.rgba16[(std::size_t(y) * std::size_t(sheet.width) +
                                            std::size_t(x0 + x)) *
                                               4 +
                                           k],
                              want)
                        << "view " << i << " at " << x << "," << y;
                    finer_than_8_bits += want % 257 != 0;
                }
            }
        }
    }
    EXPECT_GT(finer_than_8_bits, 1000) << "not an 8-bit image widened";
    // The caption's ink is in both planes.
    int ink = 0;
    for (int y = 40; y < 40 + dot3::kCaptionHeight; ++y) {
        for (int x = 0; x < 40; ++x) {
            const std::size_t p = (std::size_t(y) * std::size_t(sheet.width) + std::size_t(x)) * 4;
            ink += sheet.rgba[p + 3] == 255 && sheet.rgba16[p + 3] == 65535 &&
                   sheet.rgba16[p] == sheet.rgba[p] * 257;
        }
    }
    EXPECT_GT(ink, 10);
}

TEST(ContactSheet, BadViewsAndOversizedSheetsAreRefused) {
    RenderOptions o = options(64);
    auto unknown = dot3::apply_overrides(o, {{"views", "front,sideways"}});
    ASSERT_FALSE(unknown);
    EXPECT_EQ(unknown.error().code, dot3::ErrorCode::invalid_argument);
    EXPECT_NE(unknown.error().message.find("'sideways'"), std::string::npos)
        << unknown.error().message;
    ASSERT_TRUE(dot3::apply_overrides(o, {{"views", "front,iso,top"}}));
    EXPECT_EQ(o.views.size(), 3u);
    // 7 cells of 1024 in one row: 7192 pixels wide.
    o.width = o.height = 1024;
    ASSERT_TRUE(dot3::apply_overrides(
        o, {{"views", "front,back,left,right,top,bottom,iso"}, {"columns", "7"}}));
    const Scene s = lumpy();
    auto wide = dot3::render_answer(context(), s, o, {});
    ASSERT_FALSE(wide);
    EXPECT_EQ(wide.error().code, dot3::ErrorCode::too_large);
    EXPECT_NE(wide.error().message.find("7192x1035"), std::string::npos) << wide.error().message;
    // Within 4096 a side but over the request's memory: too_large before anything is drawn.
    o.columns = 4;
    o.width = o.height = 900;
    o.budget.max_bytes = 64u << 20;
    auto heavy = dot3::render_answer(context(), s, o, {});
    ASSERT_FALSE(heavy);
    EXPECT_EQ(heavy.error().code, dot3::ErrorCode::too_large);
    EXPECT_NE(heavy.error().message.find("3612x1826 pixels"), std::string::npos)
        << heavy.error().message;
    // Contradictions.
    RenderOptions both = options(32);
    both.views = {ViewPreset::front};
    both.turntable = 4;
    auto r = dot3::render_answer(context(), s, both, {});
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, dot3::ErrorCode::invalid_argument);
    RenderOptions exact = options(32);
    exact.views = {ViewPreset::front};
    exact.camera.position = dot3::Vec3f{0, 0, 5};
    r = dot3::render_answer(context(), s, exact, {});
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("orbit camera"), std::string::npos) << r.error().message;
}

TEST(Turntable, FramesAreSingleRendersAtEachYawWithTheLightOnTheCamera) {
    const Scene s = lumpy();
    RenderOptions o = options(40);
    o.camera.yaw = 10;
    o.turntable = 6;
    const Image sheet = sheet_of(s, o);
    // ceil(sqrt(6)) = 3 columns; no gap or labels by default.
    ASSERT_EQ(sheet.width, 120);
    ASSERT_EQ(sheet.height, 80);
    for (int i = 0; i < 6; ++i) {
        RenderOptions single = options(40);
        single.camera.yaw = 10 + 60.0f * float(i);
        EXPECT_EQ(cell_difference(sheet, (i % 3) * 40, (i / 3) * 40, draw(s, single)), 0)
            << "frame " << i;
    }
    // A given light turns with the camera...
    RenderOptions lit = o;
    lit.lights = {dot3::Light{}};
    lit.lights[0].direction = {0.6f, -0.8f, 0};
    lit.lights_given = true;
    const Image turning = sheet_of(s, lit);
    RenderOptions fixed = lit;
    fixed.light_follows = RenderOptions::LightFollows::world;
    const Image world = sheet_of(s, fixed);
    for (int i = 0; i < 6; ++i) {
        RenderOptions single = options(40);
        single.camera.yaw = 10 + 60.0f * float(i);
        single.lights = lit.lights;
        single.lights_given = true;
        // ...or stays put (light_follows=world): the single render with the light as given.
        EXPECT_EQ(cell_difference(world, (i % 3) * 40, (i / 3) * 40, draw(s, single)), 0)
            << "world frame " << i;
        const double a = 60.0 * i * 3.14159265358979323846 / 180;
        single.lights[0].direction = {float(std::cos(a) * 0.6), -0.8f, float(-std::sin(a) * 0.6)};
        EXPECT_LE(cell_difference(turning, (i % 3) * 40, (i / 3) * 40, draw(s, single)), 1)
            << "camera frame " << i;
    }
    EXPECT_EQ(cell_difference(turning, 0, 0,
                              draw(s,
                                   [&] {
                                       RenderOptions first = options(40);
                                       first.camera.yaw = 10;
                                       first.lights = lit.lights;
                                       first.lights_given = true;
                                       return first;
                                   }())),
              0);
    EXPECT_GT(max_difference(turning, world), 32) << "the two choices light it differently";
    // The key light fixed to the world: every frame lit from where the first one was.
    RenderOptions key_world = o;
    key_world.light_follows = RenderOptions::LightFollows::world;
    const Image keyed = sheet_of(s, key_world);
    EXPECT_LE(cell_difference(keyed, 0, 0,
                              draw(s,
                                   [&] {
                                       RenderOptions first = options(40);
                                       first.camera.yaw = 10;
                                       return first;
                                   }())),
              1);
    EXPECT_GT(max_difference(keyed, sheet), 32);
}

TEST(Turntable, ThePbrEnvironmentTurnsWithTheCameraOrStaysWithTheWorld) {
    // A mirror-like sphere (its tessellation maps onto itself every quarter turn): the
    // environment turning with the camera, every frame reflects the same; fixed to the world,
    // each quarter turn reflects another part of it (by 13, 7 and 12 codes at most on llvmpipe:
    // the half turn sees the room's near mirror image; the camera-fixed frames differ by 2 at
    // most).
    const dot3::test::TestMesh m = dot3::test::sphere(32, 16);
    Scene s;
    dot3::Primitive p;
    p.positions = m.positions;
    p.normals = m.normals;
    p.indices = m.indices;
    s.primitives.push_back(std::move(p));
    dot3::Material mirror;
    mirror.metallic = 1;
    mirror.roughness = 0.2f;
    s.materials.push_back(mirror);
    RenderOptions o = options(48);
    o.shading = dot3::Shading::pbr;
    o.turntable = 4;
    o.columns = 4;
    const Image follows = sheet_of(s, o);
    o.light_follows = RenderOptions::LightFollows::world;
    const Image world = sheet_of(s, o);
    for (int i = 1; i < 4; ++i) {
        Image first;
        first.width = first.height = 48;
        for (int y = 0; y < 48; ++y) {
            const std::uint8_t *row = follows.at(0, y);
            first.rgba.insert(first.rgba.end(), row, row + 48 * 4);
        }
        EXPECT_LE(cell_difference(follows, i * 48, 0, first), 2) << "camera frame " << i;
        EXPECT_GT(cell_difference(world, i * 48, 0, first), 4) << "world frame " << i;
    }
}

// WebPAnimDecoder's frames of an animated WebP, straight RGBA, and their timestamps.
struct Decoded {
    std::vector<Image> frames;
    std::vector<int> timestamps;
    int loops = -1;
};

Decoded decode_animation(const std::vector<std::uint8_t> &bytes) {
    Decoded out;
    WebPData data{bytes.data(), bytes.size()};
    WebPAnimDecoderOptions options;
    WebPAnimDecoderOptionsInit(&options);
    options.color_mode = MODE_RGBA;
    options.use_threads = 0;
    WebPAnimDecoder *decoder = WebPAnimDecoderNew(&data, &options);
    if (decoder == nullptr) {
        ADD_FAILURE() << "not an animated WebP";
        return out;
    }
    WebPAnimInfo info;
    WebPAnimDecoderGetInfo(decoder, &info);
    out.loops = int(info.loop_count);
    while (WebPAnimDecoderHasMoreFrames(decoder)) {
        std::uint8_t *rgba = nullptr;
        int timestamp = 0;
        if (!WebPAnimDecoderGetNext(decoder, &rgba, &timestamp)) {
            ADD_FAILURE() << "a frame failed to decode";
            break;
        }
        Image f;
        f.width = int(info.canvas_width);
        f.height = int(info.canvas_height);
        f.rgba.assign(rgba, rgba + std::size_t(f.width) * std::size_t(f.height) * 4);
        out.frames.push_back(std::move(f));
        out.timestamps.push_back(timestamp);
    }
    WebPAnimDecoderDelete(decoder);
    return out;
}

// Straight alpha, as encode_png and WebP store colour.
Image straight(Image image) {
    for (std::size_t p = 0; p < image.rgba.size(); p += 4) {
        const unsigned a = image.rgba[p + 3];
        for (std::size_t c = 0; c < 3; ++c) {
            image.rgba[p + c] = a == 0 ? 0
                                : a == 255
                                    ? image.rgba[p + c]
                                    : std::uint8_t(std::min(255u, image.rgba[p + c] * 255u / a));
        }
    }
    return image;
}

TEST(AnimatedOutput, TurntableAsAnimatedWebPHasEachSingleRenderAsAFrame) {
    const Scene s = lumpy();
    RenderOptions o = options(40);
    o.turntable = 5;
    o.animated = true;
    o.fps = 20;
    dot3::EncodeOptions webp;
    webp.format = dot3::ImageFormat::webp;
    webp.quality = 100; // lossless: the frames come back exact
    auto bytes = dot3::render_answer(context(), s, o, webp);
    ASSERT_TRUE(bytes) << bytes.error().message;
    const Decoded d = decode_animation(*bytes);
    ASSERT_EQ(d.frames.size(), 5u);
    EXPECT_EQ(d.loops, 0) << "loops forever";
    for (int i = 0; i < 5; ++i) {
        RenderOptions single = options(40);
        single.camera.yaw = 72.0f * float(i);
        EXPECT_EQ(d.timestamps[std::size_t(i)], 50 * (i + 1)) << "each frame ends 1/fps later";
        const Image want = straight(draw(s, single));
        ASSERT_EQ(d.frames[std::size_t(i)].width, 40);
        // Fully transparent pixels decode as 0 whatever colour they had.
        Image got = d.frames[std::size_t(i)];
        EXPECT_EQ(max_difference(got, want), 0) << "frame " << i;
    }
    auto again = dot3::render_answer(context(), s, o, webp);
    ASSERT_TRUE(again);
    EXPECT_EQ(*again, *bytes) << "the same request, the same bytes";
    // Lossy at the default quality: still 5 frames, close to the renders.
    webp.quality = 0;
    auto lossy = dot3::render_answer(context(), s, o, webp);
    ASSERT_TRUE(lossy);
    EXPECT_EQ(decode_animation(*lossy).frames.size(), 5u);
    EXPECT_LT(lossy->size(), bytes->size());
    // JPEG cannot animate.
    webp.format = dot3::ImageFormat::jpeg;
    auto jpeg = dot3::render_answer(context(), s, o, webp);
    ASSERT_FALSE(jpeg);
    EXPECT_EQ(jpeg.error().code, dot3::ErrorCode::invalid_argument);
}

std::uint32_t be32(const std::uint8_t *p) {
    return std::uint32_t(p[0]) << 24 | std::uint32_t(p[1]) << 16 | std::uint32_t(p[2]) << 8 | p[3];
}

struct PngChunk {
    std::string type;
    std::vector<std::uint8_t> data;
};

std::vector<PngChunk> chunks(const std::vector<std::uint8_t> &png) {
    std::vector<PngChunk> out;
    for (std::size_t at = 8; at + 12 <= png.size();) {
        const std::size_t n = be32(png.data() + at);
        out.push_back(
            {std::string(png.begin() + std::ptrdiff_t(at + 4),
                         png.begin() + std::ptrdiff_t(at + 8)),
             {png.begin() + std::ptrdiff_t(at + 8), png.begin() + std::ptrdiff_t(at + 8 + n)}});
        at += 12 + n;
    }
    return out;
}

TEST(AnimatedOutput, AnimationFramesAsApngCarryEachFramesPngStream) {
    auto asset = dot3::test::bending_cylinder(16, 8, 90);
    asset.finish();
    auto loaded = dot3::load_gltf(asset.glb());
    ASSERT_TRUE(loaded) << loaded.error().message;
    const Scene &s = *loaded;
    RenderOptions o = options(32);
    o.frames = 4;
    o.animated = true;
    o.fps = 8;
    dot3::EncodeOptions png;
    auto bytes = dot3::render_answer(context(), s, o, png);
    ASSERT_TRUE(bytes) << bytes.error().message;
    const auto parts = chunks(*bytes);
    ASSERT_GE(parts.size(), 4u);
    ASSERT_EQ(parts[0].type, "IHDR");
    ASSERT_EQ(parts[1].type, "acTL");
    EXPECT_EQ(be32(parts[1].data.data()), 4u) << "4 frames";
    EXPECT_EQ(be32(parts[1].data.data() + 4), 0u) << "looping forever";
    EXPECT_EQ(parts.back().type, "IEND");
    // The frames of the frame sheet (drawn as an animation's are, in the default columns), cut
    // apart: each frame's rows are its PNG's IDAT stream.
    RenderOptions sheet = o;
    sheet.animated = false;
    const Image whole = draw(s, sheet);
    std::vector<std::vector<std::uint8_t>> streams(4);
    std::uint32_t sequence = 0;
    int frame = -1;
    for (const PngChunk &c : parts) {
        if (c.type == "fcTL") {
            EXPECT_EQ(be32(c.data.data()), sequence++);
            EXPECT_EQ(be32(c.data.data() + 4), 32u);
            EXPECT_EQ(c.data[20] << 8 | c.data[21], 1) << "delay 1/fps";
            EXPECT_EQ(c.data[22] << 8 | c.data[23], 8);
            ++frame;
        } else if (c.type == "IDAT") {
            ASSERT_EQ(frame, 0);
            streams[0].insert(streams[0].end(), c.data.begin(), c.data.end());
        } else if (c.type == "fdAT") {
            ASSERT_GT(frame, 0);
            EXPECT_EQ(be32(c.data.data()), sequence++);
            streams[std::size_t(frame)].insert(streams[std::size_t(frame)].end(),
                                               c.data.begin() + 4, c.data.end());
        }
    }
    ASSERT_EQ(frame, 3);
    for (int i = 0; i < 4; ++i) {
        Image cell;
        cell.width = cell.height = 32;
        for (int y = 0; y < 32; ++y) {
            const std::uint8_t *row = whole.at((i % 2) * 32, (i / 2) * 32 + y);
            cell.rgba.insert(cell.rgba.end(), row, row + 32 * 4);
        }
        auto single = dot3::encode_png(cell);
        ASSERT_TRUE(single);
        std::vector<std::uint8_t> idat;
        for (const PngChunk &c : chunks(*single)) {
            if (c.type == "IDAT") {
                idat.insert(idat.end(), c.data.begin(), c.data.end());
            }
        }
        EXPECT_EQ(streams[std::size_t(i)], idat) << "frame " << i;
    }
}

TEST(AnimatedFraming, ATimeRenderHasTheFramingOfItsSheetCell) {
    auto asset = dot3::test::bending_cylinder(24, 8, 90);
    asset.finish();
    auto loaded = dot3::load_gltf(asset.glb());
    ASSERT_TRUE(loaded) << loaded.error().message;
    const Scene &s = *loaded;
    // The default orbit camera, fitted (no exact camera).
    RenderOptions o = options(40);
    o.camera.yaw = 30;
    o.frames = 5;
    o.columns = 5;
    const Image sheet = draw(s, o);
    ASSERT_EQ(sheet.width, 200);
    const float times[] = {0, 0.25f, 0.5f, 0.75f, 1};
    for (int i = 0; i < 5; ++i) {
        RenderOptions single = options(40);
        single.camera.yaw = 30;
        single.time = times[i];
        // The same camera; rasterizing into a cell of the sheet's viewport moves edge pixels'
        // coverage by a level or two.
        EXPECT_LE(cell_difference(sheet, i * 40, 0, draw(s, single)), 2) << "frame " << i;
    }
    // The camera holds still between times: the foot of the cylinder, which does not bend, stays
    // where it is (its lowest opaque row is the same at every time).
    const auto lowest = [](const Image &im) {
        int row = -1;
        for (int y = 0; y < im.height; ++y) {
            for (int x = 0; x < im.width; ++x) {
                row = im.at(x, y)[3] > 0 ? y : row;
            }
        }
        return row;
    };
    RenderOptions rest = options(40);
    rest.camera.yaw = 30;
    rest.time = 0;
    const int foot = lowest(draw(s, rest));
    rest.time = 1;
    EXPECT_EQ(lowest(draw(s, rest)), foot);
}

} // namespace
