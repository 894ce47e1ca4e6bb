// OpenEXR user environments (renderer/src/input/exr_decoder.cpp through decode_environment):
// files written by OpenEXR's own writer (tests/support/exr_writer.cpp) come back as the written
// floats, in every layout and compression; broken, oversized, multi-part and deep files are the
// documented errors, never a crash.

#include "dot3/render.hpp"

#include "exr_writer.hpp"
#include "gltf_builder.hpp"
#include "hdr_writer.hpp"

#include <gtest/gtest.h>

#include <Imath/half.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

namespace {

using dot3::ErrorCode;
using dot3::test::ExrLayout;

/// Positive radiance over a wide range (1/256 to 256), as environments hold.
std::vector<float> random_rgb(int width, int height, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> exponent(-8.0f, 8.0f);
    std::vector<float> rgb(std::size_t(width) * std::size_t(height) * 3);
    for (float &v : rgb) {
        v = std::exp2(exponent(rng));
    }
    return rgb;
}

/// What a HALF channel holds of `v`.
float as_half(float v) {
    return float(half(v));
}

TEST(ExrDecoder, LosslessLayoutsDecodeToExactlyTheWrittenFloats) {
    const int width = 37, height = 21; // not a multiple of the tiles or of any chunk
    const auto rgb = random_rgb(width, height, 7);
    for (const bool half_channels : {true, false}) {
        for (const bool tiled : {false, true}) {
            for (const char *compression : {"none", "rle", "zips", "zip", "piz"}) {
                ExrLayout layout;
                layout.half = half_channels;
                layout.tiled = tiled;
                layout.compression = compression;
                layout.alpha = tiled; // RGBA as well as RGB
                const std::string what = std::string(compression) +
                                         (half_channels ? " half" : " float") +
                                         (tiled ? " tiled" : " scanline");
                auto image =
                    dot3::decode_environment(dot3::test::write_exr(width, height, rgb, layout));
                ASSERT_TRUE(image) << what << ": " << image.error().message;
                ASSERT_EQ(image->width, width) << what;
                ASSERT_EQ(image->height, height) << what;
                ASSERT_EQ(image->rgb.size(), rgb.size()) << what;
                std::size_t wrong = 0;
                for (std::size_t i = 0; i < rgb.size(); ++i) {
                    const float expected = half_channels ? as_half(rgb[i]) : rgb[i];
                    wrong += image->rgb[i] != expected;
                }
                EXPECT_EQ(wrong, 0u) << what;
            }
        }
    }
}

TEST(ExrDecoder, LossyCompressionsDecodeCloseToTheWrittenFloats) {
    // A smooth sky (what lossy compressions are for): within 2% of each value on average and
    // 10% at worst. PXR24 keeps halves exactly and floats to 15 bits of mantissa.
    const int width = 64, height = 32;
    std::vector<float> rgb(std::size_t(width) * height * 3);
    for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
            float *p = &rgb[(std::size_t(y) * width + std::size_t(x)) * 3];
            p[0] = 0.2f + 0.01f * float(x);
            p[1] = 0.4f + 0.02f * float(y);
            p[2] = 1.5f + 0.5f * std::sin(float(x + y) * 0.1f);
        }
    }
    for (const char *compression : {"pxr24", "b44", "b44a", "dwaa", "dwab"}) {
        for (const bool half_channels : {true, false}) {
            ExrLayout layout;
            layout.half = half_channels;
            layout.compression = compression;
            auto image =
                dot3::decode_environment(dot3::test::write_exr(width, height, rgb, layout));
            ASSERT_TRUE(image) << compression << ": " << image.error().message;
            ASSERT_EQ(image->rgb.size(), rgb.size());
            double sum = 0, worst = 0;
            for (std::size_t i = 0; i < rgb.size(); ++i) {
                const double e = std::abs(double(image->rgb[i]) - rgb[i]) / rgb[i];
                sum += e;
                worst = std::max(worst, e);
            }
            EXPECT_LT(sum / double(rgb.size()), 0.02) << compression << half_channels;
            EXPECT_LT(worst, 0.10) << compression << half_channels;
        }
    }
}

TEST(ExrDecoder, TheDataWindowsOriginDoesNotMoveThePixels) {
    const auto rgb = random_rgb(8, 4, 3);
    ExrLayout layout;
    layout.half = false;
    auto image = dot3::decode_environment(dot3::test::write_exr(8, 4, rgb, layout, -5, 1000));
    ASSERT_TRUE(image) << image.error().message;
    EXPECT_EQ(image->rgb, rgb);
}

