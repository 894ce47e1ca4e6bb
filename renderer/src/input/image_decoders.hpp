#pragma once
// Private: the PNG (libpng), JPEG (libjpeg-turbo) and WebP (libwebp) decoders behind decode_image,
// and what they share. decode_image (image.cpp) has sniffed the format and checked the header's
// size against the limits before either is called.

#include "dot3/image.hpp"

#include <cstddef>
#include <cstdint>
#include <span>

namespace dot3::detail {

/// Rows decoded between two deadline checks, so that a deadline stops a large decode within a
/// few milliseconds.
constexpr int kDecodeBand = 256;

/// The render_deadline error when `limits.deadline` has passed, Ok otherwise.
Status check_decode_deadline(const ImageLimits &limits);

/// The too_large or malformed error when w x h is zero or over `limits`, Ok otherwise.
Status check_image_limits(std::int64_t w, std::int64_t h, const ImageLimits &limits);

/// Writes `texels` texels of 1 (grey), 2 (grey, alpha) or 3 (RGB) 8-bit channels at `src` as
/// RGBA at `dst` (4 * texels bytes): grey is copied to R, G and B, a missing alpha is 255.
void expand_to_rgba(const std::uint8_t *src, std::size_t texels, int channels, std::uint8_t *dst);

/// Decodes a PNG (the caller has seen its signature) as OpenImageIO 2.4's PNG reader did:
/// palette, low bit depths and tRNS expanded to 8-bit channels, 16-bit channels rounded to
/// 8 (round(v / 257)), alpha kept unassociated. Errors: malformed, too_large, render_deadline.
Result<Image> decode_png(std::span<const std::uint8_t> bytes, const ImageLimits &limits);

/// Decodes a JPEG (the caller has walked its markers) with libjpeg-turbo's default settings
/// (islow IDCT, fancy upsampling), as OpenImageIO 2.4's JPEG reader did: grey as grey, YCbCr
/// and RGB as RGB, CMYK and YCCK as R = C * K, G = M * K, B = Y * K. Errors: malformed,
/// unsupported_format, too_large, render_deadline.
Result<Image> decode_jpeg(std::span<const std::uint8_t> bytes, const ImageLimits &limits);

/// A WebP's size from its header (libwebp's WebPGetFeatures: no pixels decoded), checked
/// against `limits`; an animated WebP is unsupported_format.
Result<ImageSize> read_webp_size(std::span<const std::uint8_t> bytes, const ImageLimits &limits);

/// Decodes a still WebP (lossy or lossless, with or without alpha) with libwebp into RGBA, alpha
/// unassociated. Errors: malformed, unsupported_format, too_large, render_deadline.
Result<Image> decode_webp(std::span<const std::uint8_t> bytes, const ImageLimits &limits);

} // namespace dot3::detail
