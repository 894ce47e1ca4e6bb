#pragma once
// OpenEXR writers for tests (OpenEXR 3.1's own writer, into memory): the bytes the decoder
// (decode_environment) is checked on. No OpenEXR type appears here.

#include <cstdint>
#include <string>
#include <vector>

namespace dot3::test {

/// How write_exr lays the file out.
struct ExrLayout {
    bool half = true;                ///< HALF channels; false: FLOAT
    bool alpha = false;              ///< an A channel of 0.5 besides R, G and B
    bool tiled = false;              ///< 16 x 16 tiles, one level; false: scanlines
    std::string compression = "zip"; ///< none, rle, zips, zip, piz, pxr24, b44, b44a, dwaa, dwab
    std::vector<std::string> extra;  ///< further FLOAT channels (of 0), e.g. {"Z"}
};

/// An EXR of `width` x `height` from linear RGB (3 floats a pixel, top row first), its
/// dataWindow at (`x0`, `y0`).
std::vector<std::uint8_t> write_exr(int width, int height, const std::vector<float> &rgb,
                                    const ExrLayout &layout = {}, int x0 = 0, int y0 = 0);

/// A luminance-only (Y) EXR of `width` x `height`, all 1.
std::vector<std::uint8_t> write_luminance_exr(int width, int height);

/// A two-part EXR (two 8 x 4 RGB images).
std::vector<std::uint8_t> write_two_part_exr();

/// A single-part deep scanline EXR (8 x 4 pixels, one sample each).
std::vector<std::uint8_t> write_deep_exr();

/// An equirectangular EXR (HALF, zip) whose upper half (+Y) is `top` and lower half `bottom`:
/// two_tone_hdr's layout.
std::vector<std::uint8_t> two_tone_exr(int width, const float top[3], const float bottom[3]);

} // namespace dot3::test
