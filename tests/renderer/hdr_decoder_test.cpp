// The Radiance .hdr decoder (renderer/src/input/hdr_decoder.cpp) on files the test writes
// (tests/support/hdr_writer.cpp): flat and run-length scanlines decode to the same floats, exact
// RGBE values, and hostile inputs refused with their codes before anything large is allocated.
// Also the two ways a user environment reaches the options besides the CLI: the scene
// document's data URI and JobInput::environment (the multipart part).

#include "dot3/render.hpp"

#include "gltf_builder.hpp"
#include "hdr_writer.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace {

using dot3::ErrorCode;
using dot3::test::base64;
using dot3::test::rgbe_of;
using dot3::test::write_hdr;

// A 40 x 5 image with runs (a constant stretch) and literals (a ramp) in every row.
std::vector<std::uint8_t> varied_rgbe(int width, int height) {
    std::vector<std::uint8_t> px;
    for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
            const float v = x < width / 2 ? 0.5f + float(y) : 0.01f * float(x * (y + 1)) + 0.001f;
            const auto p = rgbe_of(v, v * 0.25f, v * 2.0f);
            px.insert(px.end(), p.begin(), p.end());
        }
    }
    return px;
}

std::vector<std::uint8_t> text_file(const std::string &s) {
    return {s.begin(), s.end()};
}

TEST(HdrDecoder, FlatAndRunLengthScanlinesGiveTheSameFloats) {
    const auto px = varied_rgbe(40, 5);
    const auto flat = write_hdr(40, 5, px, false), rle = write_hdr(40, 5, px, true);
    ASSERT_LT(rle.size(), flat.size()); // the runs did compress
    auto a = dot3::decode_environment(flat), b = dot3::decode_environment(rle);
    ASSERT_TRUE(a) << a.error().message;
    ASSERT_TRUE(b) << b.error().message;
    EXPECT_EQ(a->width, 40);
    EXPECT_EQ(a->height, 5);
    EXPECT_EQ(a->rgb, b->rgb);
    // Row 2's first texel was 2.5, 0.625, 5 (RGBE keeps 8 bits of mantissa: within 1/128).
    EXPECT_NEAR(a->rgb[std::size_t(2 * 40 * 3) + 0], 2.5f, 2.5f / 128);
    EXPECT_NEAR(a->rgb[std::size_t(2 * 40 * 3) + 1], 0.625f, 5.0f / 128);
    EXPECT_NEAR(a->rgb[std::size_t(2 * 40 * 3) + 2], 5.0f, 5.0f / 128);
}

TEST(HdrDecoder, RgbeIsMantissaTimesTwoToTheExponentLess136AndZeroIsBlack) {
    std::vector<std::uint8_t> px = {128, 64, 32, 129, 1, 2, 3, 0};
    auto image = dot3::decode_environment(write_hdr(2, 1, px, false));
    ASSERT_TRUE(image) << image.error().message;
    const std::vector<float> expected = {1.0f, 0.5f, 0.25f, 0, 0, 0};
    EXPECT_EQ(image->rgb, expected);
}

TEST(HdrDecoder, TruncatedFilesAreMalformed) {
    const auto px = varied_rgbe(40, 5);
    for (const bool rle : {false, true}) {
        const auto whole = write_hdr(40, 5, px, rle);
        for (const std::size_t keep : {whole.size() - 1, whole.size() - 37, whole.size() / 2 + 9}) {
            SCOPED_TRACE(std::to_string(keep) + (rle ? " rle" : " flat"));
            const std::vector<std::uint8_t> cut(whole.begin(),
                                                whole.begin() + std::ptrdiff_t(keep));
            auto r = dot3::decode_environment(cut);
            ASSERT_FALSE(r);
            EXPECT_EQ(r.error().code, ErrorCode::malformed) << r.error().message;
        }
    }
    // A header without its empty line, and one without a resolution line.
    auto r = dot3::decode_environment(text_file("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n"));
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::malformed);
    r = dot3::decode_environment(text_file("#?RADIANCE\n\n"));
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::malformed);
}

TEST(HdrDecoder, RunsPastTheirScanlineAndWrongWidthsAreMalformed) {
    const std::string header = "#?RADIANCE\n\n-Y 1 +X 8\n";
    // A run of 9 in an 8-wide scanline.
    auto file = text_file(header);
    file.insert(file.end(), {2, 2, 0, 8, 128 + 9, 7});
    file.resize(file.size() + 64, 1);
    auto r = dot3::decode_environment(file);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::malformed);
    EXPECT_NE(r.error().message.find("past the end of its scanline"), std::string::npos);
    // A scanline that says it is 9 wide.
    file = text_file(header);
    file.insert(file.end(), {2, 2, 0, 9});
    file.resize(file.size() + 64, 1);
    r = dot3::decode_environment(file);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::malformed);
    // A literal run of 0.
    file = text_file(header);
    file.insert(file.end(), {2, 2, 0, 8, 0});
    file.resize(file.size() + 64, 1);
    r = dot3::decode_environment(file);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::malformed);
}

