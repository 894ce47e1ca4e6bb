#pragma once

// The sRGB transfer curves (IEC 61966-2-1), on channels in 0..1: one definition for the parameter
// parser, the mip builder, the encoders, the image metrics and the renderer's clear colour.

#include <cmath>

namespace dot3::detail {

inline float srgb_to_linear(float c) {
    return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

inline float linear_to_srgb(float l) {
    return l <= 0.0031308f ? l * 12.92f : 1.055f * std::pow(l, 1 / 2.4f) - 0.055f;
}

} // namespace dot3::detail