TEST(ExrDecoder, NegativeAndNanValuesReadAsBlack) {
    std::vector<float> rgb(4 * 2 * 3, 1.0f);
    rgb[0] = -2.0f;
    rgb[1] = std::nanf("");
    rgb[2] = INFINITY;
    ExrLayout layout;
    layout.half = false;
    auto image = dot3::decode_environment(dot3::test::write_exr(4, 2, rgb, layout));
    ASSERT_TRUE(image) << image.error().message;
    EXPECT_EQ(image->rgb[0], 0.0f);
    EXPECT_EQ(image->rgb[1], 0.0f);
    EXPECT_TRUE(std::isfinite(image->rgb[2]));
    EXPECT_GT(image->rgb[2], 1e38f);
    EXPECT_EQ(image->rgb[3], 1.0f);
}

TEST(ExrDecoder, TheSameEnvironmentAsHdrAndExrDecodesAlike) {
    // The .hdr's RGBE values (8-bit mantissas) are exact in a float EXR.
    const float top[3] = {0.8f, 0.5f, 0.25f}, bottom[3] = {0.1f, 0.2f, 3.0f};
    auto hdr = dot3::decode_environment(dot3::test::two_tone_hdr(32, top, bottom));
    ASSERT_TRUE(hdr) << hdr.error().message;
    ExrLayout layout;
    layout.half = false;
    auto exr =
        dot3::decode_environment(dot3::test::write_exr(hdr->width, hdr->height, hdr->rgb, layout));
    ASSERT_TRUE(exr) << exr.error().message;
    EXPECT_EQ(exr->width, hdr->width);
    EXPECT_EQ(exr->height, hdr->height);
    EXPECT_EQ(exr->rgb, hdr->rgb);
}

TEST(ExrDecoder, TruncatedFilesAreMalformed) {
    for (const bool tiled : {false, true}) {
        ExrLayout layout;
        layout.tiled = tiled;
        const auto whole = dot3::test::write_exr(40, 20, random_rgb(40, 20, 1), layout);
        // Every cut after the version field: inside the header, the offset table, the chunks.
        for (std::size_t keep = 8; keep < whole.size(); keep += 7) {
            const std::vector<std::uint8_t> cut(whole.begin(),
                                                whole.begin() + std::ptrdiff_t(keep));
            auto image = dot3::decode_environment(cut);
            ASSERT_FALSE(image) << keep << " of " << whole.size();
            EXPECT_EQ(image.error().code, ErrorCode::malformed)
                << keep << " of " << whole.size() << ": " << image.error().message;
            EXPECT_EQ(image.error().message.rfind("environment (.exr): ", 0), 0u)
                << image.error().message;
        }
    }
    // Four bytes of magic and nothing else.
    auto image = dot3::decode_environment(std::vector<std::uint8_t>{0x76, 0x2f, 0x31, 0x01});
    ASSERT_FALSE(image);
    EXPECT_EQ(image.error().code, ErrorCode::malformed);
}

/// `exr` with its dataWindow attribute's four ints replaced.
std::vector<std::uint8_t> with_data_window(std::vector<std::uint8_t> exr, int x0, int y0, int x1,
                                           int y1) {
    static const char kAttribute[] = "dataWindow\0box2i\0\x10\0\0\0";
    const auto at =
        std::search(exr.begin(), exr.end(), kAttribute, kAttribute + sizeof(kAttribute) - 1);
    EXPECT_NE(at, exr.end());
    const int box[4] = {x0, y0, x1, y1}; // little-endian, as OpenEXR stores it on x86
    std::memcpy(&*(at + std::ptrdiff_t(sizeof(kAttribute) - 1)), box, sizeof(box));
    return exr;
}

