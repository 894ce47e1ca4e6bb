#include "input/normal_fallback.hpp"

#include "math.hpp"

#include <cmath>

namespace dot3 {

namespace {

bool invalid(const float *n) {
    const Vec3 v = load3(n);
    return !finite(v) || dot(v, v) == 0;
}

} // namespace

bool has_invalid_normal(std::span<const float> normals) {
    for (std::size_t v = 0; v + 2 < normals.size(); v += 3) {
        if (invalid(&normals[v])) {
            return true;
        }
    }
    return false;
}

std::vector<std::uint32_t> replace_invalid_normals(std::span<const float> positions,
                                                   std::span<const std::uint32_t> indices,
                                                   std::span<float> normals) {
    std::vector<std::uint32_t> replaced;
    const std::size_t n = normals.size() / 3;
    for (std::size_t v = 0; v < n; ++v) {
        if (invalid(&normals[v * 3])) {
            replaced.push_back(std::uint32_t(v));
        }
    }
    if (replaced.empty()) {
        return replaced;
    }
    // Area weighting: the face normal's length is twice the triangle's area, so the plain sum of
    // cross products weighs each face by its area.
    std::vector<Vec3> sum(n);
    std::vector<bool> wanted(n, false);
    for (const std::uint32_t v : replaced) {
        wanted[v] = true;
    }
    for (std::size_t t = 0; t + 2 < indices.size(); t += 3) {
        const std::size_t a = indices[t], b = indices[t + 1], c = indices[t + 2];
        if (!wanted[a] && !wanted[b] && !wanted[c]) {
            continue;
        }
        const Vec3 p0 = load3(&positions[a * 3]);
        const Vec3 face = cross(load3(&positions[b * 3]) - p0, load3(&positions[c * 3]) - p0);
        for (const std::size_t v : {a, b, c}) {
            if (wanted[v]) {
                sum[v] += face;
            }
        }
    }
    for (const std::uint32_t v : replaced) {
        const float l = length(sum[v]);
        const Vec3 u = l > 0 && std::isfinite(l) ? (1 / l) * sum[v] : Vec3{0, 0, 1};
        normals[std::size_t(v) * 3] = u.x;
        normals[std::size_t(v) * 3 + 1] = u.y;
        normals[std::size_t(v) * 3 + 2] = u.z;
    }
    return replaced;
}

std::string invalid_normals_note(const std::string &where, std::size_t replaced) {
    return where + ": " + std::to_string(replaced) +
           (replaced == 1 ? " NORMAL is" : " NORMALs are") +
           " of zero length or not finite; each takes the area-weighted normal of its triangles";
}

} // namespace dot3
