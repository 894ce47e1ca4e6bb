// JPEG encoding through libjpeg-turbo, memory to memory (jpeg_mem_dest).
//
// libjpeg reports fatal errors through error_exit, which must not return: on_jpeg_error longjmps
// back into the jpeg_* function below that made the call. The jump crosses only libjpeg's frames
// and this file's callbacks, none of which holds an object with a destructor ([csetjmp.syn]).

#include "output/encoders.hpp"

#include "libjpeg_errors.hpp"

#include <csetjmp>
#include <cstdlib>
#include <string>

namespace dot3::detail {

namespace {

// A compressor and its memory destination, released however encoding ended.
struct JpegCompress {
    jpeg_compress_struct cinfo{};
    JpegErrors errors{};
    unsigned char *buffer = nullptr; // jpeg_mem_dest's, malloc'd by libjpeg
    unsigned long size = 0;
    bool created = false;
    JpegCompress() {
        cinfo.err = jpeg_std_error(&errors.manager);
        errors.manager.error_exit = on_jpeg_error;
        errors.manager.output_message = on_jpeg_message;
    }
    JpegCompress(const JpegCompress &) = delete;
    JpegCompress &operator=(const JpegCompress &) = delete;
    ~JpegCompress() {
        if (created) {
            jpeg_destroy_compress(&cinfo);
        }
        std::free(buffer); // NOLINT(cppcoreguidelines-no-malloc): libjpeg allocated it
    }
};

bool jpeg_start(JpegCompress &c, int width, int height, int quality) {
    if (setjmp(c.errors.jump)) {
        return false;
    }
    jpeg_create_compress(&c.cinfo);
    c.created = true;
    jpeg_mem_dest(&c.cinfo, &c.buffer, &c.size);
    c.cinfo.image_width = JDIMENSION(width);
    c.cinfo.image_height = JDIMENSION(height);
    c.cinfo.input_components = 3;
    c.cinfo.in_color_space = JCS_RGB;
    jpeg_set_defaults(&c.cinfo);
    jpeg_set_quality(&c.cinfo, quality, TRUE);
    c.cinfo.optimize_coding = TRUE;
    c.cinfo.dct_method = JDCT_ISLOW;
    c.cinfo.write_JFIF_header = TRUE;
    if (quality >= 90) {
        // Full-resolution chroma: thin coloured edges (a debug view's seams) stay sharp.
        c.cinfo.comp_info[0].h_samp_factor = 1;
        c.cinfo.comp_info[0].v_samp_factor = 1;
    }
    jpeg_start_compress(&c.cinfo, TRUE);
    return true;
}

bool jpeg_rows(JpegCompress &c, const std::vector<std::uint8_t> &rgb, int width) {
    if (setjmp(c.errors.jump)) {
        return false;
    }
    const std::size_t stride = std::size_t(width) * 3;
    while (c.cinfo.next_scanline < c.cinfo.image_height) {
        // libjpeg takes rows as non-const pointers but only reads them.
        JSAMPROW row = const_cast<JSAMPROW>(rgb.data() + c.cinfo.next_scanline * stride);
        jpeg_write_scanlines(&c.cinfo, &row, 1);
    }
    jpeg_finish_compress(&c.cinfo);
    return true;
}

} // namespace

Result<std::vector<std::uint8_t>> encode_jpeg(const std::vector<std::uint8_t> &rgb, int width,
                                              int height, int quality) {
    JpegCompress c;
    if (!jpeg_start(c, width, height, quality) || !jpeg_rows(c, rgb, width)) {
        return Error{ErrorCode::internal, std::string("JPEG encoding failed: ") + c.errors.message};
    }
    return std::vector<std::uint8_t>(c.buffer, c.buffer + c.size);
}

} // namespace dot3::detail
