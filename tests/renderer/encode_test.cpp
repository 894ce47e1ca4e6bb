// Tests renderer/src/output/encode.cpp, jpeg.cpp, webp.cpp and png.cpp's 16-bit path through
// dot3/encode.hpp. OpenImageIO (the oracle image_test uses) decodes every format back.

#include "dot3/encode.hpp"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <webp/decode.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

// As image_test: OpenImageIO's process-lifetime allocations need the slow unwinder to match
// tests/lsan.supp.
// NOLINTNEXTLINE(bugprone-reserved-identifier,readability-identifier-naming): the sanitizer's hook
extern "C" const char *__asan_default_options() {
    return "fast_unwind_on_malloc=0";
}

namespace {

using Bytes = std::vector<std::uint8_t>;
using dot3::ImageFormat;

// What OpenImageIO decodes: size, channels and the samples as `type` (UINT8 or UINT16).
struct Decoded {
    int width = 0, height = 0, channels = 0;
    std::vector<unsigned> samples;
};

std::optional<Decoded> oiio_decode(const Bytes &bytes, const char *format,
                                   const OIIO::TypeDesc &type = OIIO::TypeDesc::UINT8) {
    OIIO::Filesystem::IOMemReader proxy(const_cast<std::uint8_t *>(bytes.data()), bytes.size());
    auto reader = OIIO::ImageInput::create(format, false, nullptr, &proxy);
    OIIO::ImageSpec opened, config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    if (!reader || !reader->set_ioproxy(&proxy) ||
        !reader->open(std::string("in.") + format, opened, config)) {
        return std::nullopt;
    }
    const OIIO::ImageSpec &spec = reader->spec();
    Decoded d{spec.width, spec.height, spec.nchannels, {}};
    const std::size_t n = std::size_t(spec.width) * spec.height * spec.nchannels;
    if (type == OIIO::TypeDesc::UINT16) {
        std::vector<std::uint16_t> p(n);
        if (!reader->read_image(0, 0, 0, spec.nchannels, type, p.data())) {
            return std::nullopt;
        }
        d.samples.assign(p.begin(), p.end());
    } else {
        Bytes p(n);
        if (!reader->read_image(0, 0, 0, spec.nchannels, type, p.data())) {
            return std::nullopt;
        }
        d.samples.assign(p.begin(), p.end());
    }
    return d;
}

// An opaque gradient with some texture, w x h.
dot3::Image gradient(int w, int h) {
    dot3::Image image{w, h, std::vector<std::uint8_t>(std::size_t(w) * h * 4)};
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            std::uint8_t *t = image.rgba.data() + (std::size_t(y) * w + x) * 4;
            t[0] = std::uint8_t(x * 255 / std::max(1, w - 1));
            t[1] = std::uint8_t(y * 255 / std::max(1, h - 1));
            t[2] = std::uint8_t(((x / 4 + y / 4) % 2) * 64 + 96);
            t[3] = 255;
        }
    }
    return image;
}

Bytes encode(const dot3::Image &image, ImageFormat format, int quality = 0) {
    dot3::EncodeOptions o;
    o.format = format;
    o.quality = quality;
    auto bytes = dot3::encode_image(image, o);
    EXPECT_TRUE(bytes) << (bytes ? "" : bytes.error().message);
    return bytes ? *bytes : Bytes{};
}

// The mean absolute difference between the decoded RGB and the image's.
double mean_error(const Decoded &d, const dot3::Image &image) {
    double sum = 0;
    const std::size_t pixels = std::size_t(image.width) * image.height;
    for (std::size_t p = 0; p < pixels; ++p) {
        for (std::size_t c = 0; c < 3; ++c) {
            sum += std::abs(int(d.samples[p * std::size_t(d.channels) + c]) -
                            int(image.rgba[p * 4 + c]));
        }
    }
    return sum / double(pixels * 3);
}

