// JPEG decoding through libjpeg-turbo, called the way OpenImageIO 2.4's JPEG reader called it so
// that the pixels are the same: the library's default decompression settings, CMYK converted by
// the reader (below), warnings (corrupt entropy data the library recovers from) not errors, no
// jpeg_finish_decompress after the last row.
//
// libjpeg reports fatal errors through error_exit, which must not return: on_jpeg_error longjmps
// back into the jpeg_* function below that made the call. The jump crosses only libjpeg's frames
// and this file's callbacks, none of which holds an object with a destructor (the C++ standard
// allows longjmp only there, [csetjmp.syn]).

#include "input/image_decoders.hpp"

#include "libjpeg_errors.hpp"

#include <algorithm>
#include <csetjmp>
#include <string>
#include <vector>

namespace dot3::detail {

namespace {

// A decompressor that is destroyed however decoding ended.
struct JpegDecompress {
    jpeg_decompress_struct cinfo{};
    JpegErrors errors{};
    bool created = false;
    JpegDecompress() {
        cinfo.err = jpeg_std_error(&errors.manager);
        errors.manager.error_exit = on_jpeg_error;
        errors.manager.output_message = on_jpeg_message;
    }
    JpegDecompress(const JpegDecompress &) = delete;
    JpegDecompress &operator=(const JpegDecompress &) = delete;
    ~JpegDecompress() {
        if (created) {
            jpeg_destroy_decompress(&cinfo);
        }
    }
};

bool jpeg_start(JpegDecompress &d, std::span<const std::uint8_t> bytes) {
    if (setjmp(d.errors.jump)) {
        return false;
    }
    jpeg_create_decompress(&d.cinfo);
    d.created = true;
    jpeg_mem_src(&d.cinfo, bytes.data(), static_cast<unsigned long>(bytes.size()));
    if (jpeg_read_header(&d.cinfo, FALSE) != JPEG_HEADER_OK) {
        std::snprintf(d.errors.message, sizeof d.errors.message, "it holds tables but no image");
        return false;
    }
    if (d.cinfo.jpeg_color_space == JCS_CMYK || d.cinfo.jpeg_color_space == JCS_YCCK) {
        d.cinfo.out_color_space = JCS_CMYK; // the library converts YCCK to CMYK
    }
    jpeg_start_decompress(&d.cinfo);
    return true;
}

bool jpeg_rows(JpegDecompress &d, JSAMPARRAY rows, JDIMENSION count) {
    if (setjmp(d.errors.jump)) {
        return false;
    }
    for (JDIMENSION done = 0; done < count;) {
        const JDIMENSION n = jpeg_read_scanlines(&d.cinfo, rows + done, count - done);
        if (n == 0) {
            std::snprintf(d.errors.message, sizeof d.errors.message, "its rows end early");
            return false;
        }
        done += n;
    }
    return true;
}

// OpenImageIO 2.4's CMYK conversion, in the same float steps so the bytes agree: libjpeg hands
// over Adobe's inverted CMYK, so R = C * K, G = M * K, B = Y * K with each channel in 0..1,
// then v * 255 + 0.5 truncated.
void cmyk_to_rgba(const std::uint8_t *cmyk, std::size_t texels, std::uint8_t *rgba) {
    constexpr float kToUnit = 1.0f / 255.0f;
    for (std::size_t i = 0; i < texels; ++i) {
        const std::uint8_t *s = cmyk + i * 4;
        std::uint8_t *d = rgba + i * 4;
        const float k = float(s[3]) * kToUnit;
        for (int c = 0; c < 3; ++c) {
            const float v = float(s[c]) * kToUnit * k;
            d[c] = std::uint8_t(std::clamp(v * 255.0f + 0.5f, 0.0f, 255.0f));
        }
        d[3] = 255;
    }
}

Error corrupt(const JpegDecompress &d) {
    return Error{ErrorCode::malformed,
                 std::string("the jpeg image is corrupt: ") + d.errors.message};
}

} // namespace

Result<Image> decode_jpeg(std::span<const std::uint8_t> bytes, const ImageLimits &limits) {
    JpegDecompress d;
    if (!jpeg_start(d, bytes)) {
        return corrupt(d);
    }
    const JDIMENSION width = d.cinfo.output_width, height = d.cinfo.output_height;
    if (auto s = check_image_limits(width, height, limits); !s) {
        return s.error();
    }
    const bool cmyk = d.cinfo.out_color_space == JCS_CMYK;
    const int components = d.cinfo.output_components;
    if (cmyk ? components != 4 : components < 1 || components > 3) {
        return Error{ErrorCode::unsupported_format,
                     "images must be grey, grey + alpha, RGB or RGBA, not " +
                         std::to_string(cmyk ? 3 : components) + " channels"};
    }
    Image image;
    image.width = int(width);
    image.height = int(height);
    image.rgba.resize(std::size_t(width) * height * 4);
    const std::size_t row_bytes = std::size_t(width) * std::size_t(components);
    std::vector<std::uint8_t> band(row_bytes * kDecodeBand);
    std::vector<JSAMPROW> rows(kDecodeBand);
    for (JDIMENSION i = 0; i < JDIMENSION(kDecodeBand); ++i) {
        rows[i] = band.data() + i * row_bytes;
    }
    for (JDIMENSION y = 0; y < height; y += kDecodeBand) {
        if (auto s = check_decode_deadline(limits); !s) {
            return s.error();
        }
        const JDIMENSION n = std::min<JDIMENSION>(kDecodeBand, height - y);
        if (!jpeg_rows(d, rows.data(), n)) {
            return corrupt(d);
        }
        std::uint8_t *rgba = image.rgba.data() + std::size_t(y) * width * 4;
        if (cmyk) {
            cmyk_to_rgba(band.data(), std::size_t(n) * width, rgba);
        } else {
            expand_to_rgba(band.data(), std::size_t(n) * width, components, rgba);
        }
    }
    return image;
}

} // namespace dot3::detail
