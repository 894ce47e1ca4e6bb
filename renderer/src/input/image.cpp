// Image decoding from untrusted bytes: the format from its magic, the size from its header and
// checked against the limits before any decoder allocates, then the one decoder for that format
// (png_decoder.cpp, jpeg_decoder.cpp).

#include "dot3/image.hpp"

#include "input/image_decoders.hpp"

#include <cstring>
#include <string>

namespace dot3 {

namespace {

constexpr std::uint8_t kPngMagic[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
constexpr std::uint8_t kJpegMagic[3] = {0xff, 0xd8, 0xff};

const char *sniff(std::span<const std::uint8_t> b) {
    if (b.size() >= sizeof kPngMagic && std::memcmp(b.data(), kPngMagic, sizeof kPngMagic) == 0) {
        return "png";
    }
    if (b.size() >= sizeof kJpegMagic &&
        std::memcmp(b.data(), kJpegMagic, sizeof kJpegMagic) == 0) {
        return "jpeg";
    }
    if (b.size() >= 12 && std::memcmp(b.data(), "RIFF", 4) == 0 &&
        std::memcmp(b.data() + 8, "WEBP", 4) == 0) {
        return "webp";
    }
    return nullptr;
}

// PNG's IHDR holds width and height at fixed offsets: read them ourselves so a hostile header
// is refused before any decoder allocates for it.
bool png_header_size(std::span<const std::uint8_t> b, std::uint32_t &w, std::uint32_t &h) {
    if (b.size() < 24 || std::memcmp(b.data() + 12, "IHDR", 4) != 0) {
        return false;
    }
    const auto be32 = [&](std::size_t o) {
        return std::uint32_t(b[o]) << 24 | std::uint32_t(b[o + 1]) << 16 |
               std::uint32_t(b[o + 2]) << 8 | std::uint32_t(b[o + 3]);
    };
    w = be32(16);
    h = be32(20);
    return true;
}

// Walks a JPEG's marker segments without decoding: the frame size from the first SOFn, and the
// number of scans (SOS markers). A progressive JPEG with thousands of scans makes the decoder
// redo the whole image for each: a cheap way to burn a server's CPU, so dot3 refuses it.
constexpr int kMaxJpegScans = 64;
bool jpeg_header(std::span<const std::uint8_t> b, std::uint32_t &w, std::uint32_t &h, int &scans) {
    w = h = 0;
    scans = 0;
    std::size_t i = 2; // after SOI
    while (i + 4 <= b.size()) {
        if (b[i] != 0xff) {
            return false;
        }
        const std::uint8_t marker = b[i + 1];
        if (marker == 0xff) {
            ++i; // fill byte
            continue;
        }
        if (marker == 0xd9) {
            break; // EOI
        }
        if (marker == 0x01 || (marker >= 0xd0 && marker <= 0xd7)) {
            i += 2;
            continue;
        }
        const std::size_t length = std::size_t(b[i + 2]) << 8 | b[i + 3];
        if (length < 2 || i + 2 + length > b.size()) {
            return false;
        }
        const bool sof =
            marker >= 0xc0 && marker <= 0xcf && marker != 0xc4 && marker != 0xc8 && marker != 0xcc;
        if (sof && w == 0 && length >= 7) {
            h = std::uint32_t(b[i + 5]) << 8 | b[i + 6];
            w = std::uint32_t(b[i + 7]) << 8 | b[i + 8];
        }
        i += 2 + length;
        if (marker == 0xda) {
            ++scans;
            // Entropy-coded data runs to the next marker that is not a stuffed 0xff00 or RSTn.
            while (i + 1 < b.size() &&
                   !(b[i] == 0xff && b[i + 1] != 0x00 && !(b[i + 1] >= 0xd0 && b[i + 1] <= 0xd7))) {
                ++i;
            }
        }
    }
    return w > 0 && h > 0;
}

} // namespace

namespace detail {

Status check_image_limits(std::int64_t w, std::int64_t h, const ImageLimits &limits) {
    if (w <= 0 || h <= 0) {
        return Error{ErrorCode::malformed, "the image header gives a zero size"};
    }
    if (w > limits.max_side || h > limits.max_side || w * h > limits.max_pixels) {
        return Error{ErrorCode::too_large, "image of " + std::to_string(w) + " x " +
                                               std::to_string(h) + " is over the limit of " +
                                               std::to_string(limits.max_side) + " per side and " +
                                               std::to_string(limits.max_pixels) + " pixels"};
    }
    return Ok{};
}

void expand_to_rgba(const std::uint8_t *src, std::size_t texels, int channels, std::uint8_t *dst) {
    for (std::size_t i = 0; i < texels; ++i) {
        const std::uint8_t *s = src + i * std::size_t(channels);
        std::uint8_t *d = dst + i * 4;
        switch (channels) {
        case 1:
            d[0] = d[1] = d[2] = s[0];
            d[3] = 255;
            break;
        case 2:
            d[0] = d[1] = d[2] = s[0];
            d[3] = s[1];
            break;
        default:
            d[0] = s[0];
            d[1] = s[1];
            d[2] = s[2];
            d[3] = 255;
            break;
        }
    }
}

Status check_decode_deadline(const ImageLimits &limits) {
    if (limits.deadline != std::chrono::steady_clock::time_point::max() &&
        std::chrono::steady_clock::now() > limits.deadline) {
        return Error{ErrorCode::render_deadline,
                     "the request ran past its deadline (stopped at: decoding an image)"};
    }
    return Ok{};
}

} // namespace detail

Result<ImageSize> read_image_size(std::span<const std::uint8_t> bytes, const ImageLimits &limits) {
    const char *format = sniff(bytes);
    if (format == nullptr) {
        return Error{ErrorCode::unsupported_format, "the image is neither PNG, JPEG nor WebP"};
    }
    std::uint32_t w = 0, h = 0;
    if (std::strcmp(format, "webp") == 0) {
        return detail::read_webp_size(bytes, limits);
    }
    if (std::strcmp(format, "png") == 0) {
        if (!png_header_size(bytes, w, h)) {
            return Error{ErrorCode::malformed, "the PNG has no IHDR header"};
        }
        if (auto s = detail::check_image_limits(w, h, limits); !s) {
            return s.error();
        }
    } else {
        int scans = 0;
        if (!jpeg_header(bytes, w, h, scans)) {
            return Error{ErrorCode::malformed,
                         "the JPEG's marker segments are corrupt or it has no frame header"};
        }
        if (auto s = detail::check_image_limits(w, h, limits); !s) {
            return s.error();
        }
        if (scans > kMaxJpegScans) {
            return Error{ErrorCode::too_large, "the JPEG has " + std::to_string(scans) +
                                                   " scans, over the limit of " +
                                                   std::to_string(kMaxJpegScans)};
        }
    }
    return ImageSize{int(w), int(h)};
}

Result<Image> decode_image(std::span<const std::uint8_t> bytes, const ImageLimits &limits) {
    if (auto size = read_image_size(bytes, limits); !size) {
        return size.error();
    }
    const char *format = sniff(bytes);
    if (std::strcmp(format, "webp") == 0) {
        return detail::decode_webp(bytes, limits);
    }
    return std::strcmp(format, "png") == 0 ? detail::decode_png(bytes, limits)
                                           : detail::decode_jpeg(bytes, limits);
}

} // namespace dot3
