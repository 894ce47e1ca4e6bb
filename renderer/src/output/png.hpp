#pragma once
// Private: PNG encoding with explicit zlib settings, for the benchmark that chose encode_png's.

#include "dot3/image.hpp"

namespace dot3::detail {

/// level: zlib 0..9 (-1: 6, the default of the OpenImageIO writer this replaced); filter: a
/// PNG_FILTER_* mask (0: PNG_NO_FILTERS, that writer's default).
Result<std::vector<std::uint8_t>> encode_png_with(const Image &image, int level, int filter);

} // namespace dot3::detail
