// The preview page's built-in sample scenes: scene documents dot3d generates itself (parametric
// meshes, procedural normal maps as PNG data: URIs), each showing something the method cares
// about. Built once, on first use.

#include "samples.hpp"

#include "dot3/image.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <functional>
#include <mutex>

namespace dot3::server {

namespace {

using nlohmann::json;
constexpr float kPi = 3.14159265358979f;

std::string base64(const std::vector<std::uint8_t> &in) {
    static const char *table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((in.size() + 2) / 3 * 4);
    for (std::size_t i = 0; i < in.size(); i += 3) {
        const std::uint32_t n = std::uint32_t(in[i]) << 16 |
                                (i + 1 < in.size() ? std::uint32_t(in[i + 1]) << 8 : 0u) |
                                (i + 2 < in.size() ? std::uint32_t(in[i + 2]) : 0u);
        out += table[(n >> 18) & 63];
        out += table[(n >> 12) & 63];
        out += i + 1 < in.size() ? table[(n >> 6) & 63] : '=';
        out += i + 2 < in.size() ? table[n & 63] : '=';
    }
    return out;
}

// A tangent-space normal map from a height field h(u, v) over the unit square, as a PNG data: URI.
// glTF's bitangent points toward decreasing v, so the map's green is +dh/dv.
std::string normal_map(int size, const std::function<float(float, float)> &height, float strength) {
    Image image;
    image.width = image.height = size;
    image.rgba.resize(std::size_t(size) * std::size_t(size) * 4);
    const float e = 1.0f / float(size);
    for (int y = 0; y < size; ++y) {
        for (int x = 0; x < size; ++x) {
            const float u = (float(x) + 0.5f) * e, v = (float(y) + 0.5f) * e;
            const float du = (height(u + e, v) - height(u - e, v)) / (2 * e),
                        dv = (height(u, v + e) - height(u, v - e)) / (2 * e);
            float n[3] = {-du * strength, dv * strength, 1};
            const float l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            std::uint8_t *p =
                &image.rgba[(std::size_t(y) * std::size_t(size) + std::size_t(x)) * 4];
            for (int k = 0; k < 3; ++k) {
                p[k] = std::uint8_t(std::lround((n[k] / l * 0.5f + 0.5f) * 255));
            }
            p[3] = 255;
        }
    }
    return "data:image/png;base64," + base64(encode_png(image).value());
}

struct Mesh {
    std::vector<float> positions, normals, uvs;
    std::vector<std::uint32_t> indices;
};

// A (columns x rows) grid of quads over a parametric surface: at (s, t) in [0,1]^2, position,
// normal and UV.
Mesh surface(int columns, int rows,
             const std::function<void(float s, float t, float *p, float *n, float *uv)> &at) {
    Mesh m;
    for (int r = 0; r <= rows; ++r) {
        for (int c = 0; c <= columns; ++c) {
            float p[3], n[3], uv[2];
            at(float(c) / float(columns), float(r) / float(rows), p, n, uv);
            m.positions.insert(m.positions.end(), p, p + 3);
            m.normals.insert(m.normals.end(), n, n + 3);
            m.uvs.insert(m.uvs.end(), uv, uv + 2);
        }
    }
    const auto vertex = [&](int c, int r) { return std::uint32_t(r * (columns + 1) + c); };
    for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < columns; ++c) {
            // Counter-clockwise seen from the side the normals face.
            m.indices.insert(m.indices.end(),
                             {vertex(c, r), vertex(c, r + 1), vertex(c + 1, r + 1), vertex(c, r),
                              vertex(c + 1, r + 1), vertex(c + 1, r)});
        }
    }
    return m;
}

json document(const Mesh &m, const std::string &normal, const json &material) {
    return {{"mesh",
             {{"positions", m.positions},
              {"normals", m.normals},
              {"uvs", m.uvs},
              {"indices", m.indices}}},
            {"textures", {{"normal", normal}}},
            {"material", material},
            {"output", {{"width", 256}, {"height", 256}}}};
}

