#pragma once
// Private: the decoders behind decode_environment (environment_decoder.cpp sniffs the format and
// calls one), and the size check they share.

#include "dot3/render.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace dot3::detail {

/// The too_large error when a `width` x `height` environment is over limits.image (a side, the
/// pixels), its floats (12 bytes a texel) over limits.max_decoded_image_bytes, or the floats
/// plus `working_bytes` (what the decoder allocates beside them) over limits.budget; unusable
/// when narrower than 2. `format` names the file in the message (".hdr", ".exr"). Ok otherwise.
Status check_environment_size(std::string_view format, std::int64_t width, std::int64_t height,
                              std::size_t working_bytes, const LoadLimits &limits);

/// Decodes a Radiance .hdr (the caller has seen #?RADIANCE or #?RGBE): decode_environment's
/// contract for that format.
Result<EnvironmentImage> decode_hdr(std::span<const std::uint8_t> bytes, const LoadLimits &limits);

/// Decodes a single-part OpenEXR image (the caller has seen its magic number) from memory with
/// OpenEXR 3.1: decode_environment's contract for that format.
Result<EnvironmentImage> decode_exr(std::span<const std::uint8_t> bytes, const LoadLimits &limits);

} // namespace dot3::detail
