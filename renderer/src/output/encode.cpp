// encode_image: the one place a render becomes PNG, JPEG or WebP bytes (dot3d's answer, the
// CLI's file), and the choices around it: the format an Accept header or a file name asks for.

#include "dot3/encode.hpp"

#include "dot3/render.hpp"
#include "output/encoders.hpp"
#include "srgb.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <string>

namespace dot3 {

namespace {

constexpr int kQualityDefault[] = {0, 90, 80}; // indexed by ImageFormat
constexpr std::string_view kMediaTypes[] = {"image/png", "image/jpeg", "image/webp"};
constexpr std::string_view kExtensions[] = {".png", ".jpg", ".webp"};
static_assert(std::size(kImageFormatNames) == std::size_t(ImageFormat::webp) + 1);

std::uint8_t linear_to_srgb8(float linear) {
    const float c = std::clamp(linear, 0.0f, 1.0f);
    return std::uint8_t(std::lround(detail::linear_to_srgb(c) * 255));
}

// The image over an opaque matte, as JPEG needs it: RGB = colour + (1 - alpha) * matte, the
// colour being premultiplied (render()'s read-back), in 8-bit integers rounded to nearest.
std::vector<std::uint8_t> composite_rgb(const Image &image,
                                        const std::array<float, 4> &background) {
    std::uint8_t matte[3] = {255, 255, 255}; // a transparent background: white
    if (background[3] > 0) {
        for (int c = 0; c < 3; ++c) {
            matte[c] = linear_to_srgb8(background[std::size_t(c)]);
        }
    }
    const std::size_t pixels = std::size_t(image.width) * image.height;
    std::vector<std::uint8_t> rgb(pixels * 3);
    for (std::size_t p = 0; p < pixels; ++p) {
        const std::uint8_t *t = image.rgba.data() + p * 4;
        const unsigned under = 255u - t[3];
        for (std::size_t c = 0; c < 3; ++c) {
            rgb[p * 3 + c] = std::uint8_t(std::min(255u, t[c] + (under * matte[c] + 127) / 255));
        }
    }
    return rgb;
}

// Straight alpha, as WebP stores it: the same integer division encode_png uses.
Image unpremultiplied(const Image &image) {
    Image out = image;
    for (std::size_t p = 0; p < out.rgba.size(); p += 4) {
        const unsigned alpha = out.rgba[p + 3];
        if (alpha != 0 && alpha != 255) {
            for (std::size_t c = 0; c < 3; ++c) {
                out.rgba[p + c] = std::uint8_t(std::min(255u, out.rgba[p + c] * 255u / alpha));
            }
        }
    }
    return out;
}

std::string lower(std::string_view s) {
    std::string out(s);
    std::transform(out.begin(), out.end(), out.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    return out;
}

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) {
        s.remove_prefix(1);
    }
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) {
        s.remove_suffix(1);
    }
    return s;
}

// One media range of an Accept header: its type, how specific it is (2 type/subtype, 1 type/*,
// 0 */*) and its q-value (1 when not given); nothing when it cannot be parsed.
struct MediaRange {
    std::string type;
    int specificity = 0;
    double q = 1;
};

std::optional<MediaRange> parse_range(std::string_view item) {
    MediaRange r;
    const auto semicolon = item.find(';');
    r.type = lower(trim(item.substr(0, semicolon)));
    const auto slash = r.type.find('/');
    if (slash == std::string::npos || slash == 0 || slash + 1 == r.type.size()) {
        return std::nullopt;
    }
    r.specificity = r.type == "*/*" ? 0 : r.type.substr(slash) == "/*" ? 1 : 2;
    std::string_view params = semicolon == std::string_view::npos ? "" : item.substr(semicolon);
    while (!params.empty()) {
        params.remove_prefix(1); // the ';'
        const auto next = params.find(';');
        const std::string_view param = trim(params.substr(0, next));
        params = next == std::string_view::npos ? "" : params.substr(next);
        if (param.size() > 2 && (param[0] == 'q' || param[0] == 'Q') && param[1] == '=') {
            const std::string_view v = param.substr(2);
            double q = 0;
            const auto [ptr, ec] = std::from_chars(v.data(), v.data() + v.size(), q);
            if (ec != std::errc() || ptr != v.data() + v.size() || !(q >= 0 && q <= 1)) {
                return std::nullopt;
            }
            r.q = q;
        }
    }
    return r;
}

