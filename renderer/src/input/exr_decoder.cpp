// The OpenEXR decoder for user environments (dot3/render.hpp, decode_environment;
// environment_decoder.cpp sends it the files that start with OpenEXR's magic number), through
// Debian's OpenEXR 3.1. The input is an untrusted request body, so:
// - OpenEXR reads it from memory (MemoryStream below), never from a file;
// - the header's attributes are walked by hand first, each one's size checked against the bytes
//   left, so OpenEXR's header reader never allocates more than the input holds;
// - the header then gives the dataWindow, the channels and the tiling, and what OpenEXR will
//   allocate for them (line or tile buffers, the offset table) is checked with the floats against
//   the image limits and the request's budget before OpenEXR opens the image;
// - every exception OpenEXR throws is caught here and becomes a malformed (or too_large) result.
// Multi-part and deep files are refused before OpenEXR reads anything past the version field.

#include "input/environment_decoders.hpp"
#include "input/image_decoders.hpp"

#include "dot3/budget.hpp"

#include <Iex.h>
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfInputFile.h>
#include <ImfPartType.h>
#include <ImfTileDescription.h>
#include <ImfVersion.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <exception>
#include <limits>
#include <new>
#include <string>

namespace dot3 {

namespace {

Error malformed(const std::string &what) {
    return Error{ErrorCode::malformed, "environment (.exr): " + what};
}

Error unsupported(const std::string &what) {
    return Error{ErrorCode::unsupported_format, "environment (.exr): " + what};
}

/// The request body as an OpenEXR input stream: reads past the end throw Iex::InputExc as
/// OpenEXR's own file stream does, and the bytes are handed out in place (memory-mapped), never
/// copied.
class MemoryStream final : public Imf::IStream {
  public:
    explicit MemoryStream(std::span<const std::uint8_t> bytes)
        : Imf::IStream("environment"), bytes_(bytes) {}

    bool isMemoryMapped() const override { return true; }

    bool read(char c[], int n) override {
        std::memcpy(c, take(n), std::size_t(n));
        return at_ < bytes_.size();
    }

    char *readMemoryMapped(int n) override {
        // OpenEXR only reads through the pointer (Imf::IStream's contract for mapped streams).
        return const_cast<char *>(take(n));
    }

    std::uint64_t tellg() override { return at_; }

    void seekg(std::uint64_t pos) override {
        if (pos > bytes_.size()) {
            throw Iex::InputExc("seek past the end of the file");
        }
        at_ = std::size_t(pos);
    }

  private:
    const char *take(int n) {
        if (n < 0 || std::size_t(n) > bytes_.size() - at_) {
            throw Iex::InputExc("the file ends early");
        }
        const char *p = reinterpret_cast<const char *>(bytes_.data()) + at_;
        at_ += std::size_t(n);
        return p;
    }

