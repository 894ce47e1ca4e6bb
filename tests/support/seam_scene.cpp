#include "seam_scene.hpp"

#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

namespace dot3::test {

dot3::Scene seam_scene(std::array<float, 3> left, std::array<float, 3> right,
                       bool provided_tangents) {
    dot3::Scene s;
    dot3::Primitive p;
    std::vector<float> uv;
    for (int side = 0; side < 2; ++side) {
        const float x0 = side == 0 ? -1.0f : 0.0f, u0 = side == 0 ? 0.0f : 0.6f;
        for (auto [x, y] : {std::pair{0.0f, -1.0f}, {1.0f, -1.0f}, {1.0f, 1.0f}, {0.0f, 1.0f}}) {
            p.positions.insert(p.positions.end(), {x0 + x, y, 0});
            p.normals.insert(p.normals.end(), {0, 0, 1});
            if (provided_tangents) {
                p.tangents.insert(p.tangents.end(), {1, 0, 0, 1});
            }
            uv.insert(uv.end(), {u0 + x * 0.4f, (1 - y) / 2});
        }
        const std::uint32_t b = std::uint32_t(side * 4);
        p.indices.insert(p.indices.end(), {b, b + 1, b + 2, b, b + 2, b + 3});
    }
    p.uvs = {uv};
    p.material = 0;
    s.primitives.push_back(p);
    dot3::Material mat;
    mat.normal_texture.texture = 0;
    s.materials.push_back(mat);
    dot3::Texture t;
    t.image.width = t.image.height = 32;
    for (int y = 0; y < 32; ++y) {
        for (int x = 0; x < 32; ++x) {
            const auto &n = x < 16 ? left : right;
            for (float c : n) {
                t.image.rgba.push_back(std::uint8_t(std::lround((c * 0.5f + 0.5f) * 255)));
            }
            t.image.rgba.push_back(255);
        }
    }
    s.textures.push_back(t);
    return s;
}

} // namespace dot3::test
