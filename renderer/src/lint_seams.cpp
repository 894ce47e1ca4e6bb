// seam_visible: where a UV seam cuts a smooth surface, the two sides are baked into different
// places of the normal map, each against its own tangent frame. A bake done with another
// tangent space or a flipped green channel on one side makes the lighting jump across the seam
// even though the geometry is smooth there. We compare, at a few points along each seam edge,
// the world-space normal each side's texel and basis give.

#include "lint_seams.hpp"

#include "dot3/basis.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

namespace dot3 {

namespace {

using V3 = std::array<double, 3>;

V3 normalize(V3 v) {
    const double l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    return l > 0 ? V3{v[0] / l, v[1] / l, v[2] / l} : v;
}
V3 cross(const V3 &a, const V3 &b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const V3 &a, const V3 &b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
V3 lerp(const V3 &a, const V3 &b, double s) {
    return {a[0] + (b[0] - a[0]) * s, a[1] + (b[1] - a[1]) * s, a[2] + (b[2] - a[2]) * s};
}
double degrees_between(const V3 &a, const V3 &b) {
    return std::acos(std::clamp(dot(normalize(a), normalize(b)), -1.0, 1.0)) * 180.0 / M_PI;
}

// A mesh with one tangent frame per vertex: the primitive's own, or MikkTSpace's re-indexed one.
struct Frames {
    std::vector<std::uint32_t> indices, source; ///< corners over frame vertices; their input vertex
    std::vector<float> normals, tangents;       ///< 3 and 4 a frame vertex
};

bool frames_of(const Primitive &p, std::span<const float> uvs, Frames &f) {
    const std::size_t n = p.vertex_count();
    if (!p.tangents.empty() && p.tangents.size() == n * 4 && p.normals.size() == n * 3) {
        f.indices = p.indices;
        f.source.resize(n);
        for (std::uint32_t v = 0; v < n; ++v) {
            f.source[v] = v;
        }
        f.normals = p.normals;
        f.tangents = p.tangents;
        return true;
    }
    auto basis = compute_basis({p.positions, p.normals, uvs, p.indices});
    if (!basis) {
        return false;
    }
    f.indices = std::move(basis->indices);
    f.source = std::move(basis->source_vertex);
    f.normals = std::move(basis->normals);
    f.tangents = std::move(basis->tangents);
    return true;
}

// The tangent-space normal the map holds at (u, v) (glTF: rgb * 2 - 1, x and y scaled by
// normal_scale; green flipped for a DirectX-style map), filtered bilinearly between texel centres
// as the renderer's sampler reads the base level, UVs wrapping (glTF's default sampler).
V3 sample(const Image &map, const Material &m, double u, double v) {
    const double fx = (u - std::floor(u)) * map.width - 0.5,
                 fy = (v - std::floor(v)) * map.height - 0.5;
    const double x0 = std::floor(fx), y0 = std::floor(fy);
    const double ax = fx - x0, ay = fy - y0;
    const auto wrap = [](double t, int size) {
        const int i = int(t) % size;
        return i < 0 ? i + size : i;
    };
    double rgb[3] = {0, 0, 0};
    for (int dy = 0; dy < 2; ++dy) {
        for (int dx = 0; dx < 2; ++dx) {
            const double weight = (dx ? ax : 1 - ax) * (dy ? ay : 1 - ay);
            const std::uint8_t *px = map.at(wrap(x0 + dx, map.width), wrap(y0 + dy, map.height));
            for (int c = 0; c < 3; ++c) {
                rgb[c] += weight * px[c];
            }
        }
    }
    double x = rgb[0] / 255.0 * 2 - 1, y = rgb[1] / 255.0 * 2 - 1;
    const double z = rgb[2] / 255.0 * 2 - 1;
    x *= m.normal_scale;
    y *= m.normal_scale * (m.normal_y_down ? -1 : 1);
    return normalize({x, y, z});
}

struct Side {
    std::size_t triangle;
    std::uint32_t a, b,
        c; ///< frame vertices: the edge's ends (a at the lower position id), the third
};

struct Seams {
    std::set<std::size_t> triangles;
    std::size_t edges = 0;
    double worst = 0;
};

Seams find_seams(const Primitive &p, const Material &m, const Image &map, double max_degrees) {
    Seams out;
    const int set = m.normal_texture.texcoord;
    if (set < 0 || std::size_t(set) >= p.uvs.size() || map.width <= 0 || map.height <= 0 ||
        map.rgba.size() != std::size_t(map.width) * std::size_t(map.height) * 4) {
        return out;
    }
    // The UVs as the normal map reads them (KHR_texture_transform), which the bases follow too,
    // as the renderer's do.
    std::vector<float> uv = p.uvs[std::size_t(set)];
    if (m.normal_texture.has_transform()) {
        for (std::size_t v = 0; v + 1 < uv.size(); v += 2) {
            const auto t = m.normal_texture.transformed(uv[v], uv[v + 1]);
            uv[v] = t[0];
            uv[v + 1] = t[1];
        }
    }
    Frames f;
    if (!frames_of(p, uv, f)) {
        return out;
    }
    const auto position = [&](std::uint32_t v) {
        const float *q = &p.positions[std::size_t(f.source[v]) * 3];
        return std::array<float, 3>{q[0], q[1], q[2]};
    };
    const auto uv_of = [&](std::uint32_t v) {
        return std::array<float, 2>{uv[std::size_t(f.source[v]) * 2],
                                    uv[std::size_t(f.source[v]) * 2 + 1]};
    };
    const auto vec = [](const std::vector<float> &a, std::uint32_t v, std::size_t stride) {
        return V3{a[v * stride], a[v * stride + 1], a[v * stride + 2]};
    };
    // Corners at the same place share a position id, whatever their other attributes.
    std::map<std::array<float, 3>, std::uint32_t> ids;
    std::vector<std::uint32_t> id(f.source.size());
    for (std::uint32_t v = 0; v < f.source.size(); ++v) {
        id[v] = ids.emplace(position(v), std::uint32_t(ids.size())).first->second;
    }
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<Side>> edges;
    for (std::size_t t = 0; t + 2 < f.indices.size(); t += 3) {
        for (int k = 0; k < 3; ++k) {
            std::uint32_t a = f.indices[t + std::size_t(k)],
                          b = f.indices[t + std::size_t(k + 1) % 3];
            const std::uint32_t c = f.indices[t + std::size_t(k + 2) % 3];
            if (id[a] == id[b]) {
                continue;
            }
            if (id[a] > id[b]) {
                std::swap(a, b);
            }
            edges[{id[a], id[b]}].push_back({t / 3, a, b, c});
        }
    }
    constexpr double kSmoothDegrees = 1.0; // vertex normals this close: no hard edge
    constexpr double kSamples[] = {0.25, 0.5, 0.75};
    for (const auto &[key, sides] : edges) {
        if (sides.size() != 2) {
            continue;
        }
        const Side &s0 = sides[0], &s1 = sides[1];
        if (uv_of(s0.a) == uv_of(s1.a) && uv_of(s0.b) == uv_of(s1.b)) {
            continue; // not a UV seam
        }
        if (degrees_between(vec(f.normals, s0.a, 3), vec(f.normals, s1.a, 3)) > kSmoothDegrees ||
            degrees_between(vec(f.normals, s0.b, 3), vec(f.normals, s1.b, 3)) > kSmoothDegrees) {
            continue; // a hard edge: the lighting is meant to change there
        }
        double edge_worst = 0;
        for (double s : kSamples) {
            V3 world[2];
            for (int k = 0; k < 2; ++k) {
                const Side &side = sides[std::size_t(k)];
                const auto ua = uv_of(side.a), ub = uv_of(side.b), uc = uv_of(side.c);
                // The texel just inside this side's triangle (a tenth of the way to its third
                // corner), so that the sample is of this side's bake, not of the gutter.
                const double eu = ua[0] + (ub[0] - ua[0]) * s, ev = ua[1] + (ub[1] - ua[1]) * s;
                const double u = eu + (uc[0] - eu) * 0.1, v = ev + (uc[1] - ev) * 0.1;
                const V3 n = sample(map, m, u, v);
                const V3 normal =
                    normalize(lerp(vec(f.normals, side.a, 3), vec(f.normals, side.b, 3), s));
                V3 tangent =
                    normalize(lerp(vec(f.tangents, side.a, 4), vec(f.tangents, side.b, 4), s));
                // Gram-Schmidt against the normal, then B = cross(N, T) * w (glTF).
                const double d = dot(tangent, normal);
                tangent = normalize({tangent[0] - normal[0] * d, tangent[1] - normal[1] * d,
                                     tangent[2] - normal[2] * d});
                const double w = f.tangents[std::size_t(side.a) * 4 + 3] < 0 ? -1 : 1;
                const V3 bitangent = cross(normal, tangent);
                for (int c = 0; c < 3; ++c) {
                    world[k][std::size_t(c)] = tangent[std::size_t(c)] * n[0] +
                                               bitangent[std::size_t(c)] * w * n[1] +
                                               normal[std::size_t(c)] * n[2];
                }
            }
            edge_worst = std::max(edge_worst, degrees_between(world[0], world[1]));
        }
        if (edge_worst > max_degrees) {
            ++out.edges;
            out.worst = std::max(out.worst, edge_worst);
            out.triangles.insert(s0.triangle);
            out.triangles.insert(s1.triangle);
        }
    }
    return out;
}

} // namespace

std::vector<std::size_t> visible_seam_triangles(const Primitive &p, const Material &m,
                                                const Image &map, float max_degrees) {
    const Seams seams = find_seams(p, m, map, max_degrees);
    return {seams.triangles.begin(), seams.triangles.end()};
}

void lint_seams(const Primitive &p, const Material &m, const Image &map, const LintThresholds &th,
                LintReport &report) {
    const Seams seams = find_seams(p, m, map, th.seam_degrees);
    if (seams.edges == 0) {
        return;
    }
    LintIssue i;
    i.code = "seam_visible";
    i.severity = Severity::warning;
    i.mesh = p.mesh;
    i.primitive = p.primitive;
    i.count = seams.triangles.size();
    for (std::size_t t : seams.triangles) {
        if (i.triangles.size() < th.max_listed) {
            i.triangles.push_back(t);
        }
    }
    char text[640];
    std::snprintf(text, sizeof text,
                  "the lighting jumps across %zu UV seam edges: the normal map's two sides "
                  "differ by up to %.1f degrees in world space (more than %.3g): one side was "
                  "baked in another tangent space or with green flipped",
                  seams.edges, seams.worst, double(th.seam_degrees));
    i.message = text;
    report.issues.push_back(std::move(i));
}

} // namespace dot3
