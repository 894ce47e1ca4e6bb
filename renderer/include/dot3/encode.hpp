#pragma once
// Output formats: a rendered image encoded as PNG (8 or 16 bits a channel), JPEG or WebP, and
// the format an HTTP Accept header or a file name asks for.

#include "dot3/image.hpp"

#include <array>
#include <optional>
#include <string_view>
#include <vector>

namespace dot3 {

/// format: the encoding of a render's answer.
enum class ImageFormat { png, jpeg, webp };
/// The formats' stable names, indexed by ImageFormat: the `format` parameter's values.
inline constexpr std::string_view kImageFormatNames[] = {"png", "jpeg", "webp"};

/// The format's default quality: JPEG 90, WebP 80 (lossy); PNG has none (0).
int default_quality(ImageFormat format);

/// How encode_image writes an image.
struct EncodeOptions {
    ImageFormat format = ImageFormat::png;
    /// 1..100; 0: default_quality(format). JPEG: libjpeg's quality (4:2:0 chroma below 90, 4:4:4
    /// from 90). WebP: lossy quality, 100 meaning lossless (exact RGBA). PNG: ignored.
    int quality = 0;
    /// 8 or 16, PNG only: 16 writes Image::rgba16 where the render read back 16 bits a channel
    /// (the raw debug views: RenderOptions::bit_depth), else each 8-bit level v as v * 257 (the
    /// exact 16-bit value of the same fraction: the shaded view reads back 8 bits).
    int bit_depth = 8;
    /// The request's background, linear RGB + alpha. JPEG has no alpha: the image is composited
    /// over this colour's RGB, over white when its alpha is 0 (transparent, the default).
    std::array<float, 4> background{0, 0, 0, 0};
};

/// Encodes an image (colour premultiplied by alpha, as render() returns it, see encode_png) in
/// `options.format`. Deterministic: the same image and options give the same bytes. PNG and
/// WebP keep alpha (WebP stores it straight, as PNG does); JPEG is composited over the matte
/// EncodeOptions::background names and is opaque. Errors: invalid_argument (the image's size and
/// pixels disagree, quality outside 0..100, bit_depth not 8 or 16, or 16 with another format,
/// WebP over 16383 pixels a side), internal (the encoder failed).
Result<std::vector<std::uint8_t>> encode_image(const Image &image, const EncodeOptions &options);

/// Encodes frames (each as render() returns it, all one size) as one animation that loops
/// forever, each frame shown 1/fps seconds: webp as an animated WebP (libwebp's WebPAnimEncoder,
/// every frame at `quality` as encode_image takes it, 100 lossless and exact), png as an APNG
/// (acTL, and per frame an fcTL and encode_png's compressed rows: IDAT for the first, fdAT after;
/// every frame whole, replacing the last). Deterministic. Errors: invalid_argument (no frames,
/// frames of different sizes, fps outside 1..1000, jpeg, bit_depth 16), internal.
Result<std::vector<std::uint8_t>> encode_animation(const std::vector<Image> &frames,
                                                   const EncodeOptions &options, int fps);

/// The media type of a format, e.g. "image/webp".
std::string_view media_type(ImageFormat format);

/// The file extension of a format, with its dot: ".png", ".jpg", ".webp".
std::string_view file_extension(ImageFormat format);

/// The format a file name's extension names (.png; .jpg, .jpeg; .webp, any case), or nothing.
std::optional<ImageFormat> format_of_path(std::string_view path);

/// The format of encoded bytes, from their signature (PNG, JPEG SOI, RIFF....WEBP), or nothing.
std::optional<ImageFormat> sniff_format(std::span<const std::uint8_t> bytes);

/// What an HTTP Accept header asks of a render (RFC 9110, 12.5.1): the format with the highest
/// q-value, each format taking the q of the most specific range that matches its media type;
/// ties go to the format named by an exact type (not image/* or */*), then png, webp, jpeg.
struct AcceptChoice {
    /// The chosen format; nothing when the header is empty, or when only wildcards (*/*,
    /// image/*) choose and PNG is among the formats allowed: the request's own format (or PNG)
    /// stands.
    std::optional<ImageFormat> format;
    /// False when the header allows none of image/png, image/jpeg and image/webp (406).
    bool acceptable = true;
};
/// Parses an Accept header; a range it cannot parse counts as not given.
AcceptChoice negotiate_format(std::string_view accept);

} // namespace dot3