// Whether `range` matches the media type `type` ("image/png").
bool matches(const MediaRange &range, std::string_view type) {
    if (range.specificity == 0) {
        return true;
    }
    if (range.specificity == 1) {
        return type.substr(0, type.find('/')) == range.type.substr(0, range.type.find('/'));
    }
    return range.type == type;
}

} // namespace

int default_quality(ImageFormat format) {
    return kQualityDefault[std::size_t(format)];
}

std::string_view media_type(ImageFormat format) {
    return kMediaTypes[std::size_t(format)];
}

std::string_view file_extension(ImageFormat format) {
    return kExtensions[std::size_t(format)];
}

std::optional<ImageFormat> format_of_path(std::string_view path) {
    const auto dot = path.rfind('.');
    if (dot == std::string_view::npos || path.find('/', dot) != std::string_view::npos) {
        return std::nullopt;
    }
    const std::string ext = lower(path.substr(dot));
    if (ext == ".png") {
        return ImageFormat::png;
    }
    if (ext == ".jpg" || ext == ".jpeg") {
        return ImageFormat::jpeg;
    }
    if (ext == ".webp") {
        return ImageFormat::webp;
    }
    return std::nullopt;
}

std::optional<ImageFormat> sniff_format(std::span<const std::uint8_t> b) {
    constexpr std::uint8_t kPng[] = {0x89, 'P', 'N', 'G', 0x0d, 0x0a, 0x1a, 0x0a};
    if (b.size() >= 8 && std::equal(std::begin(kPng), std::end(kPng), b.begin())) {
        return ImageFormat::png;
    }
    if (b.size() >= 3 && b[0] == 0xff && b[1] == 0xd8 && b[2] == 0xff) {
        return ImageFormat::jpeg;
    }
    if (b.size() >= 12 && std::string_view(reinterpret_cast<const char *>(b.data()), 4) == "RIFF" &&
        std::string_view(reinterpret_cast<const char *>(b.data()) + 8, 4) == "WEBP") {
        return ImageFormat::webp;
    }
    return std::nullopt;
}

AcceptChoice negotiate_format(std::string_view accept) {
    std::vector<MediaRange> ranges;
    for (std::size_t start = 0; start <= accept.size();) {
        std::size_t end = accept.find(',', start);
        if (end == std::string_view::npos) {
            end = accept.size();
        }
        if (auto r = parse_range(accept.substr(start, end - start))) {
            ranges.push_back(std::move(*r));
        }
        start = end + 1;
    }
    AcceptChoice choice;
    if (ranges.empty()) {
        return choice;
    }
    // Each format's q from the most specific matching range (RFC 9110, 12.5.1).
    constexpr ImageFormat kOrder[] = {ImageFormat::png, ImageFormat::webp, ImageFormat::jpeg};
    double best_q = 0;
    int best_specificity = -1;
    bool png_allowed = false;
    for (const ImageFormat f : kOrder) {
        const MediaRange *match = nullptr;
        for (const MediaRange &r : ranges) {
            if (matches(r, media_type(f)) &&
                (match == nullptr || r.specificity > match->specificity)) {
                match = &r;
            }
        }
        if (match == nullptr || match->q <= 0) {
            continue;
        }
        png_allowed = png_allowed || f == ImageFormat::png;
        const bool exact = match->specificity == 2;
        if (match->q > best_q || (match->q == best_q && exact && best_specificity < 2)) {
            best_q = match->q;
            best_specificity = match->specificity;
            choice.format = f;
        }
    }
    if (!choice.format) {
        choice.acceptable = false;
    } else if (best_specificity < 2 && png_allowed) {
        choice.format.reset(); // only wildcards choose: the request's own format (or PNG) stands
    }
    return choice;
}

