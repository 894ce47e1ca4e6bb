#pragma once
// The basis math that more than one place needs, written once: the per-triangle texture
// gradients of NVIDIA's "Texture Space Bump Maps" (Sim Dietrich), face and flat normals, and the
// frame made from a normal alone. The basis methods (bases/), the keyframed morph frames and the
// kept-vertex bases (prepare/) all use these (private).

#include "dot3/budget.hpp"
#include "math.hpp"

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

namespace dot3::basis_detail {

/// The deck's plane equations, solved in closed form: with edges e1 = p1 - p0, e2 = p2 - p0 and
/// texture deltas (ds, dt), S = dP/ds = (e1 dt2 - e2 dt1) / det and T = dP/dt = (e2 ds1 - e1 ds2)
/// / det, det = ds1 dt2 - ds2 dt1 the UV determinant they share. t is the deck's bottom-up texture
/// axis, t = 1 - v for glTF's top-down v. S x T = (e1 x e2) / det, so it opposes the face normal
/// exactly when det < 0. A zero det gives S = T = 0.
struct TextureGradients {
    Vec3 s, t;
    float det;
};

/// The gradients of a triangle from its edges e1 = p1 - p0, e2 = p2 - p0 and its corners' UVs
/// (2 floats each, glTF's top-left origin).
inline TextureGradients texture_gradients(Vec3 e1, Vec3 e2, const float *uv0, const float *uv1,
                                          const float *uv2) {
    const float ds1 = uv1[0] - uv0[0], ds2 = uv2[0] - uv0[0];
    const float dt1 = uv0[1] - uv1[1], dt2 = uv0[1] - uv2[1]; // t = 1 - v
    TextureGradients g;
    g.det = ds1 * dt2 - ds2 * dt1;
    const float inv = g.det != 0 ? 1.0f / g.det : 0.0f;
    g.s = inv * (dt2 * e1 - dt1 * e2);
    g.t = inv * (ds1 * e2 - ds2 * e1);
    return g;
}

/// `n` made unit (times the reciprocal of its length), or +Z when it is zero or not finite: how
/// the bases take a vertex's NORMAL, and a face's normal from its winding's e1 x e2.
inline Vec3 unit_normal(Vec3 n) {
    const float len = length(n);
    return len > 0 && std::isfinite(len) ? (1.0f / len) * n : Vec3{0, 0, 1};
}
/// The unit normal of a face along its winding's e1 x e2 (`face`), or +Z when it has no area or
/// is not finite.
inline Vec3 unit_face_normal(Vec3 face) {
    return unit_normal(face);
}

/// Flat normals: for each corner of `indices` (3 a triangle over `positions`, 3 floats a vertex)
/// its face's unit normal, 3 floats a corner, appended to `normals`. `unit` turns a face's
/// e1 x e2 into its unit normal: unit_face_normal, or a caller's own rounding.
template <class Unit = Vec3 (*)(Vec3)>
void flat_normals(std::span<const float> positions, std::span<const std::uint32_t> indices,
                  std::vector<float> &normals, Unit unit = unit_face_normal) {
    normals.reserve(normals.size() + indices.size() * 3);
    for (std::size_t t = 0; t < indices.size() / 3; ++t) {
        const Vec3 p0 = load3(&positions[indices[t * 3] * 3]);
        const Vec3 nf = unit(cross(load3(&positions[indices[t * 3 + 1] * 3]) - p0,
                                   load3(&positions[indices[t * 3 + 2] * 3]) - p0));
        for (int c = 0; c < 3; ++c) {
            normals.push_back(nf.x);
            normals.push_back(nf.y);
            normals.push_back(nf.z);
        }
    }
}

/// The vertices a basis will have, as the budgets estimate them before any is computed, from a
/// primitive's `vertices` and triangle `corners`: one a corner without normals (flat normals are
/// made), else one and a half times the vertex count, at most one a corner (the seed method and
/// MikkTSpace split vertices only at seams, which covers real assets).
inline std::size_t estimated_basis_vertices(std::size_t vertices, std::size_t corners,
                                            bool has_normals) {
    return has_normals ? std::max(vertices, std::min(saturating_mul_add(vertices, 3) / 2, corners))
                       : corners;
}

/// An axis not close to unit n, from which a tangent is made when nothing else gives one.
inline Vec3 fallback_axis(Vec3 n) {
    return std::fabs(n.x) < 0.9f ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
}

/// A unit tangent perpendicular to unit n (fallback_axis made perpendicular to it), for vertices
/// with no valid contribution.
Vec3 fallback_tangent(Vec3 n);

/// Gram-Schmidt: the part of t perpendicular to unit n, normalized; false if nothing is left.
bool orthonormalize(Vec3 t, Vec3 n, Vec3 &out);

} // namespace dot3::basis_detail
