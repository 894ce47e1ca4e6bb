// Tests renderer/src/input/png_decoder.cpp, jpeg_decoder.cpp and output/png.cpp through
// dot3/image.hpp. OpenImageIO 2.4, which dot3 decoded and encoded with before, is the oracle: the
// decoders must give its pixels (read as dot3 read them: unassociated alpha, 8-bit channels) and
// encode_png its bytes (written as dot3 wrote them: zlib level 1, the SUB filter). The test
// images are written here with libpng and libjpeg-turbo, one for each layout a file can have.

#include "dot3/image.hpp"

#include "output/png.hpp"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <png.h>

#include <cstdio> // jpeglib.h needs FILE and size_t first
#include <jpeglib.h>

#include <csetjmp>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

// OpenImageIO, the oracle here, keeps allocations for the process lifetime (tests/lsan.supp
// suppresses libOpenImageIO). It makes them through libstdc++, built without frame pointers, so
// the sanitizer's fast unwinder stops before the OpenImageIO frame and the suppression cannot
// match: unwind allocations slowly in this test (ASAN_OPTIONS from the environment still apply).
// NOLINTNEXTLINE(bugprone-reserved-identifier,readability-identifier-naming): the sanitizer's hook
extern "C" const char *__asan_default_options() {
    return "fast_unwind_on_malloc=0";
}

