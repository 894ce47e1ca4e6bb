// Texture filtering on the real EGL context (Mesa llvmpipe on CI): anisotropic filtering keeps an
// oblique face's texture where plain trilinear blurs it, 16x by default under shading pbr and 1x
// (today's pixels) under dot3. Contrast is the standard deviation of the decoded green channel
// over the covered pixels of the face's far half, where it is most oblique. The images are test
// artifacts (texture_filtering/).

#include "dot3/image.hpp"
#include "dot3/render.hpp"

#include "meshes.hpp"
#include "shared_context.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace {

using dot3::Image;
using dot3::RenderOptions;
using dot3::Scene;

// The top of a cube: a 2 x 2 square at y = 0 facing +Y, its texture 512 x 512 texels of black and
// white stripes 8 texels wide across u (lines running away from the camera, 64 over the face),
// drawn unlit so the image is the filtered texture itself. Seen from 30 degrees up, a pixel's
// footprint is several times longer in v than in u: trilinear filtering picks its level from the
// long side and blurs the stripes, which are resolvable across.
Scene striped_top() {
    const dot3::test::TestMesh m = dot3::test::plane(4);
    Scene s;
    dot3::Primitive p;
    for (std::size_t i = 0; i < m.positions.size(); i += 3) {
        // (x, y, 0) facing +Z becomes (x, 0, -y) facing +Y: still counter-clockwise from above.
        p.positions.insert(p.positions.end(), {m.positions[i], 0, -m.positions[i + 1]});
        p.normals.insert(p.normals.end(), {0, 1, 0});
    }
    p.uvs = {m.uvs};
    p.indices = m.indices;
    p.material = 0;
    s.primitives.push_back(std::move(p));
    dot3::Texture t;
    t.image.width = t.image.height = 512;
    for (int y = 0; y < 512; ++y) {
        for (int x = 0; x < 512; ++x) {
            const std::uint8_t c = ((x / 8) % 2) != 0 ? 255 : 0;
            t.image.rgba.insert(t.image.rgba.end(), {c, c, c, 255});
        }
    }
    s.textures.push_back(std::move(t));
    dot3::Material mat;
    mat.base_color_texture.texture = 0;
    mat.unlit = true;
    mat.double_sided = true;
    s.materials.push_back(mat);
    return s;
}

RenderOptions oblique(dot3::Shading shading) {
    RenderOptions o;
    o.width = o.height = 128;
    o.shading = shading;
    o.camera.pitch = 30;
    o.tone_mapping = dot3::ToneMapping::none;
    return o;
}

Image draw(const Scene &s, const RenderOptions &o, const std::string &artifact) {
    auto r = dot3::render(dot3::test::shared_context(), s, o);
    EXPECT_TRUE(r) << (r ? "" : r.error().message);
    if (!r) {
        return Image{};
    }
    const std::filesystem::path dir =
        std::filesystem::path(DOT3_TEST_ARTIFACTS) / "texture_filtering";
    std::filesystem::create_directories(dir);
    auto png = dot3::encode_png(*r);
    std::ofstream(dir / (artifact + ".png"), std::ios::binary)
        .write(reinterpret_cast<const char *>(png->data()), std::streamsize(png->size()));
    return std::move(r.value());
}

float linear_of(int code) {
    const float s = float(code) / 255;
    return s <= 0.04045f ? s / 12.92f : std::pow((s + 0.055f) / 1.055f, 2.4f);
}

// The standard deviation of the decoded green channel over the covered pixels of the upper half
// of the face's rows (the far half: the camera looks down on it from the front).
double far_contrast(const Image &image) {
    int top = image.height, bottom = -1;
    for (int y = 0; y < image.height; ++y) {
        for (int x = 0; x < image.width; ++x) {
            if (image.at(x, y)[3] == 255) {
                top = std::min(top, y);
                bottom = std::max(bottom, y);
            }
        }
    }
    double sum = 0, sum2 = 0;
    int n = 0;
    for (int y = top; y <= (top + bottom) / 2; ++y) {
        for (int x = 0; x < image.width; ++x) {
            if (image.at(x, y)[3] == 255) {
                const double v = linear_of(image.at(x, y)[1]);
                sum += v;
                sum2 += v * v;
                ++n;
            }
        }
    }
    EXPECT_GT(n, 500) << "the face covers too little of the image";
    if (n == 0) {
        return 0;
    }
    const double mean = sum / n;
    return std::sqrt(std::max(0.0, sum2 / n - mean * mean));
}

