#include "prepare/mipmap.hpp"

#include "srgb.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace dot3::detail {

namespace {

struct SrgbTables {
    std::array<float, 256> to_linear;
    std::array<std::uint8_t, 4096> to_srgb; // indexed by linear * 4095
    SrgbTables() {
        for (int i = 0; i < 256; ++i) {
            const float c = float(i) / 255.0f;
            to_linear[std::size_t(i)] = srgb_to_linear(c);
        }
        for (int i = 0; i < 4096; ++i) {
            const float l = float(i) / 4095.0f;
            const float s = linear_to_srgb(l);
            to_srgb[std::size_t(i)] =
                std::uint8_t(std::clamp(int(std::lround(s * 255.0f)), 0, 255));
        }
    }
};

const SrgbTables &tables() {
    static const SrgbTables kTables;
    return kTables;
}

// The level below `src`; empty (width 0) once `deadline` passes, checked every 64 rows.
Image half(const Image &src, bool srgb, std::chrono::steady_clock::time_point deadline) {
    if (std::chrono::steady_clock::now() > deadline) {
        return Image{};
    }
    Image dst;
    dst.width = std::max(1, src.width / 2);
    dst.height = std::max(1, src.height / 2);
    dst.rgba.resize(std::size_t(dst.width) * dst.height * 4);
    const SrgbTables &t = tables();
    for (int y = 0; y < dst.height; ++y) {
        if (y % 64 == 0 && std::chrono::steady_clock::now() > deadline) {
            return Image{};
        }
        const int y0 = std::min(y * 2, src.height - 1), y1 = std::min(y * 2 + 1, src.height - 1);
        for (int x = 0; x < dst.width; ++x) {
            const int x0 = std::min(x * 2, src.width - 1), x1 = std::min(x * 2 + 1, src.width - 1);
            const std::uint8_t *p[4] = {src.at(x0, y0), src.at(x1, y0), src.at(x0, y1),
                                        src.at(x1, y1)};
            std::uint8_t *d = dst.rgba.data() + (std::size_t(y) * dst.width + x) * 4;
            for (int c = 0; c < 4; ++c) {
                if (srgb && c < 3) {
                    const float l = (t.to_linear[p[0][c]] + t.to_linear[p[1][c]] +
                                     t.to_linear[p[2][c]] + t.to_linear[p[3][c]]) *
                                    0.25f;
                    // l >= 0, so adding 0.5 and truncating rounds (and pins today's bytes).
                    // NOLINTNEXTLINE(bugprone-incorrect-roundings)
                    d[c] = t.to_srgb[std::size_t(l * 4095.0f + 0.5f)];
                } else {
                    d[c] = std::uint8_t((p[0][c] + p[1][c] + p[2][c] + p[3][c] + 2) / 4);
                }
            }
        }
    }
    return dst;
}

} // namespace

std::vector<Image> build_mip_chain(const Image &image, bool srgb,
                                   std::chrono::steady_clock::time_point deadline) {
    std::vector<Image> levels;
    levels.reserve(32); // at most 13 levels below 4096: src stays valid
    const Image *src = &image;
    while (src->width > 1 || src->height > 1) {
        Image next = half(*src, srgb, deadline);
        if (next.width == 0) {
            break;
        }
        levels.push_back(std::move(next));
        src = &levels.back();
    }
    return levels;
}

} // namespace dot3::detail
