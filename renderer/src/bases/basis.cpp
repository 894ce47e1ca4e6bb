// Texture-space bases: validation, per-triangle facts and NVIDIA's seed method.
// NVIDIA, Sim Dietrich, "Texture Space Bump Maps" (the paper; the equations cited below are its).

#include "dot3/basis.hpp"

#include "bases/basis_internal.hpp"
#include "bases/huge_buffer.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace dot3 {

namespace basis_detail {

Vec3 fallback_tangent(Vec3 n) {
    Vec3 t;
    if (!orthonormalize(fallback_axis(n), n, t)) {
        t = {1, 0, 0};
    }
    return t;
}

bool orthonormalize(Vec3 t, Vec3 n, Vec3 &out) {
    const Vec3 p = t - dot(n, t) * n;
    const float len = length(p);
    if (!(len > 1e-20f) || !std::isfinite(len)) {
        return false;
    }
    out = (1.0f / len) * p;
    return true;
}

} // namespace basis_detail

using namespace basis_detail;

namespace {

constexpr float kDegenerateRatio = 1e-6f;

// acos to within 7e-5 radians (0.004 degrees): Abramowitz & Stegun 4.4.45. Lint reads the angle
// between S and T of every triangle; libm's acosf was a third of the seed method's time.
inline float approx_acos(float x) {
    const float ax = std::fabs(x);
    const float r = std::sqrt(1.0f - ax) *
                    (1.5707288f + ax * (-0.2121144f + ax * (0.0742610f - 0.0187293f * ax)));
    return x >= 0 ? r : 3.14159265358979f - r;
}

} // namespace

Status basis_detail::check_input(const BasisInput &in) {
    if (in.positions.size() % 3 != 0 || in.indices.size() % 3 != 0) {
        return Error{ErrorCode::invalid_argument,
                     "positions must hold 3 floats a vertex and indices 3 a triangle"};
    }
    const std::size_t n = in.positions.size() / 3;
    if (in.uvs.empty()) {
        return Error{ErrorCode::unusable, "uv_missing: texture-space bases need UVs"};
    }
    if (in.uvs.size() != n * 2) {
        return Error{ErrorCode::invalid_argument,
                     "uvs must hold 2 floats for each of the " + std::to_string(n) + " vertices"};
    }
    if (!in.normals.empty() && in.normals.size() != n * 3) {
        return Error{ErrorCode::invalid_argument, "normals must hold 3 floats for each of the " +
                                                      std::to_string(n) + " vertices"};
    }
    for (std::size_t i = 0; i < in.indices.size(); ++i) {
        if (in.indices[i] >= n) {
            return Error{ErrorCode::unusable, "index_out_of_range: indices[" + std::to_string(i) +
                                                  "] = " + std::to_string(in.indices[i]) +
                                                  " but there are " + std::to_string(n) +
                                                  " vertices"};
        }
    }
    return Ok{};
}

void basis_detail::make_unit_normals(Prepared &m, int threads) {
    const std::size_t n = m.vertex_count();
    m.normals.resize(n * 3);
    parallel_for(n, threads, [&](std::size_t begin, std::size_t end) {
        for (std::size_t v = begin; v < end; ++v) {
            const Vec3 nv = unit_normal(load3(&m.given_normals[v * 3]));
            m.normals[v * 3] = nv.x;
            m.normals[v * 3 + 1] = nv.y;
            m.normals[v * 3 + 2] = nv.z;
        }
    });
}

