// Animated output (encode_animation, dot3/encode.hpp): animated WebP through libwebp's
// WebPAnimEncoder (libwebpmux), and APNG written here around encode_png's streams: libpng 1.6 on
// Debian has no APNG support, and an APNG is a PNG whose first frame is the IDAT stream, each
// later frame the same compressed rows in fdAT chunks (a sequence number before them), every
// frame announced by an fcTL chunk (https://wiki.mozilla.org/APNG_Specification).

#include "output/encoders.hpp"

#include "dot3/image.hpp"

#include <webp/encode.h>
#include <webp/mux.h>
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <string>

namespace dot3::detail {

namespace {

Error webp_failed(const std::string &what) {
    return Error{ErrorCode::internal, "animated WebP encoding failed: " + what};
}

// The encoder and its output, released however encoding ended.
struct AnimEncoder {
    WebPAnimEncoder *encoder = nullptr;
    WebPData data{};
    AnimEncoder() { WebPDataInit(&data); }
    AnimEncoder(const AnimEncoder &) = delete;
    AnimEncoder &operator=(const AnimEncoder &) = delete;
    ~AnimEncoder() {
        WebPAnimEncoderDelete(encoder);
        WebPDataClear(&data);
    }
};

struct Picture {
    WebPPicture picture{};
    Picture() { WebPPictureInit(&picture); }
    Picture(const Picture &) = delete;
    Picture &operator=(const Picture &) = delete;
    ~Picture() { WebPPictureFree(&picture); }
};

int timestamp_ms(std::size_t frame, int fps) {
    return int(std::lround(double(frame) * 1000.0 / double(fps)));
}

void put32(std::vector<std::uint8_t> &out, std::uint32_t v) {
    for (int shift = 24; shift >= 0; shift -= 8) {
        out.push_back(std::uint8_t(v >> shift));
    }
}

std::uint32_t get32(const std::uint8_t *p) {
    return std::uint32_t(p[0]) << 24 | std::uint32_t(p[1]) << 16 | std::uint32_t(p[2]) << 8 |
           std::uint32_t(p[3]);
}

// Appends a chunk: length, type, data, CRC of type and data.
void chunk(std::vector<std::uint8_t> &out, const char *type,
           const std::vector<std::uint8_t> &data) {
    put32(out, std::uint32_t(data.size()));
    const std::size_t start = out.size();
    out.insert(out.end(), type, type + 4);
    out.insert(out.end(), data.begin(), data.end());
    const auto crc = crc32(0L, out.data() + start, uInt(out.size() - start));
    put32(out, std::uint32_t(crc));
}

// A PNG's chunks in order: type and data.
struct Chunk {
    std::string type;
    std::vector<std::uint8_t> data;
};

Result<std::vector<Chunk>> chunks_of(const std::vector<std::uint8_t> &png) {
    std::vector<Chunk> out;
    std::size_t at = 8; // the signature
    while (at + 12 <= png.size()) {
        const std::size_t length = get32(png.data() + at);
        if (at + 12 + length > png.size()) {
            break;
        }
        out.push_back({std::string(reinterpret_cast<const char *>(png.data() + at + 4), 4),
                       std::vector<std::uint8_t>(png.begin() + std::ptrdiff_t(at + 8),
                                                 png.begin() + std::ptrdiff_t(at + 8 + length))});
        at += 12 + length;
    }
    if (out.empty() || out.front().type != "IHDR" || out.back().type != "IEND") {
        return Error{ErrorCode::internal, "APNG: encode_png's stream is not a whole PNG"};
    }
    return out;
}

} // namespace

Result<std::vector<std::uint8_t>> encode_animated_webp(const std::vector<Image> &straight,
                                                       int quality, int fps) {
    auto made = webp_config(quality); // encode_webp's settings
    if (!made) {
        return made.error();
    }
    const WebPConfig &config = *made;
    WebPAnimEncoderOptions options;
    if (!WebPAnimEncoderOptionsInit(&options)) {
        return webp_failed("libwebpmux's version does not match its header");
    }
    options.anim_params.loop_count = 0; // forever
    options.anim_params.bgcolor = 0;    // transparent
    options.allow_mixed = 0;
    options.minimize_size = 0;
    AnimEncoder anim;
    const int width = straight.front().width, height = straight.front().height;
    anim.encoder = WebPAnimEncoderNew(width, height, &options);
    if (anim.encoder == nullptr) {
        return webp_failed("out of memory");
    }
    for (std::size_t i = 0; i < straight.size(); ++i) {
        Picture p;
        p.picture.use_argb = 1;
        p.picture.width = width;
        p.picture.height = height;
        if (!WebPPictureImportRGBA(&p.picture, straight[i].rgba.data(), width * 4)) {
            return webp_failed("out of memory");
        }
        if (!WebPAnimEncoderAdd(anim.encoder, &p.picture, timestamp_ms(i, fps), &config)) {
            return webp_failed(std::string("frame ") + std::to_string(i) + ": " +
                               WebPAnimEncoderGetError(anim.encoder));
        }
    }
    // The last frame's end.
    if (!WebPAnimEncoderAdd(anim.encoder, nullptr, timestamp_ms(straight.size(), fps), nullptr) ||
        !WebPAnimEncoderAssemble(anim.encoder, &anim.data)) {
        return webp_failed(WebPAnimEncoderGetError(anim.encoder));
    }
    return std::vector<std::uint8_t>(anim.data.bytes, anim.data.bytes + anim.data.size);
}

Result<std::vector<std::uint8_t>> encode_apng(const std::vector<Image> &frames, int fps) {
    std::vector<std::uint8_t> out = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
    std::uint32_t sequence = 0;
    const auto frame_control = [&](const Image &f) {
        std::vector<std::uint8_t> fc;
        put32(fc, sequence++);
        put32(fc, std::uint32_t(f.width));
        put32(fc, std::uint32_t(f.height));
        put32(fc, 0); // x offset
        put32(fc, 0); // y offset
        fc.push_back(0);
        fc.push_back(1); // delay numerator: 1 / fps seconds
        fc.push_back(std::uint8_t(fps >> 8));
        fc.push_back(std::uint8_t(fps & 0xFF));
        fc.push_back(0); // dispose: none (the next frame replaces it whole)
        fc.push_back(0); // blend: source (its pixels, alpha included, as they are)
        chunk(out, "fcTL", fc);
    };
    for (std::size_t i = 0; i < frames.size(); ++i) {
        auto png = encode_png(frames[i]);
        if (!png) {
            return png.error();
        }
        auto parts = chunks_of(*png);
        if (!parts) {
            return parts.error();
        }
        bool controlled = false;
        for (const Chunk &c : *parts) {
            if (i == 0) {
                if (c.type == "IEND") {
                    continue;
                }
                if (c.type == "IDAT" && !controlled) {
                    frame_control(frames[i]);
                    controlled = true;
                }
                chunk(out, c.type.c_str(), c.data);
                if (c.type == "IHDR") {
                    std::vector<std::uint8_t> ac;
                    put32(ac, std::uint32_t(frames.size()));
                    put32(ac, 0); // plays: forever
                    chunk(out, "acTL", ac);
                }
            } else if (c.type == "IDAT") {
                if (!controlled) {
                    frame_control(frames[i]);
                    controlled = true;
                }
                std::vector<std::uint8_t> fd;
                put32(fd, sequence++);
                fd.insert(fd.end(), c.data.begin(), c.data.end());
                chunk(out, "fdAT", fd);
            }
        }
    }
    chunk(out, "IEND", {});
    return out;
}

} // namespace dot3::detail
