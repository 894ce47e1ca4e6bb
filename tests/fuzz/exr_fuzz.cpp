// libFuzzer target: the OpenEXR decoder of user environments (the corpus files start with the
// format's magic number, so decode_environment hands them to it), under small limits so a
// declared size is refused or decoded quickly.

#include "dot3/render.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    dot3::LoadLimits limits;
    limits.image.max_side = 1024;
    limits.image.max_pixels = 1 << 18;
    limits.budget.max_bytes = 16u << 20;
    auto image = dot3::decode_environment({data, size}, limits);
    if (image) {
        // What the renderer relies on: the size it says and finite, non-negative radiance.
        if (image->rgb.size() != std::size_t(image->width) * std::size_t(image->height) * 3) {
            __builtin_trap();
        }
        for (float v : image->rgb) {
            if (!std::isfinite(v) || v < 0) {
                __builtin_trap();
            }
        }
    }
    return 0;
}
