// WebP encoding through libwebp's advanced API (WebPEncode with a WebPMemoryWriter), so that
// lossless output can keep every value exact (config.exact) and every setting is stated here.

#include "output/encoders.hpp"

#include <webp/encode.h>

#include <string>

namespace dot3::detail {

namespace {

// A picture and its memory writer, released however encoding ended.
struct WebpPicture {
    WebPPicture picture{};
    WebPMemoryWriter writer{};
    WebpPicture() {
        WebPPictureInit(&picture);
        WebPMemoryWriterInit(&writer);
    }
    WebpPicture(const WebpPicture &) = delete;
    WebpPicture &operator=(const WebpPicture &) = delete;
    ~WebpPicture() {
        WebPPictureFree(&picture);
        WebPMemoryWriterClear(&writer);
    }
};

Error webp_failed(const char *what) {
    return Error{ErrorCode::internal, std::string("WebP encoding failed: ") + what};
}

} // namespace

Result<WebPConfig> webp_config(int quality) {
    WebPConfig config;
    if (!WebPConfigInit(&config)) {
        return webp_failed("libwebp's version does not match its header");
    }
    if (quality >= 100) {
        // Lossless: quality is then the effort (75 is libwebp's default), exact keeps the colour
        // under alpha 0 instead of letting the encoder change it.
        config.lossless = 1;
        config.exact = 1;
        config.quality = 75;
    } else {
        config.quality = float(quality);
    }
    config.method = 4; // libwebp's default speed/size trade-off, stated so it cannot drift
    config.thread_level = 0;
    if (!WebPValidateConfig(&config)) {
        return webp_failed("invalid configuration");
    }
    return config;
}

Result<std::vector<std::uint8_t>> encode_webp(const Image &straight, int quality) {
    auto made = webp_config(quality);
    if (!made) {
        return made.error();
    }
    const WebPConfig &config = *made;
    WebpPicture p;
    p.picture.use_argb = 1;
    p.picture.width = straight.width;
    p.picture.height = straight.height;
    if (!WebPPictureImportRGBA(&p.picture, straight.rgba.data(), straight.width * 4)) {
        return webp_failed("out of memory");
    }
    p.picture.writer = WebPMemoryWrite;
    p.picture.custom_ptr = &p.writer;
    if (!WebPEncode(&config, &p.picture)) {
        return webp_failed(("error " + std::to_string(int(p.picture.error_code))).c_str());
    }
    return std::vector<std::uint8_t>(p.writer.mem, p.writer.mem + p.writer.size);
}

} // namespace dot3::detail
