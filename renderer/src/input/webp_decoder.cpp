// WebP through libwebp (EXT_texture_webp): the size and features from the bitstream header, checked
// against the limits before a pixel is allocated, then decoded straight into RGBA, fed in slices so
// that a deadline stops a large image.

#include "input/image_decoders.hpp"

#include <webp/decode.h>

#include <algorithm>
#include <memory>
#include <string>

namespace dot3::detail {

namespace {

constexpr std::size_t kWebpSlice = 64 * 1024; // bytes fed between two deadline checks

struct IDecoderFree {
    void operator()(WebPIDecoder *d) const { WebPIDelete(d); }
};

} // namespace

Result<ImageSize> read_webp_size(std::span<const std::uint8_t> bytes, const ImageLimits &limits) {
    WebPBitstreamFeatures features;
    if (WebPGetFeatures(bytes.data(), bytes.size(), &features) != VP8_STATUS_OK) {
        return Error{ErrorCode::malformed, "the WebP header is corrupt or truncated"};
    }
    if (features.has_animation) {
        return Error{ErrorCode::unsupported_format,
                     "the WebP is animated; textures must be still images"};
    }
    if (auto s = check_image_limits(features.width, features.height, limits); !s) {
        return s.error();
    }
    return ImageSize{features.width, features.height};
}

Result<Image> decode_webp(std::span<const std::uint8_t> bytes, const ImageLimits &limits) {
    auto size = read_webp_size(bytes, limits);
    if (!size) {
        return size.error();
    }
    Image image;
    image.width = size->width;
    image.height = size->height;
    image.rgba.resize(std::size_t(image.width) * std::size_t(image.height) * 4);
    std::unique_ptr<WebPIDecoder, IDecoderFree> decoder(
        WebPINewRGB(MODE_RGBA, image.rgba.data(), image.rgba.size(), image.width * 4));
    if (!decoder) {
        return Error{ErrorCode::malformed, "the WebP decoder could not start"};
    }
    VP8StatusCode status = VP8_STATUS_SUSPENDED;
    for (std::size_t at = 0; at < bytes.size() && status == VP8_STATUS_SUSPENDED;) {
        if (auto s = check_decode_deadline(limits); !s) {
            return s.error();
        }
        const std::size_t n = std::min(kWebpSlice, bytes.size() - at);
        status = WebPIAppend(decoder.get(), bytes.data() + at, n);
        at += n;
    }
    if (status != VP8_STATUS_OK) {
        return Error{ErrorCode::malformed, status == VP8_STATUS_SUSPENDED
                                               ? "the WebP image is truncated"
                                               : "the WebP image is corrupt"};
    }
    return image;
}

} // namespace dot3::detail