namespace {

using Bytes = std::vector<std::uint8_t>;

// Deterministic noise, so the images exercise the filters, the IDCT and the upsampling.
struct Noise {
    std::uint32_t state = 12345;
    std::uint8_t next() {
        state = state * 1664525u + 1013904223u;
        return std::uint8_t(state >> 24);
    }
};

// A test image's sample at (x, y, channel): a gradient plus noise, within 0..max.
unsigned sample(Noise &noise, int x, int y, int c, unsigned max) {
    const unsigned smooth = unsigned(x * 7 + y * 3 + c * 50) % 256;
    const unsigned v = (smooth * 3 + noise.next()) / 4;
    return max == 255 ? v : (v << 8 | noise.next()) * max / 65535;
}

// --- Writing PNGs with libpng -------------------------------------------------------------------

struct PngFile {
    const char *name;
    int width, height, bit_depth, color_type;
    bool interlaced = false;
    bool transparency = false; // tRNS: partial alpha for palette, a colour key otherwise
};

void png_error_jump(png_structp png, png_const_charp) {
    png_longjmp(png, 1);
}
void png_append(png_structp png, png_bytep data, std::size_t n) {
    auto *out = static_cast<Bytes *>(png_get_io_ptr(png));
    out->insert(out->end(), data, data + n);
}

bool png_write_all(png_structp png, png_infop info, const PngFile &f, png_bytepp rows,
                   const png_color *palette, const png_byte *alphas) {
    if (setjmp(png_jmpbuf(png))) {
        return false;
    }
    png_set_IHDR(png, info, f.width, f.height, f.bit_depth, f.color_type,
                 f.interlaced ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    const int entries = 1 << std::min(f.bit_depth, 8);
    if (f.color_type == PNG_COLOR_TYPE_PALETTE) {
        png_set_PLTE(png, info, palette, entries);
    }
    if (f.transparency) {
        png_color_16 key{};
        key.gray = std::uint16_t(f.bit_depth == 16 ? 0x1234 : 1);
        key.red = key.green = key.blue = key.gray;
        png_set_tRNS(png, info, alphas, f.color_type == PNG_COLOR_TYPE_PALETTE ? entries : 0, &key);
    }
    png_write_info(png, info);
    png_write_image(png, rows);
    png_write_end(png, info);
    return true;
}

Bytes write_png(const PngFile &f) {
    const int channels = f.color_type == PNG_COLOR_TYPE_GRAY         ? 1
                         : f.color_type == PNG_COLOR_TYPE_GRAY_ALPHA ? 2
                         : f.color_type == PNG_COLOR_TYPE_RGB        ? 3
                         : f.color_type == PNG_COLOR_TYPE_RGB_ALPHA  ? 4
                                                                     : 1;
    const std::size_t row_bytes = (std::size_t(f.width) * channels * f.bit_depth + 7) / 8;
    Bytes pixels(row_bytes * f.height);
    Noise noise;
    const unsigned max = (1u << f.bit_depth) - 1;
    for (int y = 0; y < f.height; ++y) {
        std::uint8_t *row = pixels.data() + y * row_bytes;
        for (int x = 0; x < f.width; ++x) {
            for (int c = 0; c < channels; ++c) {
                const std::size_t i = std::size_t(x) * channels + c;
                unsigned v = sample(noise, x, y, c, f.bit_depth >= 8 ? max : 255);
                if (f.bit_depth == 16) {
                    row[2 * i] = std::uint8_t(v >> 8);
                    row[2 * i + 1] = std::uint8_t(v);
                } else if (f.bit_depth == 8) {
                    row[i] = std::uint8_t(v);
                } else {
                    v = v * max / 255;
                    const std::size_t bit = i * f.bit_depth;
                    row[bit / 8] |= std::uint8_t(v << (8 - f.bit_depth - bit % 8));
                }
            }
        }
    }
    std::vector<png_bytep> rows(f.height);
    for (int y = 0; y < f.height; ++y) {
        rows[y] = pixels.data() + y * row_bytes;
    }
    std::vector<png_color> palette(256);
    std::vector<png_byte> alphas(256);
    for (int i = 0; i < 256; ++i) {
        palette[i] = {std::uint8_t(i), std::uint8_t(255 - i), std::uint8_t(i * 7)};
        alphas[i] = std::uint8_t(i * 13);
    }
    Bytes out;
    png_structp png =
        png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, png_error_jump, nullptr);
    png_infop info = png_create_info_struct(png);
    png_set_write_fn(png, &out, png_append, nullptr);
    const bool ok = png_write_all(png, info, f, rows.data(), palette.data(), alphas.data());
    png_destroy_write_struct(&png, &info);
    EXPECT_TRUE(ok) << f.name;
    return out;
}

// --- Writing JPEGs with libjpeg-turbo -----------------------------------------------------------

struct JpegFile {
    const char *name;
    int width, height;
    J_COLOR_SPACE in;     // what the rows hold: JCS_GRAYSCALE, JCS_RGB or JCS_CMYK
    J_COLOR_SPACE stored; // what the file holds: also JCS_YCbCr or JCS_YCCK
    bool progressive = false;
    int h_samp = 2, v_samp = 2; // the first component's sampling: 2 x 2 is 4:2:0
    int restart_rows = 0;
};

struct JpegErrorJump {
    jpeg_error_mgr manager;
    std::jmp_buf jump;
};
void jpeg_error_jump(j_common_ptr c) {
    std::longjmp(reinterpret_cast<JpegErrorJump *>(c->err)->jump, 1);
}

bool jpeg_write_all(jpeg_compress_struct &c, JpegErrorJump &errors, const JpegFile &f,
                    JSAMPARRAY rows, unsigned char **buffer, unsigned long *size) {
    if (setjmp(errors.jump)) {
        return false;
    }
    jpeg_create_compress(&c);
    jpeg_mem_dest(&c, buffer, size);
    c.image_width = JDIMENSION(f.width);
    c.image_height = JDIMENSION(f.height);
    c.input_components = f.in == JCS_GRAYSCALE ? 1 : f.in == JCS_CMYK ? 4 : 3;
    c.in_color_space = f.in;
    jpeg_set_defaults(&c);
    jpeg_set_colorspace(&c, f.stored);
    jpeg_set_quality(&c, 85, TRUE);
    c.comp_info[0].h_samp_factor = f.h_samp;
    c.comp_info[0].v_samp_factor = f.v_samp;
    c.restart_in_rows = f.restart_rows;
    if (f.progressive) {
        jpeg_simple_progression(&c);
    }
    jpeg_start_compress(&c, TRUE);
    jpeg_write_scanlines(&c, rows, JDIMENSION(f.height));
    jpeg_finish_compress(&c);
    return true;
}

Bytes write_jpeg(const JpegFile &f) {
    const int channels = f.in == JCS_GRAYSCALE ? 1 : f.in == JCS_CMYK ? 4 : 3;
    Bytes pixels(std::size_t(f.width) * f.height * channels);
    Noise noise;
    for (int y = 0; y < f.height; ++y) {
        for (int x = 0; x < f.width; ++x) {
            for (int c = 0; c < channels; ++c) {
                pixels[(std::size_t(y) * f.width + x) * channels + c] =
                    std::uint8_t(sample(noise, x, y, c, 255));
            }
        }
    }
    std::vector<JSAMPROW> rows(f.height);
    for (int y = 0; y < f.height; ++y) {
        rows[y] = pixels.data() + std::size_t(y) * f.width * channels;
    }
    jpeg_compress_struct c{};
    JpegErrorJump errors{};
    c.err = jpeg_std_error(&errors.manager);
    errors.manager.error_exit = jpeg_error_jump;
    unsigned char *buffer = nullptr;
    unsigned long size = 0;
    const bool ok = jpeg_write_all(c, errors, f, rows.data(), &buffer, &size);
    jpeg_destroy_compress(&c);
    Bytes out(buffer, buffer + (ok ? size : 0));
    std::free(buffer);
    EXPECT_TRUE(ok) << f.name;
    return out;
}

// --- The oracle ---------------------------------------------------------------------------------

// OpenImageIO's decode, as dot3's decode_image called it before libpng and libjpeg-turbo.
std::optional<dot3::Image> oiio_decode(const Bytes &bytes, const char *format) {
    OIIO::Filesystem::IOMemReader proxy(bytes.data(), bytes.size());
    auto reader = OIIO::ImageInput::create(format, false, nullptr, &proxy);
    OIIO::ImageSpec opened, config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    if (!reader || !reader->set_ioproxy(&proxy) ||
        !reader->open(std::string("in.") + format, opened, config)) {
        return std::nullopt;
    }
    const OIIO::ImageSpec &spec = reader->spec();
    const int channels = spec.nchannels;
    Bytes pixels(std::size_t(spec.width) * spec.height * channels);
    if (channels < 1 || channels > 4 ||
        !reader->read_scanlines(0, 0, spec.y, spec.y + spec.height, 0, 0, channels,
                                OIIO::TypeDesc::UINT8, pixels.data())) {
        return std::nullopt;
    }
    dot3::Image image;
    image.width = spec.width;
    image.height = spec.height;
    image.rgba.resize(std::size_t(spec.width) * spec.height * 4);
    for (std::size_t i = 0; i < std::size_t(spec.width) * spec.height; ++i) {
        const std::uint8_t *s = pixels.data() + i * channels;
        std::uint8_t *d = image.rgba.data() + i * 4;
        d[0] = s[0];
        d[1] = channels >= 3 ? s[1] : s[0];
        d[2] = channels >= 3 ? s[2] : s[0];
        d[3] = channels == 2 ? s[1] : channels == 4 ? s[3] : 255;
    }
    return image;
}

// OpenImageIO's encode, as dot3's encode_png called it before libpng.
Bytes oiio_encode(const dot3::Image &image, int level, int filter) {
    std::vector<unsigned char> out;
    OIIO::Filesystem::IOVecOutput proxy(out);
    auto writer = OIIO::ImageOutput::create("png", &proxy);
    OIIO::ImageSpec spec(image.width, image.height, 4, OIIO::TypeDesc::UINT8);
    if (level >= 0) {
        spec.attribute("png:compressionLevel", level);
    }
    if (filter != 0) {
        spec.attribute("png:filter", filter);
    }
    EXPECT_TRUE(writer->open("out.png", spec) &&
                writer->write_image(OIIO::TypeDesc::UINT8, image.rgba.data()) && writer->close());
    return {out.begin(), out.end()};
}

void expect_same_decode(const Bytes &bytes, const char *format, const char *name) {
    SCOPED_TRACE(name);
    const auto ours = dot3::decode_image(bytes);
    const auto oracle = oiio_decode(bytes, format);
    ASSERT_EQ(bool(ours), oracle.has_value()) << (ours ? "" : ours.error().message);
    if (!ours) {
        EXPECT_EQ(ours.error().code, dot3::ErrorCode::malformed) << ours.error().message;
        return;
    }
    EXPECT_EQ(ours->width, oracle->width);
    EXPECT_EQ(ours->height, oracle->height);
    EXPECT_TRUE(ours->rgba == oracle->rgba) << "the decoded pixels differ from OpenImageIO's";
}

dot3::Image noisy_rgba(int w, int h, bool partial_alpha) {
    dot3::Image image;
    image.width = w;
    image.height = h;
    image.rgba.resize(std::size_t(w) * h * 4);
    Noise noise;
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            std::uint8_t *t = image.rgba.data() + (std::size_t(y) * w + x) * 4;
            for (int c = 0; c < 4; ++c) {
                t[c] = std::uint8_t(sample(noise, x, y, c, 255));
            }
            t[3] = partial_alpha ? t[3] : 255;
        }
    }
    return image;
}

