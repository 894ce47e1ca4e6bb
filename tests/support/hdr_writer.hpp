#pragma once
// A Radiance .hdr writer for tests: the bytes the decoder (decode_environment) is checked on.

#include <cstdint>
#include <string>
#include <vector>

namespace dot3::test {

/// One linear RGB value as RGBE (Ward's rgbe.c: the largest channel's frexp exponent + 128).
std::vector<std::uint8_t> rgbe_of(float r, float g, float b);

/// An .hdr of `width` x `height` from RGBE pixels (4 bytes each, top row first): flat
/// scanlines, or new-style run-length ones (width 8..32767) when `rle`.
std::vector<std::uint8_t> write_hdr(int width, int height, const std::vector<std::uint8_t> &rgbe,
                                    bool rle);

/// An equirectangular .hdr (RLE) whose upper half (+Y) is `top` and lower half `bottom`.
std::vector<std::uint8_t> two_tone_hdr(int width, const float top[3], const float bottom[3]);

/// The scene document such an environment is checked with: a level-camera, mirror-like metal
/// sphere (48 x 24 segments) under shading pbr, no lights, no tone mapping, 64 x 64. Its upper
/// quarter (x 32, y 18) shows the environment's upper half, its lower quarter (32, 46) the lower.
std::string mirror_sphere_document();

} // namespace dot3::test