TEST(TextureFiltering, AnisotropyKeepsAnObliqueFacesContrast) {
    // Stripes of 0 and 1 have a standard deviation of 0.5 where each is resolved; blurred to their
    // mean, none. Measured on llvmpipe (Mesa 22.3): 0.061 at 1x, 0.225 at 2x and more.
    const Scene s = striped_top();
    RenderOptions o = oblique(dot3::Shading::pbr);
    const double by_default = far_contrast(draw(s, o, "pbr-default"));
    o.anisotropy = 16;
    const double sixteen = far_contrast(draw(s, o, "pbr-16x"));
    o.anisotropy = 1;
    const double one = far_contrast(draw(s, o, "pbr-1x"));
    EXPECT_LT(one, 0.12);
    EXPECT_GT(sixteen, 0.18);
    EXPECT_GT(sixteen, 2.5 * one);
    EXPECT_DOUBLE_EQ(by_default, sixteen);
}

TEST(TextureFiltering, Dot3DefaultsToTrilinear) {
    // dot3 shading keeps its pixels: its default is 1x, the same bytes as asking for 1x, and
    // asking for 16x sharpens the far half.
    const Scene s = striped_top();
    RenderOptions o = oblique(dot3::Shading::dot3);
    o.tone_mapping.reset();
    const Image by_default = draw(s, o, "dot3-default");
    o.anisotropy = 1;
    const Image one = draw(s, o, "dot3-1x");
    EXPECT_EQ(by_default.rgba, one.rgba);
    o.anisotropy = 16;
    EXPECT_GT(far_contrast(draw(s, o, "dot3-16x")), 2 * far_contrast(one));
}

TEST(TextureFiltering, PbrSamplesThroughTheSamplersMinFilter) {
    // A glTF sampler whose min filter is LINEAR reads level 0 alone and without anisotropy (as
    // three.js does): the stripes stay near their full 0.5 (aliased, not blurred), where the
    // default trilinear 16x keeps less and 1x almost none. An explicit LINEAR_MIPMAP_LINEAR
    // draws the default's bytes, and shading dot3 ignores the sampler's filters.
    Scene s = striped_top();
    RenderOptions o = oblique(dot3::Shading::pbr);
    const Image by_default = draw(s, o, "pbr-sampler-default");
    s.materials[0].base_color_texture.min_filter = 9987; // LINEAR_MIPMAP_LINEAR
    EXPECT_EQ(draw(s, o, "pbr-sampler-trilinear").rgba, by_default.rgba);
    s.materials[0].base_color_texture.min_filter = 9729; // LINEAR
    const double level_zero = far_contrast(draw(s, o, "pbr-sampler-linear"));
    EXPECT_GT(level_zero, 0.3);
    EXPECT_GT(level_zero, far_contrast(by_default) + 0.05);
    RenderOptions d = oblique(dot3::Shading::dot3);
    d.tone_mapping.reset();
    const Image dot3_linear = draw(s, d, "dot3-sampler-linear");
    s.materials[0].base_color_texture.min_filter = 0;
    EXPECT_EQ(draw(s, d, "dot3-sampler-none").rgba, dot3_linear.rgba);
}

TEST(TextureFiltering, AFootprintWiderThanTheTextureReadsItsMean) {
    // The stripes repeated 4096 times across the face: every pixel covers many copies of the
    // texture, so the right read is its coarsest level, the stripes' mean (linear 0.5, sRGB code
    // 188; the CPU chain averages sRGB textures in linear light). At 16x llvmpipe's elliptical
    // filter would walk a bounding box of tens of texels a pixel at that level (and, past it, of
    // any size: a 16-frame sheet of an animated cylinder took 6.7 s of CPU instead of 0.3 s); the
    // renderer reads the coarsest level itself there, so 16x gives 1x's pixels.
    Scene s = striped_top();
    for (float &uv : s.primitives[0].uvs[0]) {
        uv *= 4096;
    }
    RenderOptions o = oblique(dot3::Shading::pbr);
    const Image sixteen = draw(s, o, "pbr-wide-16x");
    o.anisotropy = 1;
    const Image one = draw(s, o, "pbr-wide-1x");
    int covered = 0;
    for (int y = 0; y < sixteen.height; ++y) {
        for (int x = 0; x < sixteen.width; ++x) {
            if (sixteen.at(x, y)[3] != 255) {
                continue;
            }
            ++covered;
            for (int c = 0; c < 3; ++c) {
                ASSERT_NEAR(int(sixteen.at(x, y)[c]), 188, 2) << "at (" << x << ", " << y << ")";
                ASSERT_NEAR(int(sixteen.at(x, y)[c]), int(one.at(x, y)[c]), 1)
                    << "at (" << x << ", " << y << ")";
            }
        }
    }
    EXPECT_GT(covered, 1000);
}

} // namespace
