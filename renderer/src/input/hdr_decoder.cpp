// The Radiance .hdr (RGBE) decoder for user environments (dot3/render.hpp, decode_environment;
// environment_decoder.cpp sends it the files that start #?RADIANCE or #?RGBE).
// The format is Greg Ward's ("Real Pixels", Graphics Gems II, 1991; the Radiance file format
// notes): a text header ending in an empty line, a resolution line, then scanlines of 4-byte
// RGBE pixels, each scanline either flat or, in the "new-style" encoding, the four channels one
// after another, each as runs (a count byte over 128: count - 128 copies of the next byte) and
// literals (a count byte of 1..128: that many bytes). Every read is bounds-checked: the input is
// an untrusted request body.

#include "input/environment_decoders.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace dot3 {

namespace {

Error malformed(const std::string &what) {
    return Error{ErrorCode::malformed, "environment (.hdr): " + what};
}

/// Reads one header line (without its newline) at `at`; false when the input ends first or the
/// line is over 4 KiB (a header line is a short variable).
bool read_line(std::span<const std::uint8_t> bytes, std::size_t &at, std::string_view &line) {
    constexpr std::size_t kMaxLine = 4096;
    const std::size_t start = at;
    while (at < bytes.size() && bytes[at] != '\n') {
        if (at - start >= kMaxLine) {
            return false;
        }
        ++at;
    }
    if (at >= bytes.size()) {
        return false;
    }
    line = std::string_view(reinterpret_cast<const char *>(bytes.data()) + start, at - start);
    ++at; // the newline
    return true;
}

/// A decimal in [1, 1 << 30] from `text` at `at`, skipping spaces before it.
bool read_side(std::string_view text, std::size_t &at, int &out) {
    while (at < text.size() && text[at] == ' ') {
        ++at;
    }
    std::int64_t v = 0;
    const std::size_t start = at;
    while (at < text.size() && text[at] >= '0' && text[at] <= '9' && at - start < 10) {
        v = v * 10 + (text[at] - '0');
        ++at;
    }
    if (at == start || v < 1 || v > (std::int64_t(1) << 30)) {
        return false;
    }
    out = int(v);
    return true;
}

/// The resolution line: only the standard orientation, "-Y H +X W" (top row first, left to
/// right), which is what equirectangular environments are written with.
Result<ImageSize> read_resolution(std::string_view line) {
    ImageSize size;
    std::size_t at = 0;
    if (line.substr(0, 2) != "-Y" || !read_side(line, at = 2, size.height)) {
        return Error{ErrorCode::unsupported_format,
                     "environment (.hdr): only the -Y H +X W orientation is read, not '" +
                         std::string(line.substr(0, 40)) + "'"};
    }
    while (at < line.size() && line[at] == ' ') {
        ++at;
    }
    if (line.substr(at, 2) != "+X" || !read_side(line, at += 2, size.width) || at != line.size()) {
        return Error{ErrorCode::unsupported_format,
                     "environment (.hdr): only the -Y H +X W orientation is read, not '" +
                         std::string(line.substr(0, 40)) + "'"};
    }
    return size;
}

/// The header: the magic, the variables up to the empty line (FORMAT must be RGBE), the size.
Result<ImageSize> read_header(std::span<const std::uint8_t> bytes, std::size_t &at) {
    std::string_view line;
    if (!read_line(bytes, at, line) || (line != "#?RADIANCE" && line != "#?RGBE")) {
        return Error{ErrorCode::unsupported_format,
                     "environment: not a Radiance .hdr (it must start with #?RADIANCE)"};
    }
    for (;;) {
        if (!read_line(bytes, at, line)) {
            return malformed("the header has no end (an empty line)");
        }
        if (line.empty()) {
            break;
        }
        if (line.substr(0, 7) == "FORMAT=" && line != "FORMAT=32-bit_rle_rgbe") {
            return Error{ErrorCode::unsupported_format,
                         "environment (.hdr): only FORMAT=32-bit_rle_rgbe is read, not " +
                             std::string(line.substr(0, 40))};
        }
    }
    if (!read_line(bytes, at, line)) {
        return malformed("no resolution line");
    }
    return read_resolution(line);
}

/// One new-style run-length scanline (the 4-byte marker already read) into `rgbe`, width * 4
/// bytes, channel by channel.
Status read_rle_scanline(std::span<const std::uint8_t> bytes, std::size_t &at, int width,
                         std::uint8_t *rgbe) {
    for (int c = 0; c < 4; ++c) {
        int x = 0;
        while (x < width) {
            if (at >= bytes.size()) {
                return malformed("the file ends inside a scanline");
            }
            int count = bytes[at++];
            if (count > 128) {
                count -= 128;
                if (count > width - x) {
                    return malformed("a run goes past the end of its scanline");
                }
                if (at >= bytes.size()) {
                    return malformed("the file ends inside a scanline");
                }
                const std::uint8_t v = bytes[at++];
                for (int i = 0; i < count; ++i, ++x) {
                    rgbe[std::size_t(x) * 4 + std::size_t(c)] = v;
                }
            } else {
                if (count == 0 || count > width - x) {
                    return malformed(count == 0 ? "a run of length 0"
                                                : "a run goes past the end of its scanline");
                }
                if (bytes.size() - at < std::size_t(count)) {
                    return malformed("the file ends inside a scanline");
                }
                for (int i = 0; i < count; ++i, ++x) {
                    rgbe[std::size_t(x) * 4 + std::size_t(c)] = bytes[at++];
                }
            }
        }
    }
    return Ok{};
}

/// RGBE to linear RGB as Radiance's rgbe.c does: the mantissas times 2^(e - 136); e = 0 is black.
void rgbe_to_float(const std::uint8_t *rgbe, int width, float *rgb) {
    for (int x = 0; x < width; ++x, rgbe += 4, rgb += 3) {
        if (rgbe[3] == 0) {
            rgb[0] = rgb[1] = rgb[2] = 0;
            continue;
        }
        const float f = std::ldexp(1.0f, int(rgbe[3]) - (128 + 8));
        rgb[0] = float(rgbe[0]) * f;
        rgb[1] = float(rgbe[1]) * f;
        rgb[2] = float(rgbe[2]) * f;
    }
}

} // namespace

