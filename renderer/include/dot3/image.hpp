#pragma once
// 8-bit RGBA images and their PNG encoding.

#include "dot3/result.hpp"

#include <chrono>
#include <cstdint>
#include <span>
#include <vector>

namespace dot3 {

/// An 8-bit RGBA image, rows top to bottom, 4 bytes a pixel, no padding.
struct Image {
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> rgba; ///< width * height * 4 bytes
    /// Empty, or the same pixels at 16 bits a channel (width * height * 4 values, 0..65535, same
    /// order and premultiplication as rgba), when the render read back 16 bits (the raw debug
    /// views at bit_depth 16): rgba then holds them rounded to 8 bits, v8 = round(v16 / 257).
    std::vector<std::uint16_t> rgba16 = {};

    /// Pointer to pixel (x, y); x < width, y < height (asserted by the caller).
    const std::uint8_t *at(int x, int y) const {
        return rgba.data() + (std::size_t(y) * width + x) * 4;
    }
};

/// Encodes an image as PNG (8-bit RGBA). Deterministic: the same image gives the same bytes.
/// The colour is taken as premultiplied by alpha (as the OpenImageIO writer dot3 used before
/// took it) and written straight, as PNG stores it: a texel with 0 < alpha < 255 gets
/// min(255, c * 255 / alpha), 8-bit integers.
Result<std::vector<std::uint8_t>> encode_png(const Image &image);

/// Limits checked from an image's header before any pixel is decoded.
struct ImageLimits {
    int max_side = 8192;                  ///< pixels, either side
    std::int64_t max_pixels = 64ll << 20; ///< width * height
    /// Decoding stops with render_deadline once this passes (checked every few hundred rows).
    std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
};

/// An encoded image's size, read from its header alone.
struct ImageSize {
    int width = 0, height = 0;
};

/// Reads a PNG's or JPEG's size from its header (IHDR; the JPEG frame header, walking the
/// markers) without decoding a pixel, and checks it against `limits`. Errors as decode_image.
Result<ImageSize> read_image_size(std::span<const std::uint8_t> bytes,
                                  const ImageLimits &limits = {});

/// Decodes a PNG or JPEG (recognised by its first bytes, never by trying every reader) from
/// memory into 8-bit RGBA: grey, grey + alpha and RGB are expanded (alpha 255), 16-bit is
/// rounded to 8. Errors: unsupported_format (neither PNG nor JPEG), too_large (over limits,
/// from the header), malformed (a corrupt or truncated file).
Result<Image> decode_image(std::span<const std::uint8_t> bytes, const ImageLimits &limits = {});

} // namespace dot3
