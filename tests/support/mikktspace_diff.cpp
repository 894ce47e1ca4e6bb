#include "mikktspace_diff.hpp"

#include "dot3/basis.hpp"
#include "dot3/scene.hpp"

#include "gltf_builder.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>

namespace dot3::test {

namespace {

// Angle in degrees between two directions, as atan2(|a x b|, a . b) in double: acos of a float dot
// product near 1 cannot resolve angles below about 0.02 degrees.
double degrees_between(const float *a, const float *b) {
    const double ax = a[0], ay = a[1], az = a[2];
    const double bx = b[0], by = b[1], bz = b[2];
    const double cx = ay * bz - az * by, cy = az * bx - ax * bz, cz = ax * by - ay * bx;
    return std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz) * 180.0 /
           M_PI;
}

// The reference's default tangent (1,0,0), w -1: it computed nothing for the corner.
bool is_default(const float *t) {
    return t[0] == 1 && t[1] == 0 && t[2] == 0 && t[3] == -1;
}

// The default, or a zero or non-finite vector: no direction to compare with.
bool no_tangent(const float *t) {
    const double len2 = double(t[0]) * t[0] + double(t[1]) * t[1] + double(t[2]) * t[2];
    return is_default(t) || !(len2 > 0) || !std::isfinite(len2);
}

// The mesh with only the listed triangles (in the order given) and the vertices they use, which
// keep their relative order.
TestMesh keep_triangles(const TestMesh &m, const std::vector<std::uint32_t> &triangles) {
    std::vector<std::uint32_t> remap(m.vertex_count(), UINT32_MAX);
    for (std::uint32_t t : triangles) {
        for (int c = 0; c < 3; ++c) {
            remap[m.indices[t * 3 + std::size_t(c)]] = 0;
        }
    }
    TestMesh out;
    for (std::size_t v = 0; v < m.vertex_count(); ++v) {
        if (remap[v] == 0) {
            remap[v] = std::uint32_t(out.vertex_count());
            out.positions.insert(out.positions.end(), &m.positions[v * 3], &m.positions[v * 3 + 3]);
            out.normals.insert(out.normals.end(), &m.normals[v * 3], &m.normals[v * 3 + 3]);
            out.uvs.insert(out.uvs.end(), &m.uvs[v * 2], &m.uvs[v * 2 + 2]);
        }
    }
    for (std::uint32_t t : triangles) {
        for (int c = 0; c < 3; ++c) {
            out.indices.push_back(remap[m.indices[t * 3 + std::size_t(c)]]);
        }
    }
    return out;
}

// Triangles with a corner at one of the positions (MikkTSpace welds by value, so a position, not
// an index, is what ties triangles together).
std::vector<std::uint32_t> triangles_touching(const TestMesh &m,
                                              const std::set<std::array<float, 3>> &positions) {
    std::vector<std::uint32_t> out;
    for (std::size_t t = 0; t < m.triangle_count(); ++t) {
        for (int c = 0; c < 3; ++c) {
            const float *p = &m.positions[m.indices[t * 3 + std::size_t(c)] * 3];
            if (positions.count({p[0], p[1], p[2]}) != 0) {
                out.push_back(std::uint32_t(t));
                break;
            }
        }
    }
    return out;
}

} // namespace

TestMesh with_far_triangle(const TestMesh &m) {
    TestMesh out = m;
    float far = 1;
    for (float x : m.positions) {
        far = std::max(far, std::fabs(x));
    }
    far *= 4;
    const std::uint32_t base = std::uint32_t(m.vertex_count());
    const float corners[3][3] = {{far, far, far}, {far * 1.5f, far, far}, {far, far * 1.5f, far}};
    for (int c = 0; c < 3; ++c) {
        out.positions.insert(out.positions.end(), corners[c], corners[c] + 3);
        out.normals.insert(out.normals.end(), {0, 0, 1});
        out.uvs.insert(out.uvs.end(), {float(c == 1), float(c == 2)});
        out.indices.push_back(base + std::uint32_t(c));
    }
    return out;
}

MikkDiff diff_mikktspace(const TestMesh &m, ReferenceServer &reference) {
    MikkDiff d;
    d.corners = m.indices.size();
    const std::vector<float> ref = reference.tangents(m, d.error);
    if (!d.error.empty()) {
        return d;
    }
    dot3::BasisOptions o;
    o.method = dot3::BasisMethod::mikktspace;
    auto r = dot3::compute_basis({m.positions, m.normals, m.uvs, m.indices}, o);
    if (!r) {
        d.error = "compute_basis: " + r.error().message;
        return d;
    }
    const dot3::Basis &b = *r;
    const auto mine = [&](std::size_t k) { return &b.tangents[std::size_t(b.indices[k]) * 4]; };
    const auto agrees = [&](std::size_t k, const float *theirs) {
        return degrees_between(mine(k), theirs) <= kMikkMaxDegrees && mine(k)[3] == theirs[3];
    };
    double worst = -1;
    for (std::size_t k = 0; k < m.indices.size(); ++k) {
        const float *theirs = &ref[k * 4];
        if (is_default(theirs)) {
            ++d.reference_default; // the reference's default, which dot3 fills on purpose
            continue;
        }
        if (no_tangent(theirs)) {
            ++d.reference_zero;
            continue;
        }
        ++d.compared;
        const double angle = degrees_between(mine(k), theirs);
        const bool w_differs = mine(k)[3] != theirs[3];
        d.w_mismatches += w_differs ? 1 : 0;
        d.dot3_fallbacks += b.fallback[b.indices[k]] != 0 ? 1 : 0;
        // A corner dot3 filled from the normal that still matches the reference is no
        // disagreement: an output vertex is shared by corners with equal frames, and the flag
        // is the vertex's.
        if (!agrees(k, theirs)) {
            ++d.disagreements;
        }
        // The worst corner: a w mismatch outranks any angle.
        const double score = (w_differs || !std::isfinite(angle)) ? 1000 : angle;
        if (score > worst) {
            worst = score;
            d.worst_corner = k;
        }
        d.max_degrees = std::max(d.max_degrees, std::isfinite(angle) ? angle : 180.0);
    }
    return d;
}