const PngFile kPngFiles[] = {
    {"grey 8", 67, 45, 8, PNG_COLOR_TYPE_GRAY},
    {"grey 1", 67, 45, 1, PNG_COLOR_TYPE_GRAY},
    {"grey 4 with a colour key", 67, 45, 4, PNG_COLOR_TYPE_GRAY, false, true},
    {"grey 16", 256, 256, 16, PNG_COLOR_TYPE_GRAY},
    {"grey + alpha 8", 67, 45, 8, PNG_COLOR_TYPE_GRAY_ALPHA},
    {"grey + alpha 16", 67, 45, 16, PNG_COLOR_TYPE_GRAY_ALPHA},
    {"RGB 8", 67, 45, 8, PNG_COLOR_TYPE_RGB},
    {"RGB 8 with a colour key", 67, 45, 8, PNG_COLOR_TYPE_RGB, false, true},
    {"RGB 16", 67, 45, 16, PNG_COLOR_TYPE_RGB},
    {"RGBA 8", 67, 300, 8, PNG_COLOR_TYPE_RGB_ALPHA},
    {"RGBA 16", 67, 45, 16, PNG_COLOR_TYPE_RGB_ALPHA},
    {"palette 8 with alpha", 67, 45, 8, PNG_COLOR_TYPE_PALETTE, false, true},
    {"palette 2", 67, 45, 2, PNG_COLOR_TYPE_PALETTE},
    {"interlaced RGB 8", 67, 300, 8, PNG_COLOR_TYPE_RGB, true},
    {"interlaced grey + alpha 16", 31, 29, 16, PNG_COLOR_TYPE_GRAY_ALPHA, true},
    {"interlaced palette 4", 31, 29, 4, PNG_COLOR_TYPE_PALETTE, true, true},
};

