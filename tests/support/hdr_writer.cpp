// A Radiance .hdr writer for tests (hdr_writer.hpp).

#include "hdr_writer.hpp"

#include "meshes.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace dot3::test {

std::vector<std::uint8_t> rgbe_of(float r, float g, float b) {
    const float m = std::max({r, g, b});
    if (m < 1e-32f) {
        return {0, 0, 0, 0};
    }
    int e = 0;
    const float f = std::frexp(m, &e) * 256.0f / m;
    return {std::uint8_t(r * f), std::uint8_t(g * f), std::uint8_t(b * f), std::uint8_t(e + 128)};
}

namespace {

// One channel of a scanline as runs (of 3 or more equal bytes) and literals.
void encode_channel(const std::vector<std::uint8_t> &v, std::vector<std::uint8_t> &out) {
    std::size_t i = 0;
    while (i < v.size()) {
        std::size_t j = i;
        while (j < v.size() && v[j] == v[i] && j - i < 127) {
            ++j;
        }
        if (j - i >= 3) {
            out.push_back(std::uint8_t(128 + (j - i)));
            out.push_back(v[i]);
            i = j;
            continue;
        }
        std::size_t k = i;
        while (k < v.size() && k - i < 128 &&
               !(k + 2 < v.size() && v[k] == v[k + 1] && v[k] == v[k + 2])) {
            ++k;
        }
        out.push_back(std::uint8_t(k - i));
        out.insert(out.end(), v.begin() + std::ptrdiff_t(i), v.begin() + std::ptrdiff_t(k));
        i = k;
    }
}

} // namespace

std::vector<std::uint8_t> write_hdr(int width, int height, const std::vector<std::uint8_t> &rgbe,
                                    bool rle) {
    const std::string header = "#?RADIANCE\n# a dot3 test\nFORMAT=32-bit_rle_rgbe\n\n-Y " +
                               std::to_string(height) + " +X " + std::to_string(width) + "\n";
    std::vector<std::uint8_t> out(header.begin(), header.end());
    for (int y = 0; y < height; ++y) {
        const auto row = rgbe.begin() + std::ptrdiff_t(std::size_t(y) * width * 4);
        if (!rle) {
            out.insert(out.end(), row, row + std::ptrdiff_t(width) * 4);
            continue;
        }
        out.insert(out.end(), {2, 2, std::uint8_t(width >> 8), std::uint8_t(width & 255)});
        for (int c = 0; c < 4; ++c) {
            std::vector<std::uint8_t> channel(static_cast<std::size_t>(width));
            for (int x = 0; x < width; ++x) {
                channel[std::size_t(x)] = row[std::ptrdiff_t(x) * 4 + c];
            }
            encode_channel(channel, out);
        }
    }
    return out;
}

std::vector<std::uint8_t> two_tone_hdr(int width, const float top[3], const float bottom[3]) {
    const int height = width / 2;
    std::vector<std::uint8_t> rgbe;
    for (int y = 0; y < height; ++y) {
        const float *c = y < height / 2 ? top : bottom;
        const auto px = rgbe_of(c[0], c[1], c[2]);
        for (int x = 0; x < width; ++x) {
            rgbe.insert(rgbe.end(), px.begin(), px.end());
        }
    }
    return write_hdr(width, height, rgbe, true);
}

std::string mirror_sphere_document() {
    const auto m = sphere(48, 24);
    using nlohmann::json;
    return json{
        {"mesh", {{"positions", m.positions}, {"normals", m.normals}, {"indices", m.indices}}},
        {"shading", "pbr"},
        {"tone_mapping", "none"},
        {"lights", json::array()},
        {"camera", {{"pitch", 0}}},
        {"material", {{"base_color", {1, 1, 1}}, {"metallic", 1}, {"roughness", 0}}},
        {"output", {{"width", 64}, {"height", 64}}}}
        .dump();
}

} // namespace dot3::test