namespace detail {

Result<EnvironmentImage> decode_hdr(std::span<const std::uint8_t> bytes, const LoadLimits &limits) {
    std::size_t at = 0;
    auto size = read_header(bytes, at);
    if (!size) {
        return size.error();
    }
    const int width = size->width, height = size->height;
    // The floats and a scanline of RGBE, before they are allocated.
    if (auto s = check_environment_size(".hdr", width, height, std::size_t(width) * 4, limits);
        !s) {
        return s.error();
    }
    // A flat scanline holds 4 bytes a pixel and a run-length one at least 12 (its marker, then a
    // count and a value a channel), so a file too short for its declared size is refused before
    // the allocation.
    if (bytes.size() - at < std::size_t(height) * (width >= 8 ? 12 : 4)) {
        return malformed("the file ends before its " + std::to_string(height) + " scanlines");
    }
    EnvironmentImage image;
    image.width = width;
    image.height = height;
    image.rgb.resize(std::size_t(width) * std::size_t(height) * 3);
    std::vector<std::uint8_t> rgbe(std::size_t(width) * 4);
    for (int y = 0; y < height; ++y) {
        if ((y & 255) == 0) {
            if (std::chrono::steady_clock::now() > limits.image.deadline) {
                return Error{ErrorCode::render_deadline,
                             "the deadline passed decoding the environment"};
            }
            if (auto s = limits.budget.check_deadline("decoding the environment"); !s) {
                return s.error();
            }
        }
        // New-style run-length scanlines start 2, 2, then the width (high byte < 128); widths
        // outside 8..32767 are always flat.
        const bool rle = width >= 8 && width < 32768 && bytes.size() - at >= 4 && bytes[at] == 2 &&
                         bytes[at + 1] == 2 && (bytes[at + 2] & 0x80) == 0;
        if (rle) {
            if ((int(bytes[at + 2]) << 8 | bytes[at + 3]) != width) {
                return malformed("scanline " + std::to_string(y) +
                                 " declares a width other than the image's");
            }
            at += 4;
            if (auto s = read_rle_scanline(bytes, at, width, rgbe.data()); !s) {
                return s.error();
            }
        } else {
            if (bytes.size() - at < rgbe.size()) {
                return malformed("the file ends inside scanline " + std::to_string(y));
            }
            std::copy(bytes.begin() + std::ptrdiff_t(at),
                      bytes.begin() + std::ptrdiff_t(at + rgbe.size()), rgbe.begin());
            at += rgbe.size();
        }
        rgbe_to_float(rgbe.data(), width, image.rgb.data() + std::size_t(y) * width * 3);
    }
    return image;
}

} // namespace detail

} // namespace dot3