const JpegFile kJpegFiles[] = {
    {"baseline 4:2:0", 67, 45, JCS_RGB, JCS_YCbCr},
    {"baseline 4:4:4", 67, 45, JCS_RGB, JCS_YCbCr, false, 1, 1},
    {"baseline 4:2:2 with restarts", 67, 300, JCS_RGB, JCS_YCbCr, false, 2, 1, 1},
    {"baseline grey", 67, 45, JCS_GRAYSCALE, JCS_GRAYSCALE},
    {"baseline RGB without YCbCr", 67, 45, JCS_RGB, JCS_RGB, false, 1, 1},
    {"progressive 4:2:0", 67, 300, JCS_RGB, JCS_YCbCr, true},
    {"progressive grey", 67, 45, JCS_GRAYSCALE, JCS_GRAYSCALE, true},
    {"CMYK", 33, 21, JCS_CMYK, JCS_CMYK, false, 1, 1},
    {"YCCK", 33, 21, JCS_CMYK, JCS_YCCK},
};

TEST(Image, PngDecodesToOpenImageIosPixels) {
    for (const PngFile &f : kPngFiles) {
        expect_same_decode(write_png(f), "png", f.name);
    }
}

TEST(Image, JpegDecodesToOpenImageIosPixels) {
    for (const JpegFile &f : kJpegFiles) {
        expect_same_decode(write_jpeg(f), "jpeg", f.name);
    }
}