Result<EncodeOptions> encode_options(const RenderOptions &options,
                                     std::optional<ImageFormat> fallback) {
    EncodeOptions e;
    e.format = options.format.value_or(fallback.value_or(ImageFormat::png));
    e.quality = options.quality;
    e.bit_depth = options.bit_depth;
    e.background = options.background;
    if (e.bit_depth == 16 && e.format != ImageFormat::png) {
        return Error{ErrorCode::invalid_argument,
                     "bit_depth 16 needs format png, not " +
                         std::string(kImageFormatNames[std::size_t(e.format)])};
    }
    return e;
}

Result<std::vector<std::uint8_t>> encode_image(const Image &image, const EncodeOptions &o) {
    if (image.width <= 0 || image.height <= 0 ||
        image.rgba.size() != std::size_t(image.width) * image.height * 4) {
        return Error{ErrorCode::invalid_argument,
                     "encode_image: image size and pixel data disagree"};
    }
    if (o.quality < 0 || o.quality > 100) {
        return Error{ErrorCode::invalid_argument, "quality must be from 1 to 100"};
    }
    if (o.bit_depth != 8 && o.bit_depth != 16) {
        return Error{ErrorCode::invalid_argument, "bit_depth must be 8 or 16"};
    }
    if (o.bit_depth == 16 && o.format != ImageFormat::png) {
        return Error{ErrorCode::invalid_argument, "bit_depth 16 needs format png"};
    }
    const int quality = o.quality == 0 ? default_quality(o.format) : o.quality;
    switch (o.format) {
    case ImageFormat::png:
        return o.bit_depth == 16 ? detail::encode_png16(image) : encode_png(image);
    case ImageFormat::jpeg:
        return detail::encode_jpeg(composite_rgb(image, o.background), image.width, image.height,
                                   quality);
    case ImageFormat::webp:
        if (image.width > detail::kWebpMaxSide || image.height > detail::kWebpMaxSide) {
            return Error{ErrorCode::invalid_argument, "WebP stores at most " +
                                                          std::to_string(detail::kWebpMaxSide) +
                                                          " pixels a side"};
        }
        return detail::encode_webp(unpremultiplied(image), quality);
    }
    return Error{ErrorCode::internal, "unknown format"};
}

Result<std::vector<std::uint8_t>> encode_animation(const std::vector<Image> &frames,
                                                   const EncodeOptions &o, int fps) {
    if (frames.empty()) {
        return Error{ErrorCode::invalid_argument, "an animation needs at least one frame"};
    }
    for (const Image &f : frames) {
        if (f.width != frames[0].width || f.height != frames[0].height ||
            f.rgba.size() != std::size_t(f.width) * std::size_t(f.height) * 4 || f.width <= 0 ||
            f.height <= 0) {
            return Error{ErrorCode::invalid_argument,
                         "encode_animation: frames must all have one size and their pixels"};
        }
    }
    if (fps < 1 || fps > 1000) {
        return Error{ErrorCode::invalid_argument, "fps must be from 1 to 1000"};
    }
    if (o.quality < 0 || o.quality > 100) {
        return Error{ErrorCode::invalid_argument, "quality must be from 1 to 100"};
    }
    if (o.bit_depth != 8) {
        return Error{ErrorCode::invalid_argument, "an animation has 8 bits a channel"};
    }
    switch (o.format) {
    case ImageFormat::png: return detail::encode_apng(frames, fps);
    case ImageFormat::webp: {
        if (frames[0].width > detail::kWebpMaxSide || frames[0].height > detail::kWebpMaxSide) {
            return Error{ErrorCode::invalid_argument, "WebP stores at most " +
                                                          std::to_string(detail::kWebpMaxSide) +
                                                          " pixels a side"};
        }
        std::vector<Image> straight;
        straight.reserve(frames.size());
        for (const Image &f : frames) {
            straight.push_back(unpremultiplied(f));
        }
        return detail::encode_animated_webp(
            straight, o.quality == 0 ? default_quality(o.format) : o.quality, fps);
    }
    case ImageFormat::jpeg: break;
    }
    return Error{ErrorCode::invalid_argument, "jpeg cannot hold an animation (format webp or png)"};
}

} // namespace dot3