TEST(HdrDecoder, OversizedHeadersAreTooLargeBeforeAnyPixel) {
    // The size alone, no pixels: refused from the header.
    auto r = dot3::decode_environment(text_file("#?RADIANCE\n\n-Y 100000 +X 200000\n"));
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::too_large) << r.error().message;
    dot3::LoadLimits limits;
    limits.image.max_side = 16;
    const auto file = write_hdr(40, 5, varied_rgbe(40, 5), true);
    r = dot3::decode_environment(file, limits);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::too_large);
    limits = {};
    limits.budget.max_bytes = 1000; // 40 x 5 x 12 bytes of floats is 2400
    r = dot3::decode_environment(file, limits);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::too_large);
    limits = {};
    limits.max_decoded_image_bytes = 1000;
    r = dot3::decode_environment(file, limits);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::too_large);
    // Declared far larger than the bytes that follow: malformed, without allocating for it.
    r = dot3::decode_environment(text_file("#?RADIANCE\n\n-Y 4000 +X 4000\n\x02\x02"));
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::malformed);
}

TEST(HdrDecoder, OtherFormatsAndOrientationsAreUnsupported) {
    for (const std::string &file :
         {std::string("\x89PNG\r\n\x1a\n"),
          std::string("#?RADIANCE\nFORMAT=32-bit_rle_xyze\n\n-Y 1 +X 2\n"),
          std::string("#?RADIANCE\n\n+Y 1 +X 2\n12345678")}) {
        auto r = dot3::decode_environment(text_file(file));
        ASSERT_FALSE(r);
        EXPECT_EQ(r.error().code, ErrorCode::unsupported_format) << r.error().message;
    }
}

const std::string kTriangle =
    R"("mesh": {"positions": [0, 0, 0, 1, 0, 0, 0, 1, 0], "indices": [0, 1, 2]})";

TEST(EnvironmentInput, ADocumentDataUriAndTheJobsPartSetTheEnvironmentImage) {
    const float red[3] = {1, 0, 0}, blue[3] = {0, 0, 1};
    const auto hdr = dot3::test::two_tone_hdr(16, red, blue);
    const std::string doc = "{" + kTriangle + R"(, "shading": "pbr", "environment": )" +
                            "\"data:image/vnd.radiance;base64," + base64(hdr) + "\"}";
    auto parsed = dot3::parse_scene_document(doc);
    ASSERT_TRUE(parsed) << parsed.error().message;
    ASSERT_TRUE(parsed->options.environment_image);
    EXPECT_EQ(parsed->options.environment_image->width, 16);
    EXPECT_EQ(parsed->options.environment_image->rgb[0], 1.0f);
    EXPECT_EQ(parsed->options.environment, dot3::EnvironmentChoice::neutral);

    // The job's environment (the multipart part) replaces the document's: blue over red.
    dot3::JobInput job;
    job.body.assign(doc.begin(), doc.end());
    job.environment = dot3::test::two_tone_hdr(8, blue, red);
    auto loaded = dot3::load_job(job);
    ASSERT_TRUE(loaded) << loaded.error().message;
    ASSERT_TRUE(loaded->options.environment_image);
    EXPECT_EQ(loaded->options.environment_image->width, 8);
    EXPECT_EQ(loaded->options.environment_image->rgb[2], 1.0f);

    // A broken image in the document names the key.
    const std::string bad = "{" + kTriangle + R"(, "environment": "data:;base64,)" +
                            base64(text_file("#?RADIANCE\n\n-Y 9 +X 9\n")) + "\"}";
    auto refused = dot3::parse_scene_document(bad);
    ASSERT_FALSE(refused);
    EXPECT_EQ(refused.error().code, ErrorCode::malformed);
    EXPECT_EQ(refused.error().message.rfind("$.environment: ", 0), 0u) << refused.error().message;
    // A name that is neither neutral, none nor a data URI is the table's invalid_scene.
    refused = dot3::parse_scene_document("{" + kTriangle + R"(, "environment": "studio"})");
    ASSERT_FALSE(refused);
    EXPECT_EQ(refused.error().code, ErrorCode::invalid_scene);
}

} // namespace
