// decode_environment (dot3/render.hpp): sniffs a user environment's format and hands it to its
// decoder (hdr_decoder.cpp, exr_decoder.cpp); the size check both run before they allocate.

#include "input/environment_decoders.hpp"

#include "dot3/budget.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

namespace dot3 {

namespace detail {

Status check_environment_size(std::string_view format, std::int64_t width, std::int64_t height,
                              std::size_t working_bytes, const LoadLimits &limits) {
    const std::string name = "environment (" + std::string(format) + "): ";
    if (width > limits.image.max_side || height > limits.image.max_side ||
        width * height > limits.image.max_pixels) {
        return Error{ErrorCode::too_large,
                     name + std::to_string(width) + " x " + std::to_string(height) +
                         " is over the image limits (" + std::to_string(limits.image.max_side) +
                         " a side, " + std::to_string(limits.image.max_pixels) + " pixels)"};
    }
    if (width < 2) {
        return Error{ErrorCode::unusable, name + "an environment is at least 2 wide"};
    }
    const std::size_t floats = std::size_t(width) * std::size_t(height) * 3 * sizeof(float);
    if (floats > limits.max_decoded_image_bytes) {
        return Error{ErrorCode::too_large,
                     name + std::to_string(floats) +
                         " bytes decoded is over the limit on decoded images (" +
                         std::to_string(limits.max_decoded_image_bytes) + ")"};
    }
    return limits.budget.check_bytes(saturating_mul_add(1, floats, working_bytes),
                                     "the environment");
}

} // namespace detail

namespace {

bool starts_with(std::span<const std::uint8_t> bytes, std::string_view prefix) {
    return bytes.size() >= prefix.size() &&
           std::equal(prefix.begin(), prefix.end(), bytes.begin(),
                      [](char a, std::uint8_t b) { return std::uint8_t(a) == b; });
}

} // namespace

Result<EnvironmentImage> decode_environment(std::span<const std::uint8_t> bytes,
                                            const LoadLimits &limits) {
    // OpenEXR's magic number, 20000630 little-endian.
    if (starts_with(bytes, "\x76\x2f\x31\x01")) {
        return detail::decode_exr(bytes, limits);
    }
    if (starts_with(bytes, "#?RADIANCE\n") || starts_with(bytes, "#?RGBE\n")) {
        return detail::decode_hdr(bytes, limits);
    }
    return Error{ErrorCode::unsupported_format,
                 "environment: neither a Radiance .hdr (starting #?RADIANCE or #?RGBE) nor an "
                 "OpenEXR image"};
}

Status apply_job_environment(RenderOptions &options, const JobInput &input,
                             const LoadLimits &limits) {
    if (input.environment.empty()) {
        return Ok{};
    }
    auto image = decode_environment(input.environment, limits);
    if (!image) {
        return image.error();
    }
    options.environment_image = std::make_shared<const EnvironmentImage>(std::move(*image));
    return Ok{};
}

} // namespace dot3