namespace {

// With `unit_normals` false, given normals are left for the method to make unit when it needs
// them (MikkTSpace, whose passes read them as given, makes its output's last).
Status prepare(const BasisInput &in, int threads, bool unit_normals, Prepared &m) {
    if (auto s = check_input(in); !s) {
        return s;
    }
    if (!in.normals.empty()) {
        m.positions = in.positions;
        m.uvs = in.uvs;
        m.indices = in.indices;
        m.given_normals = in.normals;
        if (!unit_normals) {
            return Ok{};
        }
        make_unit_normals(m, threads);
        return Ok{};
    }
    // No normals: flat normals from the geometry, so every corner is its own vertex (glTF spec:
    // any provided tangents are then ignored, which compute_basis never reads anyway).
    m.flat = true;
    const std::size_t corners = in.indices.size();
    m.own_positions.resize(corners * 3);
    m.own_uvs.resize(corners * 2);
    m.own_indices.resize(corners);
    m.source_vertex.resize(corners);
    for (std::size_t c = 0; c < corners; ++c) {
        const std::uint32_t v = in.indices[c];
        std::copy_n(&in.positions[v * 3], 3, &m.own_positions[c * 3]);
        std::copy_n(&in.uvs[v * 2], 2, &m.own_uvs[c * 2]);
        m.own_indices[c] = std::uint32_t(c);
        m.source_vertex[c] = v;
    }
    flat_normals(in.positions, in.indices, m.normals);
    m.positions = m.own_positions;
    m.uvs = m.own_uvs;
    m.indices = m.own_indices;
    return Ok{};
}

// The texture gradients (basis_math.hpp) with the face they lie on: the handedness is sign(det),
// against the face oriented by the normals.
struct Gradients : TextureGradients {
    Vec3 face; // e1 x e2, oriented toward the reference normal
};

inline Gradients gradients(Vec3 p0, Vec3 p1, Vec3 p2, const float *uv0, const float *uv1,
                           const float *uv2, const Vec3 *reference) {
    const Vec3 e1 = p1 - p0, e2 = p2 - p0;
    Gradients g{texture_gradients(e1, e2, uv0, uv1, uv2), cross(e1, e2)};
    if (reference != nullptr && dot(g.face, *reference) < 0) {
        // The winding runs against the normals: the face normal is the normals' side, and
        // S x T = (e1 x e2) / det opposes it exactly when det > 0.
        g.face = -g.face;
        g.det = -g.det;
    }
    return g;
}

// The facts of one triangle; with `lint` false only the degeneracy flags and the handedness
// (what the bases need), not the stretch and skew only lint reads.
inline void fill_facts(const Gradients &g, Vec3 p0, Vec3 p1, Vec3 p2, const float *uv0,
                       const float *uv1, const float *uv2, bool lint, TriangleFacts &f) {
    const Vec3 e1 = p1 - p0, e2 = p2 - p0, e3 = p2 - p1;
    const float area2 = length(g.face);
    const float longest = std::max({dot(e1, e1), dot(e2, e2), dot(e3, e3)});
    f.geometric_area = 0.5f * area2;
    f.geometry_degenerate = !(area2 > kDegenerateRatio * longest) || !std::isfinite(area2);
    const float du1 = uv1[0] - uv0[0], dv1 = uv1[1] - uv0[1];
    const float du2 = uv2[0] - uv0[0], dv2 = uv2[1] - uv0[1];
    const float du3 = uv2[0] - uv1[0], dv3 = uv2[1] - uv1[1];
    const float uv_longest =
        std::max({du1 * du1 + dv1 * dv1, du2 * du2 + dv2 * dv2, du3 * du3 + dv3 * dv3});
    f.uv_area = 0.5f * std::fabs(g.det);
    f.uv_degenerate = !(std::fabs(g.det) > kDegenerateRatio * uv_longest) || !std::isfinite(g.det);
    if (f.geometry_degenerate || f.uv_degenerate || !finite(g.s) || !finite(g.t)) {
        f.handedness = 0;
        f.stretch = 0;
        f.skew_degrees = 0;
        return;
    }
    f.handedness = g.det > 0 ? 1 : -1;
    if (!lint) {
        return;
    }
    const float ls = length(g.s), lt = length(g.t);
    f.stretch = ls / lt;
    const float c = std::clamp(dot(g.s, g.t) / (ls * lt), -1.0f, 1.0f);
    f.skew_degrees = approx_acos(c) * (180.0f / 3.14159265358979f);
}

// Triangle t of the prepared mesh: its gradients, and its facts into f (all of them when `lint`).
Gradients triangle_gradients(const Prepared &m, std::size_t t, bool lint, TriangleFacts &f) {
    const float *pos = m.positions.data();
    const float *uv = m.uvs.data();
    const float *nrm = m.normals.data();
    const std::uint32_t i0 = m.indices[t * 3], i1 = m.indices[t * 3 + 1], i2 = m.indices[t * 3 + 2];
    const Vec3 p0 = load3(pos + i0 * 3), p1 = load3(pos + i1 * 3), p2 = load3(pos + i2 * 3);
    const Vec3 reference = load3(nrm + i0 * 3) + load3(nrm + i1 * 3) + load3(nrm + i2 * 3);
    const Gradients g = gradients(p0, p1, p2, uv + i0 * 2, uv + i1 * 2, uv + i2 * 2, &reference);
    fill_facts(g, p0, p1, p2, uv + i0 * 2, uv + i1 * 2, uv + i2 * 2, lint, f);
    return g;
}

// Seed method: per vertex, sum S and T over the faces that share it, split by handedness so a
// mirror seam does not cancel them (the deck's sum would), normalize; the tangent is the summed
// S made perpendicular to the vertex normal, w the handedness of the vertex's side.
//
// Memory: per triangle only S and the handedness are kept (T only for the anisotropic rescale),
// scratch that is written before it is read is never zeroed, and the sums of S accumulate in the
// output tangents' xyz, which the last pass turns into the tangents in place. The sums are added
// in triangle and corner order on one thread, so the result is the same for any thread count.
void seed(Prepared &m, const BasisOptions &options, Basis &out) {
    const std::size_t nv = m.vertex_count();
    const std::size_t nt = m.indices.size() / 3;
    const float *nrm = m.normals.data();
    const std::uint32_t *idx = m.indices.data();
    const bool lint = options.triangle_facts;
    const bool anisotropic = options.anisotropic;

    ScratchVector<float> face_s(nt * 3), face_t(anisotropic ? nt * 3 : 0);
    ScratchVector<std::int8_t> handedness(nt);
    parallel_for(nt, options.threads, [&](std::size_t begin, std::size_t end) {
        for (std::size_t t = begin; t < end; ++t) {
            TriangleFacts local;
            TriangleFacts &f = lint ? out.triangles[t] : local;
            const Gradients g = triangle_gradients(m, t, lint, f);
            face_s[t * 3] = g.s.x;
            face_s[t * 3 + 1] = g.s.y;
            face_s[t * 3 + 2] = g.s.z;
            if (anisotropic) {
                face_t[t * 3] = g.t.x;
                face_t[t * 3 + 1] = g.t.y;
                face_t[t * 3 + 2] = g.t.z;
            }
            handedness[t] = f.handedness;
        }
    });
    std::vector<std::uint8_t> sides(nv, 0); // bit 0: a +1 face uses it, bit 1: a -1 face does
    for (std::size_t t = 0; t < nt; ++t) {
        const std::uint8_t bit = handedness[t] > 0 ? 1 : handedness[t] < 0 ? 2 : 0;
        sides[idx[t * 3]] |= bit;
        sides[idx[t * 3 + 1]] |= bit;
        sides[idx[t * 3 + 2]] |= bit;
    }
    // Vertices used from both sides get a second copy for their mirrored faces.
    const std::size_t mirrored = std::size_t(std::count(sides.begin(), sides.end(), 3));
    std::vector<std::uint32_t> mirrored_copy(mirrored > 0 ? nv : 0);
    const std::size_t total = nv + mirrored;
    out.source_vertex.resize(total);
    for (std::size_t v = 0, next = nv; v < nv; ++v) {
        out.source_vertex[v] = std::uint32_t(v);
        if (sides[v] == 3) {
            mirrored_copy[v] = std::uint32_t(next);
            out.source_vertex[next++] = std::uint32_t(v);
        }
    }
    // Zeroed: the sums of S (xyz of each tangent) start at 0.
    out.tangents.assign(total * 4, 0.0f);
    std::vector<std::uint32_t> counts(anisotropic ? total : 0, 0);
    if (anisotropic) {
        out.magnitudes.assign(total * 2, 0.0f);
    }
    // Without a split every corner keeps its vertex: the caller may already hold these indices.
    const bool copy_indices = !options.indices_only_when_split || mirrored > 0 || m.flat;
    if (copy_indices) {
        out.indices.assign(m.indices.begin(), m.indices.end());
    }
    for (std::size_t t = 0; t < nt; ++t) {
        // NOLINTNEXTLINE(bugprone-signed-char-misuse): handedness is -1, 0 or +1, signed on purpose
        const int h = handedness[t];
        if (h == 0) {
            continue; // degenerate: contributes nothing
        }
        const Vec3 s = load3(&face_s[t * 3]);
        const float ls = anisotropic ? length(s) : 0,
                    lt = anisotropic ? length(load3(&face_t[t * 3])) : 0;
        for (int c = 0; c < 3; ++c) {
            const std::uint32_t v = idx[t * 3 + c];
            const std::uint32_t o = (h < 0 && sides[v] == 3) ? mirrored_copy[v] : v;
            if (copy_indices) {
                out.indices[t * 3 + c] = o;
            }
            float *sum = &out.tangents[std::size_t(o) * 4];
            sum[0] += s.x;
            sum[1] += s.y;
            sum[2] += s.z;
            if (anisotropic) {
                out.magnitudes[std::size_t(o) * 2] += ls;
                out.magnitudes[std::size_t(o) * 2 + 1] += lt;
                ++counts[o];
            }
        }
    }
    // A vertex no face contributed to: a copy always has one (its mirrored faces); an input
    // vertex has one exactly when a non-degenerate face uses it (whichever side its faces are).
    const auto contributed = [&](std::size_t o) { return o >= nv || sides[o] != 0; };
    const bool own_normals = total != nv; // else the output's normals are the prepared ones
    if (own_normals) {
        out.normals.resize(total * 3);
    }
    out.fallback.resize(total);
    // Each output vertex's frame from its sum alone.
    parallel_for(total, options.threads, [&](std::size_t begin, std::size_t end) {
        for (std::size_t o = begin; o < end; ++o) {
            const std::uint32_t v = out.source_vertex[o];
            const float w = (o >= nv || sides[v] == 2) ? -1.0f : 1.0f;
            const Vec3 n = load3(nrm + v * 3);
            float *frame = &out.tangents[o * 4];
            Vec3 tangent;
            out.fallback[o] = 0;
            if (!contributed(o) || !orthonormalize(load3(frame), n, tangent)) {
                tangent = fallback_tangent(n);
                out.fallback[o] = 1;
            }
            if (own_normals) {
                out.normals[o * 3] = n.x;
                out.normals[o * 3 + 1] = n.y;
                out.normals[o * 3 + 2] = n.z;
            }
            frame[0] = tangent.x;
            frame[1] = tangent.y;
            frame[2] = tangent.z;
            frame[3] = w;
            if (anisotropic) {
                const std::uint32_t count = counts[o];
                const float k = count > 0 ? 1.0f / float(count) : 0.0f;
                float *mag = &out.magnitudes[o * 2];
                mag[0] = count > 0 ? mag[0] * k : 1.0f;
                mag[1] = count > 0 ? mag[1] * k : 1.0f;
            }
        }
    });
    if (!own_normals) {
        out.normals = std::move(m.normals);
    }
    out.fallback_vertices = std::size_t(std::count(out.fallback.begin(), out.fallback.end(), 1));
    out.split_vertices = total - nv;
}

} // namespace

