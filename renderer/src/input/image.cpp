// Image decoding from untrusted bytes: the format from its magic, the size from its header and
// checked against the limits before any decoder allocates, then OpenImageIO with the reader named.

#include "dot3/image.hpp"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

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

Status check_limits(std::int64_t w, std::int64_t h, const ImageLimits &limits) {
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

// Grey, grey + alpha or RGB texels as RGBA.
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

} // namespace

Result<ImageSize> read_image_size(std::span<const std::uint8_t> bytes, const ImageLimits &limits) {
    const char *format = sniff(bytes);
    if (format == nullptr) {
        return Error{ErrorCode::unsupported_format, "the image is neither PNG nor JPEG"};
    }
    std::uint32_t w = 0, h = 0;
    if (std::strcmp(format, "png") == 0) {
        if (!png_header_size(bytes, w, h)) {
            return Error{ErrorCode::malformed, "the PNG has no IHDR header"};
        }
        if (auto s = check_limits(w, h, limits); !s) {
            return s.error();
        }
    } else {
        int scans = 0;
        if (!jpeg_header(bytes, w, h, scans)) {
            return Error{ErrorCode::malformed,
                         "the JPEG's marker segments are corrupt or it has no frame header"};
        }
        if (auto s = check_limits(w, h, limits); !s) {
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
    const char *format = sniff(bytes);
    if (auto size = read_image_size(bytes, limits); !size) {
        return size.error();
    }
    OIIO::Filesystem::IOMemReader proxy(bytes.data(), bytes.size());
    // The reader is named explicitly: never let OpenImageIO try every reader on untrusted bytes.
    auto reader = OIIO::ImageInput::create(format, false, nullptr, &proxy);
    if (!reader) {
        return Error{ErrorCode::internal, std::string("OpenImageIO has no ") + format + " reader"};
    }
    OIIO::ImageSpec opened, config;
    // Keep colour and alpha as stored: OpenImageIO would otherwise premultiply (associate) alpha,
    // changing every texel whose alpha is below 1 (decals with alpha, maps with a mask in alpha).
    config.attribute("oiio:UnassociatedAlpha", 1);
    if (!reader->set_ioproxy(&proxy) ||
        !reader->open(std::string("in.") + format, opened, config)) {
        return Error{ErrorCode::malformed,
                     std::string("the ") + format + " image is corrupt: " + reader->geterror()};
    }
    const OIIO::ImageSpec &spec = reader->spec();
    if (auto s = check_limits(spec.width, spec.height, limits); !s) {
        return s.error();
    }
    const int channels = spec.nchannels;
    if (channels < 1 || channels > 4 || spec.depth != 1) {
        return Error{ErrorCode::unsupported_format,
                     "images must be grey, grey + alpha, RGB or RGBA, not " +
                         std::to_string(channels) + " channels"};
    }
    Image image;
    image.width = spec.width;
    image.height = spec.height;
    const std::size_t n = std::size_t(spec.width) * spec.height;
    image.rgba.resize(n * 4);
    // In bands of rows, so that a deadline stops a large decode within a few milliseconds. RGBA
    // decodes in place; fewer channels decode a band into a buffer of their own and expand.
    constexpr int kBand = 256;
    const std::size_t row_bytes = std::size_t(spec.width) * std::size_t(channels);
    std::vector<std::uint8_t> band(channels == 4 ? 0 : row_bytes * kBand);
    for (int y = spec.y; y < spec.y + spec.height; y += kBand) {
        if (limits.deadline != std::chrono::steady_clock::time_point::max() &&
            std::chrono::steady_clock::now() > limits.deadline) {
            return Error{ErrorCode::render_deadline,
                         "the request ran past its deadline (stopped at: decoding an image)"};
        }
        const int end = std::min(y + kBand, spec.y + spec.height);
        std::uint8_t *rgba =
            image.rgba.data() + std::size_t(y - spec.y) * std::size_t(spec.width) * 4;
        if (!reader->read_scanlines(0, 0, y, end, 0, 0, channels, OIIO::TypeDesc::UINT8,
                                    channels == 4 ? rgba : band.data())) {
            return Error{ErrorCode::malformed,
                         std::string("the ") + format + " image is corrupt: " + reader->geterror()};
        }
        if (channels != 4) {
            expand_to_rgba(band.data(), std::size_t(end - y) * std::size_t(spec.width), channels,
                           rgba);
        }
    }
    reader->close();
    return image;
}

} // namespace dot3