TEST(ExrDecoder, OversizedDataWindowsAreTooLargeBeforeAnyPixel) {
    const auto small = dot3::test::write_exr(8, 4, random_rgb(8, 4, 2));
    // A side over the limit, a pixel count over it, and the widest window there is: refused from
    // the header (these would need terabytes).
    for (const auto &box : std::vector<std::vector<int>>{
             {0, 0, 99999, 9}, {0, 0, 8000, 8000}, {-2147483647 - 1, 0, 2147483647, 3}}) {
        auto image =
            dot3::decode_environment(with_data_window(small, box[0], box[1], box[2], box[3]));
        ASSERT_FALSE(image);
        EXPECT_EQ(image.error().code, ErrorCode::too_large) << image.error().message;
    }
    // An inverted window is broken, not large.
    auto image = dot3::decode_environment(with_data_window(small, 10, 0, 0, 3));
    ASSERT_FALSE(image);
    EXPECT_EQ(image.error().code, ErrorCode::malformed) << image.error().message;
    // Within the image limits but over the request's budget: too_large too.
    dot3::LoadLimits limits;
    limits.budget.max_bytes = 1u << 20;
    image =
        dot3::decode_environment(dot3::test::write_exr(256, 128, random_rgb(256, 128, 4)), limits);
    ASSERT_FALSE(image);
    EXPECT_EQ(image.error().code, ErrorCode::too_large) << image.error().message;
    // Many channels raise what the line buffers need: counted in the budget too.
    limits.budget.max_bytes = 4u << 20;
    ExrLayout layout;
    EXPECT_TRUE(dot3::decode_environment(
        dot3::test::write_exr(256, 128, random_rgb(256, 128, 4), layout), limits));
    for (int i = 0; i < 40; ++i) {
        layout.extra.push_back("extra" + std::to_string(i));
    }
    image = dot3::decode_environment(
        dot3::test::write_exr(256, 128, random_rgb(256, 128, 4), layout), limits);
    ASSERT_FALSE(image);
    EXPECT_EQ(image.error().code, ErrorCode::too_large) << image.error().message;
}

TEST(ExrDecoder, AttributesLargerThanTheFileAreMalformed) {
    auto exr = dot3::test::write_exr(8, 4, random_rgb(8, 4, 5));
    static const char kAttribute[] = "channels\0chlist\0";
    const auto at =
        std::search(exr.begin(), exr.end(), kAttribute, kAttribute + sizeof(kAttribute) - 1);
    ASSERT_NE(at, exr.end());
    const std::uint32_t size = 0x7ffffff0;
    std::memcpy(&*(at + std::ptrdiff_t(sizeof(kAttribute) - 1)), &size, sizeof(size));
    auto image = dot3::decode_environment(exr);
    ASSERT_FALSE(image);
    EXPECT_EQ(image.error().code, ErrorCode::malformed) << image.error().message;
}

TEST(ExrDecoder, MultiPartDeepAndChannellessFilesAreUnsupported) {
    const struct {
        std::vector<std::uint8_t> bytes;
        const char *says;
    } cases[] = {{dot3::test::write_two_part_exr(), "multi-part"},
                 {dot3::test::write_deep_exr(), "deep"},
                 {dot3::test::write_luminance_exr(8, 4), "R, G and B"}};
    for (const auto &c : cases) {
        auto image = dot3::decode_environment(c.bytes);
        ASSERT_FALSE(image) << c.says;
        EXPECT_EQ(image.error().code, ErrorCode::unsupported_format) << image.error().message;
        EXPECT_NE(image.error().message.find(c.says), std::string::npos) << image.error().message;
    }
    // Neither format at all.
    const std::string png = "\x89PNG\r\n\x1a\n";
    auto image = dot3::decode_environment(std::vector<std::uint8_t>(png.begin(), png.end()));
    ASSERT_FALSE(image);
    EXPECT_EQ(image.error().code, ErrorCode::unsupported_format);
    EXPECT_NE(image.error().message.find("OpenEXR"), std::string::npos) << image.error().message;
}

TEST(ExrDecoder, AJobsEnvironmentPartMayBeAnExr) {
    const float red[3] = {1, 0, 0}, blue[3] = {0, 0, 1};
    dot3::JobInput job;
    const std::string doc =
        R"({"mesh": {"positions": [0, 0, 0, 1, 0, 0, 0, 1, 0], "indices": [0, 1, 2]},
            "shading": "pbr"})";
    job.body.assign(doc.begin(), doc.end());
    job.environment = dot3::test::two_tone_exr(16, blue, red);
    auto loaded = dot3::load_job(job);
    ASSERT_TRUE(loaded) << loaded.error().message;
    ASSERT_TRUE(loaded->options.environment_image);
    EXPECT_EQ(loaded->options.environment_image->width, 16);
    EXPECT_EQ(loaded->options.environment_image->rgb[2], 1.0f);
    EXPECT_EQ(loaded->options.environment_image->rgb[0], 0.0f);

    // A scene document's data URI may hold one too (its media type is not read).
    const std::string with_uri = doc.substr(0, doc.rfind('}')) + R"(, "environment": )" +
                                 "\"data:image/x-exr;base64," +
                                 dot3::test::base64(dot3::test::two_tone_exr(8, red, blue)) + "\"}";
    auto parsed = dot3::parse_scene_document(with_uri);
    ASSERT_TRUE(parsed) << parsed.error().message;
    ASSERT_TRUE(parsed->options.environment_image);
    EXPECT_EQ(parsed->options.environment_image->width, 8);
    EXPECT_EQ(parsed->options.environment_image->rgb[0], 1.0f);
}

} // namespace