TEST(Encode, EveryFormatDecodesBackAtItsSize) {
    const dot3::Image image = gradient(37, 23);
    // Mean error bounds, 8-bit levels: JPEG at its default 90 with 4:4:4 chroma and WebP's lossy
    // default 80 (always 4:2:0) on a gradient with hard-edged 4-pixel blocks; PNG exact.
    const struct {
        ImageFormat format;
        const char *name;
        int channels;
        double max_mean_error;
    } cases[] = {{ImageFormat::png, "png", 4, 0.0},
                 {ImageFormat::jpeg, "jpeg", 3, 3.0},
                 {ImageFormat::webp, "webp", 3, 8.0}}; // lossy WebP: 4:2:0 chroma, no alpha
                                                       // chunk for an opaque image
    for (const auto &c : cases) {
        const Bytes bytes = encode(image, c.format);
        ASSERT_EQ(dot3::sniff_format(bytes), c.format) << c.name;
        const auto d = oiio_decode(bytes, c.name);
        ASSERT_TRUE(d) << c.name;
        EXPECT_EQ(d->width, 37) << c.name;
        EXPECT_EQ(d->height, 23) << c.name;
        EXPECT_EQ(d->channels, c.channels) << c.name;
        EXPECT_LE(mean_error(*d, image), c.max_mean_error) << c.name;
    }
}

TEST(Encode, WebpQuality100IsLosslessWithAlpha) {
    dot3::Image image = gradient(16, 9);
    for (std::size_t p = 0; p < 16 * 9; ++p) {
        image.rgba[p * 4 + 3] = std::uint8_t(p * 7 % 256 | 1); // alpha 1..255, all odd
        for (std::size_t c = 0; c < 3; ++c) {
            // Premultiplied colour, as render() gives it: colour <= alpha.
            image.rgba[p * 4 + c] =
                std::uint8_t(image.rgba[p * 4 + c] * image.rgba[p * 4 + 3] / 255);
        }
    }
    // libwebp's own decoder: OpenImageIO 2.4 premultiplies WebP's alpha on reading.
    const Bytes bytes = encode(image, ImageFormat::webp, 100);
    int w = 0, h = 0;
    std::uint8_t *rgba = WebPDecodeRGBA(bytes.data(), bytes.size(), &w, &h);
    ASSERT_NE(rgba, nullptr);
    const Bytes decoded(rgba, rgba + std::size_t(w) * h * 4);
    WebPFree(rgba);
    ASSERT_EQ(w, 16);
    ASSERT_EQ(h, 9);
    for (std::size_t p = 0; p < 16 * 9; ++p) {
        const unsigned a = image.rgba[p * 4 + 3];
        EXPECT_EQ(decoded[p * 4 + 3], a) << p;
        for (std::size_t c = 0; c < 3; ++c) {
            // Straight, as encode_png writes it: min(255, c * 255 / alpha).
            const unsigned straight = std::min(255u, image.rgba[p * 4 + c] * 255u / a);
            EXPECT_EQ(decoded[p * 4 + c], straight) << p << " " << c;
        }
    }
}

TEST(Encode, QualityChangesSize) {
    const dot3::Image image = gradient(128, 96);
    for (const ImageFormat f : {ImageFormat::jpeg, ImageFormat::webp}) {
        const std::size_t low = encode(image, f, 20).size(), mid = encode(image, f, 60).size(),
                          high = encode(image, f, 95).size();
        EXPECT_LT(low, mid) << int(f);
        EXPECT_LT(mid, high) << int(f);
    }
}

TEST(Encode, SameBytesForTheSameImage) {
    const dot3::Image image = gradient(64, 40);
    for (const ImageFormat f : {ImageFormat::png, ImageFormat::jpeg, ImageFormat::webp}) {
        for (const int q : {0, 100}) {
            EXPECT_EQ(encode(image, f, q), encode(image, f, q)) << int(f) << " " << q;
        }
    }
}

