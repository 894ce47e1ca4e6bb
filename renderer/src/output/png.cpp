// PNG encoding of rendered images through libpng, from memory to memory, with the same libpng
// calls and settings as the OpenImageIO 2.4 PNG writer dot3 used before, so that the bytes are
// the same: an oFFs chunk of (0, 0), no gAMA, sRGB or text chunks, the default zlib strategy,
// the colour divided by alpha (that writer took its input as premultiplied), one png_write_row
// a row.
//
// libpng reports errors with longjmp: every libpng call that can fail runs in one of the small
// png_* functions below that set the jump target, and the jump crosses only libpng's frames and
// this file's callbacks, none of which holds an object with a destructor ([csetjmp.syn]).

#include "output/png.hpp"
#include "libpng_errors.hpp"
#include "output/encoders.hpp"

#include <png.h>
#include <zlib.h>

#include <algorithm>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <new>
#include <string>

namespace dot3 {

namespace {

// What libpng's callbacks reach through its io and error pointers.
struct PngSink {
    std::vector<std::uint8_t> *out = nullptr;
    detail::PngError error;
};

void on_png_write(png_structp png, png_bytep data, std::size_t n) {
    auto *sink = static_cast<PngSink *>(png_get_io_ptr(png));
    bool out_of_memory = false;
    try {
        sink->out->insert(sink->out->end(), data, data + n);
    } catch (const std::bad_alloc &) {
        out_of_memory = true;
    }
    if (out_of_memory) {
        png_error(png, "out of memory");
    }
}

void on_png_flush(png_structp) {}

struct PngWriteStruct {
    png_structp png = nullptr;
    png_infop info = nullptr;
    PngWriteStruct() = default;
    PngWriteStruct(const PngWriteStruct &) = delete;
    PngWriteStruct &operator=(const PngWriteStruct &) = delete;
    ~PngWriteStruct() { png_destroy_write_struct(&png, info ? &info : nullptr); }
};

bool png_start(png_structp png, png_infop info, const Image &image, int level, int filter,
               int bit_depth) {
    if (setjmp(png_jmpbuf(png))) {
        return false;
    }
    png_set_compression_level(
        png, std::clamp(level < 0 ? 6 : level, Z_NO_COMPRESSION, Z_BEST_COMPRESSION));
    png_set_compression_strategy(png, Z_DEFAULT_STRATEGY);
    png_set_filter(png, 0, filter);
    png_set_option(png, PNG_SKIP_sRGB_CHECK_PROFILE, PNG_OPTION_ON);
    png_set_IHDR(png, info, png_uint_32(image.width), png_uint_32(image.height), bit_depth,
                 PNG_COLOR_TYPE_RGB_ALPHA, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    png_set_oFFs(png, info, 0, 0, PNG_OFFSET_PIXEL);
    png_write_info(png, info);
    png_set_packing(png);
    return true;
}

bool png_row(png_structp png, png_bytep row) {
    if (setjmp(png_jmpbuf(png))) {
        return false;
    }
    png_write_row(png, row);
    return true;
}

bool png_end(png_structp png, png_infop info) {
    if (setjmp(png_jmpbuf(png))) {
        return false;
    }
    png_write_end(png, info);
    return true;
}

// Straight alpha from premultiplied, as OpenImageIO's PNG writer computed it: each colour
// channel of a texel whose alpha is not 0 becomes min(255, c * 255 / alpha), in integers.
void unpremultiply(std::uint8_t *row, int width) {
    for (int x = 0; x < width; ++x) {
        std::uint8_t *t = row + std::size_t(x) * 4;
        const unsigned alpha = t[3];
        if (alpha != 0 && alpha != 255) {
            for (int c = 0; c < 3; ++c) {
                t[c] = std::uint8_t(std::min(255u, t[c] * 255u / alpha));
            }
        }
    }
}

Error failed(const PngSink &sink) {
    return Error{ErrorCode::internal, std::string("PNG encoding failed: ") + sink.error.message};
}

// 8-bit levels v as 16-bit big-endian v * 257, in place from the back: `row` holds width * 4
// bytes and has room for twice that.
void widen_to_16(std::vector<std::uint8_t> &row, int width) {
    for (std::size_t i = std::size_t(width) * 4; i-- > 0;) {
        row[i * 2] = row[i];
        row[i * 2 + 1] = row[i];
    }
}

// A row of 16-bit premultiplied samples as straight big-endian 16-bit PNG samples: each colour
// channel of a texel whose alpha is not 0 becomes min(65535, c * 65535 / alpha), in integers
// (unpremultiply's rule at 16 bits). `row` holds width * 8 bytes.
void straight_16(const std::uint16_t *samples, std::uint8_t *row, int width) {
    for (int x = 0; x < width; ++x) {
        const std::uint16_t *t = samples + std::size_t(x) * 4;
        const std::uint32_t alpha = t[3];
        for (int c = 0; c < 4; ++c) {
            std::uint32_t v = t[c];
            if (c < 3 && alpha != 0 && alpha != 65535) {
                v = std::min<std::uint32_t>(65535u, v * 65535u / alpha);
            }
            row[std::size_t(x) * 8 + std::size_t(c) * 2] = std::uint8_t(v >> 8);
            row[std::size_t(x) * 8 + std::size_t(c) * 2 + 1] = std::uint8_t(v & 0xff);
        }
    }
}

Result<std::vector<std::uint8_t>> encode_png_depth(const Image &image, int level, int filter,
                                                   int bit_depth) {
    const std::size_t samples = std::size_t(image.width) * std::size_t(image.height) * 4;
    if (image.width <= 0 || image.height <= 0 || image.rgba.size() != samples ||
        (!image.rgba16.empty() && image.rgba16.size() != samples)) {
        return Error{ErrorCode::invalid_argument, "encode_png: image size and pixel data disagree"};
    }
    // 16 bits read back are written as they are; otherwise 16 bits widen the 8-bit levels.
    const bool read_16 = bit_depth == 16 && !image.rgba16.empty();
    std::vector<std::uint8_t> out;
    out.reserve(image.rgba.size() / 2);
    PngSink sink{&out, {}};
    PngWriteStruct write;
    write.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &sink.error, detail::on_png_error,
                                        detail::on_png_warning);
    if (write.png != nullptr) {
        write.info = png_create_info_struct(write.png);
    }
    if (write.info == nullptr) {
        return Error{ErrorCode::internal, "libpng could not allocate its encoder"};
    }
    png_set_write_fn(write.png, &sink, on_png_write, on_png_flush);
    if (!png_start(write.png, write.info, image, level, filter, bit_depth)) {
        return failed(sink);
    }
    const std::size_t row_bytes = std::size_t(image.width) * 4;
    std::vector<std::uint8_t> row(row_bytes * (bit_depth == 16 ? 2 : 1));
    for (int y = 0; y < image.height; ++y) {
        if (read_16) {
            straight_16(image.rgba16.data() + std::size_t(y) * row_bytes, row.data(), image.width);
            if (!png_row(write.png, row.data())) {
                return failed(sink);
            }
            continue;
        }
        std::memcpy(row.data(), image.rgba.data() + std::size_t(y) * row_bytes, row_bytes);
        unpremultiply(row.data(), image.width);
        if (bit_depth == 16) {
            widen_to_16(row, image.width);
        }
        if (!png_row(write.png, row.data())) {
            return failed(sink);
        }
    }
    if (!png_end(write.png, write.info)) {
        return failed(sink);
    }
    return out;
}

} // namespace

Result<std::vector<std::uint8_t>> encode_png(const Image &image) {
    // Measured (README, "Speed"): zlib level 1 with the SUB filter encodes about 5x faster than
    // the defaults at nearly the same size.
    return detail::encode_png_with(image, 1, PNG_FILTER_SUB);
}

Result<std::vector<std::uint8_t>> detail::encode_png_with(const Image &image, int level,
                                                          int filter) {
    return encode_png_depth(image, level, filter, 8);
}

Result<std::vector<std::uint8_t>> detail::encode_png16(const Image &image) {
    return encode_png_depth(image, 1, PNG_FILTER_SUB, 16);
}

} // namespace dot3
