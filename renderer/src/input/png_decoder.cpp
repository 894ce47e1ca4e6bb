// PNG decoding through libpng, called the way OpenImageIO 2.4's PNG reader called it so that the
// pixels are the same: png_set_expand (palette, 1-, 2- and 4-bit grey and tRNS to 8-bit
// channels), rows read in order, an interlaced image read whole (in its seven passes) and then
// checked to its end, a non-interlaced one not read past its last row.
//
// libpng reports errors with longjmp. Every libpng call that can fail runs in one of the small
// png_* functions below that set the jump target; the jump crosses only libpng's frames and this
// file's callbacks, none of which holds an object with a destructor (the C++ standard allows
// longjmp only there, [csetjmp.syn]).

#include "input/image_decoders.hpp"
#include "libpng_errors.hpp"

#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace dot3::detail {

namespace {

// What libpng's callbacks reach through its io and error pointers: plain data only.
struct PngSource {
    const std::uint8_t *data = nullptr;
    std::size_t size = 0;
    std::size_t offset = 0;
    PngError error;
};

void on_png_read(png_structp png, png_bytep out, std::size_t n) {
    auto *source = static_cast<PngSource *>(png_get_io_ptr(png));
    if (n > source->size - source->offset) {
        png_error(png, "the data ends early");
    }
    std::memcpy(out, source->data + source->offset, n);
    source->offset += n;
}

// Frees libpng's structures however decoding ended.
struct PngReadStruct {
    png_structp png = nullptr;
    png_infop info = nullptr;
    PngReadStruct() = default;
    PngReadStruct(const PngReadStruct &) = delete;
    PngReadStruct &operator=(const PngReadStruct &) = delete;
    ~PngReadStruct() { png_destroy_read_struct(&png, info ? &info : nullptr, nullptr); }
};

// The decoded rows' layout, after png_set_expand.
struct PngLayout {
    png_uint_32 width = 0, height = 0;
    int channels = 0;  // 1 grey, 2 grey + alpha, 3 RGB, 4 RGBA
    int bit_depth = 0; // 8 or 16
    int passes = 0;    // 1, or 7 for Adam7 interlacing
    std::size_t row_bytes = 0;
};

bool png_start(png_structp png, png_infop info, PngLayout &layout) {
    if (setjmp(png_jmpbuf(png))) {
        return false;
    }
    png_read_info(png, info);
    png_set_expand(png);
    layout.passes = png_set_interlace_handling(png);
    png_read_update_info(png, info);
    layout.width = png_get_image_width(png, info);
    layout.height = png_get_image_height(png, info);
    layout.channels = png_get_channels(png, info);
    layout.bit_depth = png_get_bit_depth(png, info);
    layout.row_bytes = png_get_rowbytes(png, info);
    return true;
}

bool png_rows(png_structp png, png_bytepp rows, png_uint_32 count) {
    if (setjmp(png_jmpbuf(png))) {
        return false;
    }
    png_read_rows(png, rows, nullptr, count);
    return true;
}

bool png_end(png_structp png) {
    if (setjmp(png_jmpbuf(png))) {
        return false;
    }
    png_read_end(png, nullptr);
    return true;
}

// One decoded row as RGBA. 16-bit channels (big-endian) become 8-bit as round(v / 257), which is
// what OpenImageIO's conversion through float gave: v * 255 / 65535 is never halfway between two
// integers, so there is no tie to break. Narrows in place, so `row` is overwritten.
void row_to_rgba(std::uint8_t *row, const PngLayout &layout, std::uint8_t *rgba) {
    const std::size_t values = std::size_t(layout.width) * std::size_t(layout.channels);
    if (layout.bit_depth == 16) {
        for (std::size_t i = 0; i < values; ++i) {
            const unsigned v = unsigned(row[2 * i]) << 8 | row[2 * i + 1];
            row[i] = std::uint8_t((v + 128) / 257);
        }
    }
    if (layout.channels == 4) {
        std::memcpy(rgba, row, values);
    } else {
        expand_to_rgba(row, layout.width, layout.channels, rgba);
    }
}

Error corrupt(const PngSource &source) {
    return Error{ErrorCode::malformed,
                 std::string("the png image is corrupt: ") + source.error.message};
}

// Non-interlaced: a band of rows at a time; 8-bit RGBA straight into the image.
Status read_rows_in_bands(png_structp png, const PngLayout &layout, const PngSource &source,
                          const ImageLimits &limits, Image &image) {
    const bool direct = layout.channels == 4 && layout.bit_depth == 8;
    std::vector<std::uint8_t> band(direct ? 0 : layout.row_bytes * kDecodeBand);
    std::vector<png_bytep> rows(kDecodeBand);
    for (png_uint_32 y = 0; y < layout.height; y += kDecodeBand) {
        if (auto s = check_decode_deadline(limits); !s) {
            return s;
        }
        const png_uint_32 n = std::min<png_uint_32>(kDecodeBand, layout.height - y);
        for (png_uint_32 i = 0; i < n; ++i) {
            rows[i] = direct ? image.rgba.data() + (std::size_t(y) + i) * layout.width * 4
                             : band.data() + i * layout.row_bytes;
        }
        if (!png_rows(png, rows.data(), n)) {
            return corrupt(source);
        }
        if (!direct) {
            for (png_uint_32 i = 0; i < n; ++i) {
                row_to_rgba(rows[i], layout,
                            image.rgba.data() + (std::size_t(y) + i) * layout.width * 4);
            }
        }
    }
    return Ok{};
}

// Interlaced: each pass fills in pixels all over the image, so the whole image is decoded into
// a buffer of its own (as OpenImageIO did), each pass in bands, then read to its end.
Status read_passes(png_structp png, const PngLayout &layout, const PngSource &source,
                   const ImageLimits &limits, Image &image) {
    std::vector<std::uint8_t> pixels(layout.row_bytes * layout.height);
    std::vector<png_bytep> rows(layout.height);
    for (png_uint_32 y = 0; y < layout.height; ++y) {
        rows[y] = pixels.data() + std::size_t(y) * layout.row_bytes;
    }
    for (int pass = 0; pass < layout.passes; ++pass) {
        for (png_uint_32 y = 0; y < layout.height; y += kDecodeBand) {
            if (auto s = check_decode_deadline(limits); !s) {
                return s;
            }
            const png_uint_32 n = std::min<png_uint_32>(kDecodeBand, layout.height - y);
            if (!png_rows(png, rows.data() + y, n)) {
                return corrupt(source);
            }
        }
    }
    if (!png_end(png)) {
        return corrupt(source);
    }
    for (png_uint_32 y = 0; y < layout.height; ++y) {
        row_to_rgba(rows[y], layout, image.rgba.data() + std::size_t(y) * layout.width * 4);
    }
    return Ok{};
}

} // namespace