TEST(Image, TruncatedFilesFailOrDecodeAsOpenImageIoDid) {
    for (const PngFile &f : kPngFiles) {
        Bytes png = write_png(f);
        png.resize(png.size() * 2 / 3);
        expect_same_decode(png, "png", f.name);
    }
    for (const JpegFile &f : kJpegFiles) {
        Bytes jpeg = write_jpeg(f);
        jpeg.resize(jpeg.size() * 2 / 3); // libjpeg pads the missing data: a warning, not an error
        expect_same_decode(jpeg, "jpeg", f.name);
    }
}

TEST(Image, RealJpegDecodesToOpenImageIosPixels) {
    const std::string path = "/usr/share/assimp/models/LWO/LWO2/MappingModes/earthSpherical.jpg";
    FILE *file = std::fopen(path.c_str(), "rb");
    ASSERT_NE(file, nullptr) << path << " is missing: scripts/test installs assimp-testmodels";
    Bytes bytes;
    for (int c; (c = std::fgetc(file)) != EOF;) {
        bytes.push_back(std::uint8_t(c));
    }
    std::fclose(file);
    expect_same_decode(bytes, "jpeg", "earthSpherical.jpg");
}

// Pinned without the oracle: what each layout decodes to, by the PNG specification's rules.
TEST(Image, PngLayoutsDecodeToPinnedValues) {
    // 16-bit to 8-bit: round(v / 257), the halfway points between 128 and 129 and so on. Every
    // value, once, in a 256 x 256 grey image; the oracle agrees on all of them.
    Bytes png;
    {
        Bytes row_bytes(256 * 256 * 2);
        std::vector<png_bytep> rows(256);
        for (int v = 0; v < 65536; ++v) {
            row_bytes[2 * v] = std::uint8_t(v >> 8);
            row_bytes[2 * v + 1] = std::uint8_t(v);
        }
        for (int y = 0; y < 256; ++y) {
            rows[y] = row_bytes.data() + y * 512;
        }
        png_structp p =
            png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, png_error_jump, nullptr);
        png_infop info = png_create_info_struct(p);
        png_set_write_fn(p, &png, png_append, nullptr);
        const PngFile f{"every 16-bit value", 256, 256, 16, PNG_COLOR_TYPE_GRAY};
        const bool ok = png_write_all(p, info, f, rows.data(), nullptr, nullptr);
        png_destroy_write_struct(&p, &info);
        ASSERT_TRUE(ok);
    }
    const auto grey16 = dot3::decode_image(png);
    ASSERT_TRUE(grey16) << grey16.error().message;
    const std::uint16_t values[] = {0, 128, 129, 385, 386, 32896, 65406, 65407, 65535};
    const std::uint8_t rounded[] = {0, 0, 1, 1, 2, 128, 254, 255, 255};
    for (std::size_t i = 0; i < std::size(values); ++i) {
        const std::uint8_t *t = grey16->at(values[i] % 256, values[i] / 256);
        EXPECT_EQ(t[0], rounded[i]) << values[i];
        EXPECT_EQ(t[2], rounded[i]) << values[i];
        EXPECT_EQ(t[3], 255);
    }
    const auto oracle = oiio_decode(png, "png");
    ASSERT_TRUE(oracle);
    EXPECT_TRUE(grey16->rgba == oracle->rgba);
    // A 1-bit grey texel of 1 is white; palette entries carry their tRNS alpha; a colour key
    // makes its texels transparent and leaves the others opaque.
    const auto one_bit = dot3::decode_image(write_png({"grey 1", 8, 1, 1, PNG_COLOR_TYPE_GRAY}));
    ASSERT_TRUE(one_bit);
    for (int x = 0; x < 8; ++x) {
        const std::uint8_t v = one_bit->at(x, 0)[0];
        EXPECT_TRUE(v == 0 || v == 255) << int(v);
    }
    const auto palette =
        dot3::decode_image(write_png({"palette", 16, 16, 8, PNG_COLOR_TYPE_PALETTE, false, true}));
    ASSERT_TRUE(palette);
    for (int x = 0; x < 16; ++x) {
        const std::uint8_t *t = palette->at(x, 3);
        const int index = t[0]; // the palette's red is its index
        EXPECT_EQ(t[1], 255 - index);
        EXPECT_EQ(t[2], std::uint8_t(index * 7));
        EXPECT_EQ(t[3], std::uint8_t(index * 13));
    }
    // Interlacing changes the file, not the pixels.
    const auto plain = dot3::decode_image(write_png({"RGB", 31, 29, 8, PNG_COLOR_TYPE_RGB}));
    const auto adam7 = dot3::decode_image(write_png({"RGB", 31, 29, 8, PNG_COLOR_TYPE_RGB, true}));
    ASSERT_TRUE(plain && adam7);
    EXPECT_TRUE(plain->rgba == adam7->rgba);
}

