// PNG encoding of rendered images through OpenImageIO, from memory to memory.

#include "output/png.hpp"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

namespace dot3 {

Result<std::vector<std::uint8_t>> encode_png(const Image &image) {
    // Measured (README, "Speed"): zlib level 1 with the SUB filter encodes about 5x faster than
    // the defaults at nearly the same size.
    return detail::encode_png_with(image, 1, 0x10 /* PNG_FILTER_SUB */);
}

Result<std::vector<std::uint8_t>> detail::encode_png_with(const Image &image, int level,
                                                          int filter) {
    if (image.width <= 0 || image.height <= 0 ||
        image.rgba.size() != std::size_t(image.width) * image.height * 4) {
        return Error{ErrorCode::invalid_argument, "encode_png: image size and pixel data disagree"};
    }
    std::vector<unsigned char> out;
    out.reserve(image.rgba.size() / 2);
    OIIO::Filesystem::IOVecOutput proxy(out);
    auto writer = OIIO::ImageOutput::create("png", &proxy);
    if (!writer) {
        return Error{ErrorCode::internal, "OpenImageIO has no PNG writer"};
    }
    OIIO::ImageSpec spec(image.width, image.height, 4, OIIO::TypeDesc::UINT8);
    if (level >= 0) {
        spec.attribute("png:compressionLevel", level);
    }
    if (filter != 0) {
        spec.attribute("png:filter", filter);
    }
    if (!writer->open("out.png", spec) ||
        !writer->write_image(OIIO::TypeDesc::UINT8, image.rgba.data()) || !writer->close()) {
        return Error{ErrorCode::internal, "PNG encoding failed: " + writer->geterror()};
    }
    return std::vector<std::uint8_t>(out.begin(), out.end());
}

} // namespace dot3