TestMesh minimize_disagreement(const TestMesh &mesh, ReferenceServer &reference, int budget) {
    const auto disagrees = [&](const TestMesh &m) {
        if (budget <= 0 || m.indices.empty()) {
            return false;
        }
        --budget;
        const MikkDiff d = diff_mikktspace(m, reference);
        return d.error.empty() && d.disagreements > 0;
    };
    const MikkDiff first = diff_mikktspace(mesh, reference);
    std::vector<std::uint32_t> kept(mesh.triangle_count());
    for (std::size_t t = 0; t < kept.size(); ++t) {
        kept[t] = std::uint32_t(t);
    }
    // Rings of triangles around the worst corner's position, widest last.
    std::set<std::array<float, 3>> around;
    const float *p = &mesh.positions[mesh.indices[first.worst_corner] * 3];
    around.insert({p[0], p[1], p[2]});
    for (int ring = 0; ring < 4; ++ring) {
        const std::vector<std::uint32_t> near = triangles_touching(mesh, around);
        if (near.size() < kept.size() && disagrees(keep_triangles(mesh, near))) {
            kept = near;
            break;
        }
        for (std::uint32_t t : near) {
            for (int c = 0; c < 3; ++c) {
                const float *q = &mesh.positions[mesh.indices[t * 3 + std::size_t(c)] * 3];
                around.insert({q[0], q[1], q[2]});
            }
        }
    }
    // Then drop chunks of triangles, halving the chunk, while the disagreement remains.
    for (std::size_t chunk = std::max<std::size_t>(kept.size() / 2, 1);; chunk /= 2) {
        for (std::size_t i = 0; i < kept.size() && kept.size() > 1;) {
            std::vector<std::uint32_t> fewer(kept.begin(), kept.begin() + std::ptrdiff_t(i));
            fewer.insert(fewer.end(),
                         kept.begin() + std::ptrdiff_t(std::min(i + chunk, kept.size())),
                         kept.end());
            if (disagrees(keep_triangles(mesh, fewer))) {
                kept = std::move(fewer);
            } else {
                i += chunk;
            }
        }
        if (chunk == 1 || budget <= 0) {
            break;
        }
    }
    return keep_triangles(mesh, kept);
}

bool write_mesh_glb(const TestMesh &mesh, const std::string &path) {
    std::error_code ec;
    std::filesystem::create_directories(std::filesystem::path(path).parent_path(), ec);
    const std::vector<std::uint8_t> bytes = asset_from_mesh(mesh).glb();
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char *>(bytes.data()), std::streamsize(bytes.size()));
    return bool(out);
}

TestMesh read_mesh_glb(const std::string &path) {
    std::ifstream in(path, std::ios::binary);
    const std::vector<std::uint8_t> bytes{std::istreambuf_iterator<char>(in),
                                          std::istreambuf_iterator<char>()};
    TestMesh m;
    auto scene = dot3::load_gltf(bytes);
    if (!scene || scene->primitives.empty() || scene->primitives[0].uvs.empty()) {
        return m;
    }
    const dot3::Primitive &p = scene->primitives[0];
    m.positions = p.positions;
    m.normals = p.normals;
    m.uvs = p.uvs[0];
    m.indices = p.indices;
    return m;
}

std::string disagreeing_corners(const TestMesh &m, ReferenceServer &reference) {
    std::string error;
    const std::vector<float> ref = reference.tangents(m, error);
    const std::vector<float> sorted = reference.tangents(with_far_triangle(m), error);
    auto r = dot3::compute_basis({m.positions, m.normals, m.uvs, m.indices}, {});
    if (!error.empty() || !r) {
        return "error: " + error;
    }
    std::string out;
    for (std::size_t k = 0; k < m.indices.size(); ++k) {
        const float *mine = &r->tangents[std::size_t(r->indices[k]) * 4];
        const float *theirs = &ref[k * 4];
        const double angle = degrees_between(mine, theirs);
        if (angle <= kMikkMaxDegrees && mine[3] == theirs[3]) {
            continue;
        }
        char line[400];
        std::snprintf(line, sizeof line,
                      "corner %zu (triangle %zu, vertex %u): dot3 (%.7g %.7g %.7g %g)%s reference "
                      "(%.7g %.7g %.7g %g) sorted (%.7g %.7g %.7g %g): %.4f deg\n",
                      k, k / 3, m.indices[k], mine[0], mine[1], mine[2], mine[3],
                      r->fallback[r->indices[k]] ? " fallback" : "", theirs[0], theirs[1],
                      theirs[2], theirs[3], sorted[k * 4], sorted[k * 4 + 1], sorted[k * 4 + 2],
                      sorted[k * 4 + 3], angle);
        out += line;
    }
    return out;
}

std::string describe(const MikkDiff &d) {
    if (!d.error.empty()) {
        return "error: " + d.error;
    }
    char text[300];
    std::snprintf(text, sizeof text,
                  "corners %zu compared %zu default %zu max %.5f deg (corner %zu) disagree %zu w "
                  "%zu fallback %zu",
                  d.corners, d.compared, d.reference_default, d.max_degrees, d.worst_corner,
                  d.disagreements, d.w_mismatches, d.dot3_fallbacks);
    return text;
}

} // namespace dot3::test