// JPEG has no alpha: colour + (1 - alpha) * matte, the matte white for a transparent background.
TEST(Encode, JpegCompositesOverTheBackground) {
    // 32 x 16: left half transparent (0, 0, 0, 0), right half premultiplied half-alpha red
    // (128, 0, 0, 128). 8 x 8 blocks of one colour each, so JPEG's error stays small.
    dot3::Image image{32, 16, std::vector<std::uint8_t>(32 * 16 * 4, 0)};
    for (int y = 0; y < 16; ++y) {
        for (int x = 16; x < 32; ++x) {
            std::uint8_t *t = image.rgba.data() + (std::size_t(y) * 32 + x) * 4;
            t[0] = 128;
            t[3] = 128;
        }
    }
    const auto at = [](const Decoded &d, int x, int y, int c) {
        return int(d.samples[(std::size_t(y) * 32 + x) * 3 + std::size_t(c)]);
    };
    constexpr int kTolerance = 3; // levels, JPEG quality 90, 4:4:4, flat 8 x 8 blocks
    dot3::EncodeOptions o;
    o.format = ImageFormat::jpeg;
    {
        const auto d = oiio_decode(*dot3::encode_image(image, o), "jpeg");
        ASSERT_TRUE(d);
        for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(at(*d, 4, 4, c), 255, kTolerance) << c; // white where transparent
        }
        // 128 + 127 * 255 / 255 = 255 red; 0 + 127 = 127 green and blue.
        EXPECT_NEAR(at(*d, 27, 11, 0), 255, kTolerance);
        EXPECT_NEAR(at(*d, 27, 11, 1), 127, kTolerance);
        EXPECT_NEAR(at(*d, 27, 11, 2), 127, kTolerance);
    }
    // A background with alpha: its own colour (linear 0.2 is sRGB 124), the alpha ignored.
    o.background = {0.2f, 0.2f, 0.2f, 0.5f};
    const auto d = oiio_decode(*dot3::encode_image(image, o), "jpeg");
    ASSERT_TRUE(d);
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(at(*d, 4, 4, c), 124, kTolerance) << c;
    }
    EXPECT_NEAR(at(*d, 27, 11, 0), 128 + 62, kTolerance); // 127 * 124 / 255 = 61.8
    EXPECT_NEAR(at(*d, 27, 11, 1), 62, kTolerance);
}

TEST(Encode, Png16HoldsEachLevelTimes257) {
    const dot3::Image image = gradient(20, 10);
    dot3::EncodeOptions o;
    o.bit_depth = 16;
    const auto bytes = dot3::encode_image(image, o);
    ASSERT_TRUE(bytes);
    EXPECT_EQ((*bytes)[24], 16); // IHDR bit depth
    const auto d = oiio_decode(*bytes, "png", OIIO::TypeDesc::UINT16);
    ASSERT_TRUE(d);
    ASSERT_EQ(d->channels, 4);
    for (std::size_t i = 0; i < image.rgba.size(); ++i) {
        ASSERT_EQ(d->samples[i], image.rgba[i] * 257u) << i;
    }
}

// A 16-bit read-back (Image::rgba16) is written as it is, straight: opaque and transparent
// texels unchanged, a half-transparent one's colour c * 65535 / alpha; the 8-bit copy is unused.
TEST(Encode, Png16WritesASixteenBitReadBackAsIs) {
    dot3::Image image{3, 1, Bytes{7, 7, 7, 255, 7, 7, 7, 255, 7, 7, 7, 255}};
    image.rgba16 = {1234, 40000, 65535, 65535, 0, 0, 0, 0, 16000, 8000, 1, 32768};
    dot3::EncodeOptions o;
    o.bit_depth = 16;
    const auto bytes = dot3::encode_image(image, o);
    ASSERT_TRUE(bytes);
    const auto d = oiio_decode(*bytes, "png", OIIO::TypeDesc::UINT16);
    ASSERT_TRUE(d);
    const std::vector<unsigned> straight = {1234, 40000, 65535, 65535, 0, 0,
                                            0,    0,     31999, 15999, 1, 32768};
    EXPECT_EQ(d->samples, straight);
    // At 8 bits the 8-bit copy is what is written.
    o.bit_depth = 8;
    const auto eight = oiio_decode(*dot3::encode_image(image, o), "png");
    ASSERT_TRUE(eight);
    EXPECT_EQ(eight->samples[0], 7u);
    // A 16-bit buffer of another size is refused.
    image.rgba16.pop_back();
    o.bit_depth = 16;
    const auto r = dot3::encode_image(image, o);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, dot3::ErrorCode::invalid_argument);
}