TEST(Image, EncodedPngIsByteIdenticalToOpenImageIos) {
    const dot3::Image images[] = {noisy_rgba(1, 1, false), noisy_rgba(256, 256, false),
                                  noisy_rgba(67, 45, true), noisy_rgba(300, 7, true)};
    for (const dot3::Image &image : images) {
        SCOPED_TRACE(std::to_string(image.width) + " x " + std::to_string(image.height));
        const auto ours = dot3::encode_png(image);
        ASSERT_TRUE(ours) << ours.error().message;
        EXPECT_TRUE(*ours == oiio_encode(image, 1, PNG_FILTER_SUB));
        const auto defaults = dot3::detail::encode_png_with(image, -1, 0);
        ASSERT_TRUE(defaults);
        EXPECT_TRUE(*defaults == oiio_encode(image, -1, 0));
    }
}

TEST(Image, OpaquePngRoundTripsExactly) {
    dot3::Image image = noisy_rgba(129, 257, false);
    image.rgba[3] = 0; // a fully transparent texel keeps its colour too
    const auto png = dot3::encode_png(image);
    ASSERT_TRUE(png) << png.error().message;
    const auto decoded = dot3::decode_image(*png);
    ASSERT_TRUE(decoded) << decoded.error().message;
    EXPECT_EQ(decoded->width, image.width);
    EXPECT_EQ(decoded->height, image.height);
    EXPECT_TRUE(decoded->rgba == image.rgba);
}

TEST(Image, PartialAlphaIsWrittenStraight) {
    // encode_png takes colour as premultiplied by alpha, as the OpenImageIO writer did.
    dot3::Image image;
    image.width = 2;
    image.height = 1;
    image.rgba = {64, 128, 200, 128, 10, 20, 30, 0};
    const auto decoded = dot3::decode_image(*dot3::encode_png(image));
    ASSERT_TRUE(decoded);
    EXPECT_EQ(decoded->rgba, (Bytes{127, 255, 255, 128, 10, 20, 30, 0}));
}

TEST(Image, CorruptDataIsMalformedNotAnAbort) {
    Bytes png = write_png({"RGB", 31, 29, 8, PNG_COLOR_TYPE_RGB});
    png[png.size() / 2] ^= 0xff; // inside IDAT: its CRC no longer matches
    auto r = dot3::decode_image(png);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, dot3::ErrorCode::malformed);
    EXPECT_NE(r.error().message.find("the png image is corrupt: "), std::string::npos)
        << r.error().message;

    Bytes jpeg = write_jpeg({"baseline", 67, 45, JCS_RGB, JCS_YCbCr});
    // Zero the first Huffman table's code counts: libjpeg's error_exit, caught.
    for (std::size_t i = 2; i + 4 < jpeg.size(); ++i) {
        if (jpeg[i] == 0xff && jpeg[i + 1] == 0xc4) {
            for (std::size_t k = i + 5; k < i + 5 + 16; ++k) {
                jpeg[k] = 0xff;
            }
            break;
        }
    }
    r = dot3::decode_image(jpeg);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, dot3::ErrorCode::malformed);
    EXPECT_NE(r.error().message.find("the jpeg image is corrupt: "), std::string::npos)
        << r.error().message;
}

} // namespace
