#pragma once
// Private: the JPEG (libjpeg-turbo), WebP (libwebp) and 16-bit PNG (libpng) encoders behind
// encode_image (output/encode.cpp), which has checked the image's size and the options.

#include "dot3/image.hpp"

#include <webp/encode.h>

#include <cstdint>
#include <vector>

namespace dot3::detail {

/// Encodes `rgb` (width * height * 3 bytes, opaque sRGB, rows top to bottom) as a baseline
/// JPEG at libjpeg quality 1..100: 4:4:4 chroma from 90, 4:2:0 below, optimized Huffman tables,
/// the integer DCT (exact in every libjpeg-turbo build), no JFIF density, no comment.
Result<std::vector<std::uint8_t>> encode_jpeg(const std::vector<std::uint8_t> &rgb, int width,
                                              int height, int quality);

/// Encodes an image whose colour is straight (not premultiplied) RGBA as WebP: lossy at
/// quality 1..99 (alpha compressed losslessly), lossless with every value exact at 100.
Result<std::vector<std::uint8_t>> encode_webp(const Image &straight, int quality);
/// encode_webp's libwebp settings for `quality` (lossless and exact at 100, method 4, one thread),
/// validated; the animated encoder uses the same.
Result<WebPConfig> webp_config(int quality);

/// The side past which WebP cannot store an image (the format's 14-bit sizes).
constexpr int kWebpMaxSide = 16383;

/// encode_png's PNG with 16 bits a channel, big-endian: Image::rgba16 where the render read back
/// 16 bits (unpremultiplied as encode_png does, at 16 bits), else each 8-bit level v (after
/// unpremultiplying) as v * 257.
Result<std::vector<std::uint8_t>> encode_png16(const Image &image);

/// Straight RGBA frames of one size as an animated WebP looping forever, frame i starting at
/// round(1000 i / fps) milliseconds, each at `quality` as encode_webp takes it.
Result<std::vector<std::uint8_t>> encode_animated_webp(const std::vector<Image> &straight,
                                                       int quality, int fps);

/// Frames of one size (premultiplied, as encode_png takes them) as an APNG looping forever, a
/// frame every 1/fps seconds.
Result<std::vector<std::uint8_t>> encode_apng(const std::vector<Image> &frames, int fps);

} // namespace dot3::detail