TEST(Encode, RefusesWhatAFormatCannotHold) {
    const dot3::Image image = gradient(4, 4);
    dot3::EncodeOptions o;
    o.format = ImageFormat::jpeg;
    o.bit_depth = 16;
    auto r = dot3::encode_image(image, o);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, dot3::ErrorCode::invalid_argument);
    o.bit_depth = 8;
    o.quality = 101;
    r = dot3::encode_image(image, o);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, dot3::ErrorCode::invalid_argument);
    dot3::Image broken = image;
    broken.rgba.pop_back();
    r = dot3::encode_image(broken, {});
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, dot3::ErrorCode::invalid_argument);
}

TEST(Encode, FormatOfPath) {
    EXPECT_EQ(dot3::format_of_path("out/thumb.PNG"), ImageFormat::png);
    EXPECT_EQ(dot3::format_of_path("a.b/thumb.jpg"), ImageFormat::jpeg);
    EXPECT_EQ(dot3::format_of_path("thumb.jpeg"), ImageFormat::jpeg);
    EXPECT_EQ(dot3::format_of_path("thumb.WebP"), ImageFormat::webp);
    EXPECT_EQ(dot3::format_of_path("a.webp/thumb"), std::nullopt);
    EXPECT_EQ(dot3::format_of_path("thumb.gif"), std::nullopt);
}

TEST(Encode, NegotiatesAccept) {
    const auto pick = [](const char *accept) { return dot3::negotiate_format(accept); };
    EXPECT_EQ(pick("image/webp").format, ImageFormat::webp);
    EXPECT_EQ(pick("image/jpeg").format, ImageFormat::jpeg);
    EXPECT_EQ(pick("IMAGE/PNG").format, ImageFormat::png);
    EXPECT_EQ(pick("image/jpeg;q=0.9, image/webp;q=0.8").format, ImageFormat::jpeg);
    EXPECT_EQ(pick("image/webp;q=0.5, image/jpeg ; q=0.6").format, ImageFormat::jpeg);
    // Ties: the exact type over a wildcard; among exact types png, webp, jpeg.
    EXPECT_EQ(pick("image/avif,image/webp,image/apng,image/*,*/*;q=0.8").format, ImageFormat::webp);
    EXPECT_EQ(pick("image/jpeg, image/png").format, ImageFormat::png);
    // Only wildcards: the request's own format (nothing chosen), unless PNG is excluded.
    EXPECT_EQ(pick("*/*").format, std::nullopt);
    EXPECT_TRUE(pick("*/*").acceptable);
    EXPECT_EQ(pick("image/*").format, std::nullopt);
    EXPECT_EQ(pick("image/png;q=0, image/*").format, ImageFormat::webp);
    EXPECT_EQ(pick("").format, std::nullopt);
    EXPECT_TRUE(pick("").acceptable);
    EXPECT_TRUE(pick("garbage").acceptable); // nothing parsed: not given
    // Nothing satisfiable.
    EXPECT_FALSE(pick("image/avif").acceptable);
    EXPECT_FALSE(pick("application/json").acceptable);
    EXPECT_FALSE(pick("image/*;q=0").acceptable);
    EXPECT_FALSE(pick("*/*;q=0").acceptable);
}

} // namespace