Result<Image> decode_png(std::span<const std::uint8_t> bytes, const ImageLimits &limits) {
    PngSource source{bytes.data(), bytes.size(), 0, {}};
    PngReadStruct read;
    read.png =
        png_create_read_struct(PNG_LIBPNG_VER_STRING, &source.error, on_png_error, on_png_warning);
    if (read.png != nullptr) {
        read.info = png_create_info_struct(read.png);
    }
    if (read.info == nullptr) {
        return Error{ErrorCode::internal, "libpng could not allocate its decoder"};
    }
    png_set_read_fn(read.png, &source, on_png_read);
    PngLayout layout;
    if (!png_start(read.png, read.info, layout)) {
        return corrupt(source);
    }
    if (auto s = check_image_limits(layout.width, layout.height, limits); !s) {
        return s.error();
    }
    if (layout.channels < 1 || layout.channels > 4 ||
        (layout.bit_depth != 8 && layout.bit_depth != 16)) {
        return Error{ErrorCode::unsupported_format,
                     "images must be grey, grey + alpha, RGB or RGBA, not " +
                         std::to_string(layout.channels) + " channels"};
    }
    Image image;
    image.width = int(layout.width);
    image.height = int(layout.height);
    image.rgba.resize(std::size_t(layout.width) * layout.height * 4);
    const Status read_status = layout.passes > 1
                                   ? read_passes(read.png, layout, source, limits, image)
                                   : read_rows_in_bands(read.png, layout, source, limits, image);
    if (!read_status) {
        return read_status.error();
    }
    return image;
}

} // namespace dot3::detail