TriangleFacts triangle_facts(const float *p0, const float *p1, const float *p2, const float *uv0,
                             const float *uv1, const float *uv2, const float *reference_normal) {
    const Vec3 a = load3(p0), b = load3(p1), c = load3(p2);
    Vec3 ref;
    if (reference_normal != nullptr) {
        ref = load3(reference_normal);
    }
    const Gradients g =
        gradients(a, b, c, uv0, uv1, uv2, reference_normal != nullptr ? &ref : nullptr);
    TriangleFacts f;
    fill_facts(g, a, b, c, uv0, uv1, uv2, true, f);
    return f;
}

Result<Basis> compute_basis(const BasisInput &input, const BasisOptions &options) {
    Prepared m;
    const bool unit_normals = options.method == BasisMethod::seed || options.triangle_facts;
    if (auto s = prepare(input, options.threads, unit_normals, m); !s) {
        return s.error();
    }
    Basis out;
    out.flat_normals = m.flat;
    if (options.triangle_facts) {
        out.triangles.resize(m.indices.size() / 3);
    }
    if (options.method == BasisMethod::seed) {
        seed(m, options, out);
    } else {
        if (options.triangle_facts) {
            parallel_for(out.triangles.size(), options.threads,
                         [&](std::size_t begin, std::size_t end) {
                             for (std::size_t t = begin; t < end; ++t) {
                                 triangle_gradients(m, t, true, out.triangles[t]);
                             }
                         });
        }
        mikktspace(m, options, out);
    }
    if (m.flat) {
        // Map the expanded corners back to the caller's vertices.
        for (auto &v : out.source_vertex) {
            v = m.source_vertex[v];
        }
    }
    return out;
}

} // namespace dot3
