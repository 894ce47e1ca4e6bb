#pragma once
// Mip chains built on the CPU: glGenerateMipmap costs 80-180 ms per 1024^2 texture on llvmpipe.

#include "dot3/image.hpp"

#include <chrono>
#include <vector>

namespace dot3::detail {

/// Levels 1.. of a mip chain (level 0 is the image itself), each a 2x2 box filter of the one
/// above (odd sizes clamp at the edge). Colour textures (srgb) are averaged in linear light.
/// Stops early (fewer levels) once `deadline` passes.
std::vector<Image> build_mip_chain(
    const Image &image, bool srgb,
    std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max());

} // namespace dot3::detail