std::vector<Sample> build() {
    std::vector<Sample> out;
    {
        // A sphere (u around from +Z toward +X, v down from the top) with round bumps.
        Mesh m = surface(64, 32, [](float s, float t, float *p, float *n, float *uv) {
            const float a = 2 * kPi * s, phi = kPi * t;
            n[0] = std::sin(phi) * std::sin(a), n[1] = std::cos(phi),
            n[2] = std::sin(phi) * std::cos(a);
            for (int k = 0; k < 3; ++k)
                p[k] = n[k];
            uv[0] = s, uv[1] = t;
        });
        const auto bumps = [](float u, float v) {
            return 0.5f *
                   std::pow(std::fabs(std::sin(2 * kPi * 8 * u) * std::sin(2 * kPi * 4 * v)), 0.7f);
        };
        out.push_back(
            {"bumpy-sphere", "Bumpy sphere",
             "a UV sphere with round bumps: the light moves the highlights across the bumps",
             document(m, normal_map(256, bumps, 0.12f),
                      {{"base_color", {0.8, 0.45, 0.2}},
                       {"specular", {0.4, 0.4, 0.4}},
                       {"shininess", 48}})
                 .dump()});
    }
    {
        // A square whose left half mirrors the texture (u = |x|), tiled: handedness and lint show
        // the mirror seam; one zero-area triangle for geometry_degenerate.
        Mesh m = surface(8, 8, [](float s, float t, float *p, float *n, float *uv) {
            const float x = 2 * s - 1, y = 1 - 2 * t;
            p[0] = x, p[1] = y, p[2] = 0;
            n[0] = 0, n[1] = 0, n[2] = 1;
            uv[0] = std::fabs(x), uv[1] = t;
        });
        m.indices.insert(m.indices.end(), {0, 1, 1});
        const auto tiles = [](float u, float v) {
            const float fu = std::fmod(u * 4, 1.0f), fv = std::fmod(v * 4, 1.0f);
            const float edge = std::min({fu, 1 - fu, fv, 1 - fv});
            return std::min(edge * 6, 1.0f) * 0.2f;
        };
        out.push_back({"mirrored-tiles", "Mirrored tiles",
                       "a quad whose left half mirrors its UVs (w = -1) and a degenerate triangle: "
                       "see the lint list",
                       document(m, normal_map(256, tiles, 0.5f),
                                {{"base_color", {0.55, 0.6, 0.65}},
                                 {"specular", {0.3, 0.3, 0.3}},
                                 {"shininess", 32}})
                           .dump()});
    }
    {
        // A torus whose texture is stretched about 5x around the ring: uv_stretched in the lint
        // list.
        Mesh m = surface(96, 32, [](float s, float t, float *p, float *n, float *uv) {
            const float a = 2 * kPi * s, b = -2 * kPi * t, ring = 1,
                        tube = 0.38f; // b decreasing: CCW outside
            n[0] = std::cos(b) * std::sin(a), n[1] = std::sin(b), n[2] = std::cos(b) * std::cos(a);
            p[0] = (ring + tube * std::cos(b)) * std::sin(a), p[1] = tube * std::sin(b),
            p[2] = (ring + tube * std::cos(b)) * std::cos(a);
            uv[0] = s, uv[1] = t * 2;
        });
        const auto dots = [](float u, float v) {
            const float fu = std::fmod(u * 12, 1.0f) - 0.5f, fv = std::fmod(v * 12, 1.0f) - 0.5f;
            return std::max(0.0f, 0.16f - (fu * fu + fv * fv)) * 2;
        };
        out.push_back({"stretched-torus", "Stretched torus",
                       "a torus whose texture is stretched around the ring (|S|/|T| about 5): "
                       "uv_stretched in the lint list",
                       document(m, normal_map(256, dots, 1.0f),
                                {{"base_color", {0.3, 0.55, 0.35}},
                                 {"specular", {0.5, 0.5, 0.5}},
                                 {"shininess", 64}})
                           .dump()});
    }
    return out;
}

} // namespace

const std::vector<Sample> &samples() {
    static std::once_flag once;
    static std::vector<Sample> all;
    std::call_once(once, [] { all = build(); });
    return all;
}

} // namespace dot3::server