    std::span<const std::uint8_t> bytes_;
    std::size_t at_ = 0;
};

/// The version field (the 4 bytes after the magic number): version 2, single-part, no deep
/// data; the caller has seen the magic number.
Status check_version(std::span<const std::uint8_t> bytes) {
    if (bytes.size() < 8) {
        return malformed("the file ends inside its version field");
    }
    const int version =
        int(bytes[4]) | int(bytes[5]) << 8 | int(bytes[6]) << 16 | int(bytes[7]) << 24;
    if (Imf::getVersion(version) != 2 || !Imf::supportsFlags(Imf::getFlags(version))) {
        return unsupported("only version 2 of the format is read (the version field is " +
                           std::to_string(version) + ")");
    }
    if (Imf::isMultiPart(version)) {
        return unsupported("multi-part files are not read: send a single-part RGB(A) image");
    }
    if (Imf::isNonImage(version)) {
        return unsupported("deep images are not read: send a flat RGB(A) image");
    }
    return Ok{};
}

/// Walks the header's attributes (a name, a type name, a 4-byte size and that many bytes, up to
/// an empty name) without allocating, so that no attribute declares more bytes than the file has
/// left before OpenEXR's reader allocates them. Names are at most 255 bytes with long names, 31
/// without.
Status check_attribute_sizes(std::span<const std::uint8_t> bytes) {
    std::size_t at = 8;
    const auto read_name = [&](std::size_t &length) {
        const std::size_t start = at;
        while (at < bytes.size() && bytes[at] != 0) {
            if (at - start >= 255) {
                return false;
            }
            ++at;
        }
        if (at >= bytes.size()) {
            return false;
        }
        length = at - start;
        ++at; // the terminator
        return true;
    };
    for (int count = 0;; ++count) {
        std::size_t length = 0;
        if (!read_name(length)) {
            return malformed("the header ends inside an attribute name");
        }
        if (length == 0) {
            return Ok{};
        }
        if (count >= 4096) {
            return malformed("the header has over 4096 attributes");
        }
        if (!read_name(length) || length == 0) {
            return malformed("the header ends inside an attribute type");
        }
        if (bytes.size() - at < 4) {
            return malformed("the header ends inside an attribute size");
        }
        const std::uint32_t size = std::uint32_t(bytes[at]) | std::uint32_t(bytes[at + 1]) << 8 |
                                   std::uint32_t(bytes[at + 2]) << 16 |
                                   std::uint32_t(bytes[at + 3]) << 24;
        at += 4;
        if (size > bytes.size() - at) {
            return malformed("an attribute declares " + std::to_string(size) +
                             " bytes, more than the file has left");
        }
        at += size;
    }
}

/// What OpenEXR 3.1's InputFile allocates besides the floats for this header, from the header
/// alone (an upper bound): the offset table, a chunk's line buffers (compressed and not: 256
/// lines, the most any compression groups, of every channel in the file), or for tiled files a
/// tile's buffers and InputFile's cache of a row of tiles for the three channels read.
std::size_t working_bytes(const Imf::Header &header, std::size_t width, std::size_t height) {
    std::size_t pixel_bytes = 0;
    for (auto c = header.channels().begin(); c != header.channels().end(); ++c) {
        pixel_bytes = saturating_mul_add(1, pixel_bytes, c.channel().type == Imf::HALF ? 2 : 4);
    }
    std::size_t bytes = saturating_mul_add(height, 16); // bytesPerLine and friends
    if (!header.hasTileDescription()) {
        const std::size_t chunk = saturating_mul_add(width * 256, pixel_bytes);
        return saturating_mul_add(2, chunk, saturating_mul_add(height, 8, bytes));
    }
    const Imf::TileDescription &tiles = header.tileDescription();
    const std::size_t tx = std::max<std::size_t>(tiles.xSize, 1);
    const std::size_t ty = std::max<std::size_t>(tiles.ySize, 1);
    // Level 0's tiles; a mipmap's levels add at most as many again and a ripmap's three times as
    // many, plus a rounding tile a row and column of each level.
    const std::size_t level0 = ((width + tx - 1) / tx) * ((height + ty - 1) / ty);
    const std::size_t levels_factor =
        tiles.mode == Imf::ONE_LEVEL ? 1 : (tiles.mode == Imf::MIPMAP_LEVELS ? 2 : 4);
    const std::size_t offsets =
        saturating_mul_add(saturating_mul_add(level0, levels_factor, 64 * (width + height)), 8);
    const std::size_t tile = saturating_mul_add(saturating_mul_add(tx, ty), pixel_bytes);
    const std::size_t tile_row = saturating_mul_add(saturating_mul_add(ty, width), 3 * 4);
    return saturating_mul_add(2, tile, saturating_mul_add(1, offsets, tile_row + bytes));
}

/// The header's checks: R, G and B present, none subsampled, a flat image; then the size.
Result<ImageSize> check_header(const Imf::Header &header, const LoadLimits &limits) {
    if (header.hasType() && Imf::isDeepData(header.type())) {
        return unsupported("deep images are not read: send a flat RGB(A) image");
    }
    for (const char *name : {"R", "G", "B"}) {
        const Imf::Channel *channel = header.channels().findChannel(name);
        if (channel == nullptr) {
            return unsupported(std::string("an environment needs R, G and B channels; channel ") +
                               name + " is missing");
        }
        if (channel->xSampling != 1 || channel->ySampling != 1) {
            return unsupported(std::string("channel ") + name +
                               " is subsampled; only full-resolution channels are read");
        }
    }
    const Imath::Box2i &window = header.dataWindow();
    const std::int64_t width = std::int64_t(window.max.x) - window.min.x + 1;
    const std::int64_t height = std::int64_t(window.max.y) - window.min.y + 1;
    if (width < 1 || height < 1) {
        return malformed("the dataWindow is empty");
    }
    if (auto s = detail::check_environment_size(
            ".exr", width, height, working_bytes(header, std::size_t(width), std::size_t(height)),
            limits);
        !s) {
        return s.error();
    }
    return ImageSize{int(width), int(height)};
}

/// A decoded value as radiance: negatives and NaN (which OpenEXR can hold, light cannot) read
/// as 0, +infinity as the largest float.
float radiance(float v) {
    if (!(v > 0)) {
        return 0;
    }
    return std::min(v, std::numeric_limits<float>::max());
}

/// The image under the header's checks, read a band of rows at a time with the deadline checked
/// between bands. OpenEXR converts half and unsigned channels to float.
Result<EnvironmentImage> read_pixels(MemoryStream &stream, const LoadLimits &limits) {
    stream.seekg(0);
    Imf::InputFile file(stream, 0); // 0: no worker threads; the request has its own
    if (!file.isComplete()) {
        // isComplete: the offset table names chunks outside the file (a truncated file).
        return malformed("the file is cut short: its offset table names chunks past its end");
    }
    const Imath::Box2i window = file.header().dataWindow();
    EnvironmentImage image;
    image.width = window.max.x - window.min.x + 1;
    image.height = window.max.y - window.min.y + 1;
    image.rgb.resize(std::size_t(image.width) * std::size_t(image.height) * 3);
    const std::size_t pixel = 3 * sizeof(float);
    const std::size_t row = pixel * std::size_t(image.width);
    Imf::FrameBuffer frame;
    char *base = reinterpret_cast<char *>(image.rgb.data());
    frame.insert("R", Imf::Slice::Make(Imf::FLOAT, base, window, pixel, row));
    frame.insert("G", Imf::Slice::Make(Imf::FLOAT, base + sizeof(float), window, pixel, row));
    frame.insert("B", Imf::Slice::Make(Imf::FLOAT, base + 2 * sizeof(float), window, pixel, row));
    file.setFrameBuffer(frame);
    for (int y = window.min.y; y <= window.max.y; y += detail::kDecodeBand) {
        if (auto s = detail::check_decode_deadline(limits.image); !s) {
            return s.error();
        }
        if (auto s = limits.budget.check_deadline("decoding the environment"); !s) {
            return s.error();
        }
        file.readPixels(y, int(std::min<std::int64_t>(std::int64_t(y) + detail::kDecodeBand - 1,
                                                      window.max.y)));
    }
    for (float &v : image.rgb) {
        v = radiance(v);
    }
    return image;
}

} // namespace

namespace detail {

Result<EnvironmentImage> decode_exr(std::span<const std::uint8_t> bytes, const LoadLimits &limits) {
    if (auto s = check_version(bytes); !s) {
        return s.error();
    }
    if (auto s = check_attribute_sizes(bytes); !s) {
        return s.error();
    }
    // OpenEXR reports broken files by throwing: nothing it throws leaves this function.
    try {
        MemoryStream stream(bytes);
        stream.seekg(8); // past the magic number and the version field, checked above
        Imf::Header header;
        int version =
            int(bytes[4]) | int(bytes[5]) << 8 | int(bytes[6]) << 16 | int(bytes[7]) << 24;
        header.readFrom(stream, version);
        // The size first: OpenEXR's own check calls a window wider than INT_MAX invalid.
        if (auto size = check_header(header, limits); !size) {
            return size.error();
        }
        header.sanityCheck(header.hasTileDescription());
        return read_pixels(stream, limits);
    } catch (const std::bad_alloc &) {
        return Error{ErrorCode::too_large, "environment (.exr): out of memory decoding it"};
    } catch (const std::exception &e) {
        return malformed(std::string(e.what()).substr(0, 200));
    } catch (...) {
        return malformed("OpenEXR refused the file");
    }
}

} // namespace detail

} // namespace dot3
