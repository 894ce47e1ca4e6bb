// MikkTSpace, written from the published algorithm: Morten S. Mikkelsen, "Simulation of Wrinkled
// Surfaces Revisited" (2008), and the behaviour documented in the reference implementation
// (mikktspace.h): vertices welded by value, per-triangle first-order derivatives with their
// magnitudes and an orientation flag, vertex groups grown over shared edges among triangles of
// one orientation, derivatives projected onto each vertex's normal plane and weighted by the
// corner angle. The output matches the reference per corner; results do not depend on how the
// input is indexed, because vertices are welded by value first. The one deliberate difference:
// the reference never sorts the last run of its sorted edges, so shared edges at the vertex it
// numbers last can go unpaired there; here every shared edge pairs (README, "Texture-space
// bases"; tests/renderer/mikktspace_regression_test.cpp).
//
// Texture coordinates enter as (s, t) = (u, 1 - v): MikkTSpace's orientation flag is then +1
// exactly for glTF's standard mapping. Normals enter exactly as given, as the reference takes
// them: it projects with v - (n . v) n whether or not n is unit.

#include "bases/basis_internal.hpp"
#include "bases/huge_buffer.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <deque>
#include <unordered_map>

namespace dot3::basis_detail {

namespace {

inline bool not_zero(float f) {
    return std::fabs(f) > FLT_MIN;
}
inline bool not_zero(Vec3 v) {
    return not_zero(v.x) || not_zero(v.y) || not_zero(v.z);
}
inline Vec3 normalized_if_nonzero(Vec3 v) {
    return not_zero(v) ? (1.0f / length(v)) * v : v;
}

// Triangle flags.
constexpr std::uint8_t kOrientPreserving = 1; // UV determinant > 0
constexpr std::uint8_t kGroupWithAny = 2;     // zero UV area (or zero derivative): joins any group

struct TriInfo {
    int neighbor[3] = {-1, -1, -1}; // across edge i (corner i to corner i+1)
    int group[3] = {-1, -1, -1};    // group of corner i
    Vec3 os, ot;                    // unit derivatives, signed by orientation
    std::uint8_t flags = kGroupWithAny;
};

struct Group {
    std::uint32_t vertex; // welded vertex the group is around
    bool orient;
    std::uint32_t offset = 0, count = 0; // faces in group_faces
};

struct Space {
    Vec3 os{1, 0, 0};
    bool orient = false;
    bool assigned = false;
};

// The normals MikkTSpace works with: the caller's as given (the reference neither normalizes
// them nor replaces a zero one), or the flat ones made for a mesh without normals.
const float *working_normals(const Prepared &m) {
    return m.given_normals.empty() ? m.normals.data() : m.given_normals.data();
}

// Welds vertices by exact value of position, normal as given and (s, t) = (u, 1 - v), as the
// reference does: its output is the same however the mesh was indexed, and two v that round to
// one t are one vertex to it. Returns, per input vertex, its representative.
HugeVector<std::uint32_t> weld(const Prepared &m) {
    const std::size_t n = m.vertex_count();
    struct Key {
        float f[8];
    };
    const float *normals = working_normals(m);
    const auto key_of = [&](std::size_t v) {
        Key k;
        std::memcpy(k.f, &m.positions[v * 3], 12);
        std::memcpy(k.f + 3, &normals[v * 3], 12);
        k.f[6] = m.uvs[v * 2];
        k.f[7] = 1.0f - m.uvs[v * 2 + 1];
        for (float &x : k.f) {
            x += 0.0f; // -0 and +0 compare equal in the reference: give them the same bits
        }
        return k;
    };
    // Open addressing over vertex ids, sized to a power of two at least twice n.
    std::size_t cap = 16;
    while (cap < n * 2) {
        cap <<= 1;
    }
    HugeVector<std::uint32_t> table(cap, UINT32_MAX);
    HugeVector<Key> keys(n);
    HugeVector<std::uint32_t> rep(n);
    for (std::size_t v = 0; v < n; ++v) {
        keys[v] = key_of(v);
        std::uint64_t h = 1469598103934665603ull;
        for (float x : keys[v].f) {
            std::uint32_t bits;
            std::memcpy(&bits, &x, 4);
            h = (h ^ bits) * 1099511628211ull;
        }
        h ^= h >> 29;
        std::size_t slot = std::size_t(h) & (cap - 1);
        for (;;) {
            const std::uint32_t other = table[slot];
            if (other == UINT32_MAX) {
                table[slot] = std::uint32_t(v);
                rep[v] = std::uint32_t(v);
                break;
            }
            // Bitwise on purpose: the weld joins corners whose attributes are the same bits, as
            // the hash above does (-0 and +0 stay apart, as they do in the reference).
            // NOLINTNEXTLINE(bugprone-suspicious-memory-comparison)
            if (std::memcmp(keys[other].f, keys[v].f, sizeof(Key)) == 0) {
                rep[v] = other;
                break;
            }
            slot = (slot + 1) & (cap - 1);
        }
    }
    return rep;
}

// The reference's passes over one mesh, in its order; each pass reads what the ones before it
// left in the members (Morten S. Mikkelsen, "Simulation of Bump Mapping on the GPU", 2008, and the
// reference implementation's mikktspace.c).
struct MikkTSpace {
    MikkTSpace(const Prepared &mesh, int thread_count, Basis &result)
        : m(mesh), out(result), threads(thread_count), nv(mesh.vertex_count()),
          nt_all(mesh.indices.size() / 3), given_n(working_normals(mesh)), rep(weld(mesh)) {}

    void run() {
        classify_triangles();
        derivatives();
        pair_neighbours();
        build_groups();
        group_spaces();
        degenerate_corners();
        emit_vertices();
    }

    Vec3 pos(std::uint32_t v) const { return load3(&m.positions[v * 3]); }
    /// The normal the reference projects with (as given); unit_normal for dot3's own frames.
    Vec3 nrm(std::uint32_t v) const { return load3(&given_n[v * 3]); }
    Vec3 unit_normal(std::uint32_t v) const { return load3(&m.normals[v * 3]); }
    std::pair<float, float> st(std::uint32_t v) const {
        return {m.uvs[v * 2], 1.0f - m.uvs[v * 2 + 1]};
    }
    int corner_of(std::uint32_t f, std::uint32_t vertex) const {
        return tri[f * 3] == vertex ? 0 : tri[f * 3 + 1] == vertex ? 1 : 2;
    }

    /// Welded corners of the good triangles; degenerate ones set aside.
    void classify_triangles() {
        // Degenerate triangles (two corners on one welded vertex, or at one position) take no part
        // in the groups; the good ones keep their order, as in the reference.
        tri.reserve(nt_all * 3);
        good.reserve(nt_all);
        for (std::size_t t = 0; t < nt_all; ++t) {
            const std::uint32_t a = rep[m.indices[t * 3]], b = rep[m.indices[t * 3 + 1]],
                                c = rep[m.indices[t * 3 + 2]];
            const Vec3 pa = pos(a), pb = pos(b), pc = pos(c);
            const auto same = [](Vec3 x, Vec3 y) { return x.x == y.x && x.y == y.y && x.z == y.z; };
            if (a == b || a == c || b == c || same(pa, pb) || same(pa, pc) || same(pb, pc)) {
                degenerate.push_back(std::uint32_t(t));
                continue;
            }
            good.push_back(std::uint32_t(t));
            tri.push_back(a);
            tri.push_back(b);
            tri.push_back(c);
        }
        nt = good.size();
        info.resize(nt);
    }

    /// First-order derivatives per triangle (each from its own corners: in parallel).
    void derivatives() {
        parallel_for(nt, threads,
                     [this](std::size_t begin, std::size_t end) { derivatives(begin, end); });
    }
    void derivatives(std::size_t first, std::size_t last) {
        for (std::size_t f = first; f < last; ++f) {
            const std::uint32_t i0 = tri[f * 3], i1 = tri[f * 3 + 1], i2 = tri[f * 3 + 2];
            const Vec3 v1 = pos(i0), v2 = pos(i1), v3 = pos(i2);
            const auto [s1, t1] = st(i0);
            const auto [s2, t2] = st(i1);
            const auto [s3, t3] = st(i2);
            const float t21x = s2 - s1, t21y = t2 - t1, t31x = s3 - s1, t31y = t3 - t1;
            const Vec3 d1 = v2 - v1, d2 = v3 - v1;
            const float signed_area = t21x * t31y - t21y * t31x;
            const Vec3 os = t31y * d1 - t21y * d2;
            const Vec3 ot = -t31x * d1 + t21x * d2;
            TriInfo &ti = info[f];
            if (signed_area > 0) {
                ti.flags |= kOrientPreserving;
            }
            if (not_zero(signed_area)) {
                const float abs_area = std::fabs(signed_area);
                const float len_os = length(os), len_ot = length(ot);
                const float sign = (ti.flags & kOrientPreserving) ? 1.0f : -1.0f;
                if (not_zero(len_os)) {
                    ti.os = (sign / len_os) * os;
                }
                if (not_zero(len_ot)) {
                    ti.ot = (sign / len_ot) * ot;
                }
                // The derivatives' magnitudes |Os| / area and |Ot| / area must both be non-zero.
                if (not_zero(len_os / abs_area) && not_zero(len_ot / abs_area)) {
                    ti.flags &= std::uint8_t(~kGroupWithAny);
                }
            }
        }
    }

    /// Neighbours across shared edges.
    void pair_neighbours() {
        // Neighbours across shared edges with opposite direction. Edges are bucketed by their lower
        // vertex in face order, so within a bucket the pairing follows the reference's sort by
        // (lower, upper, face): first unpaired match wins on non-manifold edges.
        {
            HugeVector<std::uint32_t> start(nv + 1, 0);
            for (std::size_t e = 0; e < nt * 3; ++e) {
                const std::uint32_t a = tri[e], b = tri[(e % 3 == 2) ? e - 2 : e + 1];
                ++start[std::min(a, b) + 1];
            }
            for (std::size_t v = 0; v < nv; ++v) {
                start[v + 1] += start[v];
            }
            HugeVector<std::uint32_t> fill(start.begin(), start.end() - 1);
            HugeVector<std::uint32_t> edges(nt * 3);
            for (std::size_t e = 0; e < nt * 3; ++e) {
                const std::uint32_t a = tri[e], b = tri[(e % 3 == 2) ? e - 2 : e + 1];
                edges[fill[std::min(a, b)]++] = std::uint32_t(e);
            }
            // Each edge pairs with the first later unpaired edge of the bucket that runs the other
            // way. In a large bucket (a vertex that thousands of triangles share) the same matching
            // comes from one pass that pairs each edge with the earliest earlier unpaired edge
            // running the other way (a queue per direction), in linear rather than quadratic time.
            std::unordered_map<std::uint64_t, std::deque<std::uint32_t>> waiting;
            const auto directed = [](std::uint32_t from, std::uint32_t to) {
                return std::uint64_t(from) << 32 | to;
            };
            constexpr std::uint32_t kSmallBucket = 64;
            for (std::size_t v = 0; v < nv; ++v) {
                if (start[v + 1] - start[v] > kSmallBucket) {
                    waiting.clear();
                    for (std::uint32_t j = start[v]; j < start[v + 1]; ++j) {
                        const std::uint32_t eb = edges[j];
                        const std::uint32_t b0 = tri[eb], b1 = tri[eb % 3 == 2 ? eb - 2 : eb + 1];
                        auto it = waiting.find(directed(b1, b0));
                        if (it != waiting.end() && !it->second.empty()) {
                            const std::uint32_t ea = it->second.front();
                            it->second.pop_front();
                            info[ea / 3].neighbor[ea % 3] = int(eb / 3);
                            info[eb / 3].neighbor[eb % 3] = int(ea / 3);
                        } else {
                            waiting[directed(b0, b1)].push_back(eb);
                        }
                    }
                    continue;
                }
                for (std::uint32_t i = start[v]; i < start[v + 1]; ++i) {
                    const std::uint32_t ea = edges[i];
                    const std::uint32_t fa = ea / 3, ca = ea % 3;
                    if (info[fa].neighbor[ca] != -1) {
                        continue;
                    }
                    const std::uint32_t a0 = tri[ea], a1 = tri[ca == 2 ? ea - 2 : ea + 1];
                    for (std::uint32_t j = i + 1; j < start[v + 1]; ++j) {
                        const std::uint32_t eb = edges[j];
                        const std::uint32_t fb = eb / 3, cb = eb % 3;
                        const std::uint32_t b0 = tri[eb], b1 = tri[cb == 2 ? eb - 2 : eb + 1];
                        if (b0 == a1 && b1 == a0 && info[fb].neighbor[cb] == -1) {
                            info[fa].neighbor[ca] = int(fb);
                            info[fb].neighbor[cb] = int(fa);
                            break;
                        }
                    }
                }
            }
        }
    }

    /// Groups of faces around each vertex.
    void build_groups() {
        // Groups: around each vertex, the fan of triangles reachable over shared edges that agree
        // in orientation. A zero-area triangle takes the orientation of the first group that
        // reaches it (the reference's one order dependency, reproduced by visiting in the same
        // depth-first order).
        groups.reserve(nt * 3 / 2 + 1);
        group_faces.reserve(nt * 3);
        std::vector<std::uint32_t> stack;
        const auto grow = [&](int gi, std::uint32_t first) {
            Group &g = groups[std::size_t(gi)];
            stack.clear();
            stack.push_back(first);
            while (!stack.empty()) {
                const std::uint32_t f = stack.back();
                stack.pop_back();
                TriInfo &ti = info[f];
                const int c = corner_of(f, g.vertex);
                if (ti.group[c] != -1) {
                    continue; // already in this group, or in another
                }
                if ((ti.flags & kGroupWithAny) && ti.group[0] == -1 && ti.group[1] == -1 &&
                    ti.group[2] == -1) {
                    ti.flags = std::uint8_t((ti.flags & ~kOrientPreserving) |
                                            (g.orient ? kOrientPreserving : 0));
                }
                if (bool(ti.flags & kOrientPreserving) != g.orient) {
                    continue;
                }
                group_faces.push_back(f);
                ++g.count;
                ti.group[c] = gi;
                const int left = ti.neighbor[c], right = ti.neighbor[c > 0 ? c - 1 : 2];
                // Depth first, left before right, as the reference's recursion.
                if (right >= 0) {
                    stack.push_back(std::uint32_t(right));
                }
                if (left >= 0) {
                    stack.push_back(std::uint32_t(left));
                }
            }
        };
        for (std::size_t f = 0; f < nt; ++f) {
            for (int c = 0; c < 3; ++c) {
                TriInfo &ti = info[f];
                if ((ti.flags & kGroupWithAny) || ti.group[c] != -1) {
                    continue;
                }
                const int gi = int(groups.size());
                groups.push_back(Group{tri[f * 3 + std::size_t(c)],
                                       bool(ti.flags & kOrientPreserving),
                                       std::uint32_t(group_faces.size()), 0});
                Group &g = groups.back();
                ti.group[c] = gi;
                group_faces.push_back(std::uint32_t(f));
                ++g.count;
                const int left = ti.neighbor[c], right = ti.neighbor[c > 0 ? c - 1 : 2];
                if (left >= 0) {
                    grow(gi, std::uint32_t(left));
                }
                if (right >= 0) {
                    grow(gi, std::uint32_t(right));
                }
            }
        }
    }

    /// Tangent spaces per group and subgroup, written per corner.
    void group_spaces() {
        // Tangent spaces per group: each face's derivatives projected onto the vertex's normal
        // plane and weighted by the corner angle. The reference splits a group into subgroups of
        // faces whose projected derivatives are not exactly opposite (its 180 degree threshold: cos
        // > -1); faces are summed in ascending order, as the reference sorts them.
        // Each group reads the triangles' derivatives and writes only its own corners (a corner
        // is in one group), so groups are independent: in parallel.
        corner.resize(nt_all * 3);
        parallel_for(groups.size(), threads,
                     [this](std::size_t begin, std::size_t end) { group_spaces(begin, end); });
    }
    void group_spaces(std::size_t first, std::size_t last) {
        std::vector<std::uint32_t> members, sorted;
        std::vector<std::uint32_t> subgroup_faces;  // all subgroups of the group, back to back
        std::vector<std::uint32_t> subgroup_offset; // start of each subgroup in subgroup_faces
        std::vector<Vec3> subgroup_os;
        std::vector<Vec3> proj_s, proj_t;
        constexpr float kThresholdCos = -1.0f;
        // The reference weights each face by acos of the clamped dot product of its projected
        // edges, taken in double and rounded to float. acosf is within an ulp of that and
        // cheaper; one ulp per weight only shows where the weighted derivatives nearly cancel
        // (fans of near-opposite faces), so such a sum is taken again with the reference's acos.
        constexpr float kCancellation = 1.0f / 64;
        const auto weighted_sum = [&](const std::uint32_t *faces, std::size_t count,
                                      std::uint32_t vertex, Vec3 n, bool exact, float &weight) {
            Vec3 sum;
            weight = 0;
            for (std::size_t i = 0; i < count; ++i) {
                const std::uint32_t t = faces[i];
                const TriInfo &ti = info[t];
                if (ti.flags & kGroupWithAny) {
                    continue; // only valid triangles contribute
                }
                const int c = corner_of(t, vertex);
                const Vec3 os = normalized_if_nonzero(ti.os - dot(n, ti.os) * n);
                const Vec3 p0 = pos(tri[t * 3 + std::size_t(c > 0 ? c - 1 : 2)]);
                const Vec3 p1 = pos(tri[t * 3 + std::size_t(c)]);
                const Vec3 p2 = pos(tri[t * 3 + std::size_t(c < 2 ? c + 1 : 0)]);
                Vec3 e1 = p0 - p1, e2 = p2 - p1;
                e1 = normalized_if_nonzero(e1 - dot(n, e1) * n);
                e2 = normalized_if_nonzero(e2 - dot(n, e2) * n);
                const float cosine = std::clamp(dot(e1, e2), -1.0f, 1.0f);
                const float angle = exact ? float(std::acos(double(cosine))) : std::acos(cosine);
                sum += angle * os;
                weight += angle;
            }
            return sum;
        };
        const auto evaluate = [&](const std::uint32_t *faces, std::size_t count,
                                  std::uint32_t vertex, Vec3 n) {
            float weight;
            Vec3 sum = weighted_sum(faces, count, vertex, n, false, weight);
            if (!(length(sum) > kCancellation * weight)) {
                sum = weighted_sum(faces, count, vertex, n, true, weight);
            }
            return normalized_if_nonzero(sum);
        };
        const auto write = [&](std::uint32_t f, std::uint32_t vertex, Vec3 os, bool orient) {
            Space &out_space = corner[good[f] * 3 + std::size_t(corner_of(f, vertex))];
            out_space.os = os;
            out_space.orient = orient;
            out_space.assigned = true;
        };
        for (std::size_t gi = first; gi < last; ++gi) {
            const Group &g = groups[gi];
            const Vec3 n = nrm(g.vertex);
            sorted.assign(group_faces.begin() + g.offset, group_faces.begin() + g.offset + g.count);
            std::sort(sorted.begin(), sorted.end());
            const std::size_t k = sorted.size();
            proj_s.resize(k);
            proj_t.resize(k);
            Vec3 mean_s, mean_t;
            for (std::size_t i = 0; i < k; ++i) {
                const TriInfo &ti = info[sorted[i]];
                proj_s[i] = normalized_if_nonzero(ti.os - dot(n, ti.os) * n);
                proj_t[i] = normalized_if_nonzero(ti.ot - dot(n, ti.ot) * n);
                mean_s += proj_s[i];
                mean_t += proj_t[i];
            }
            // Fast path: when every projected derivative lies within 89 degrees of the mean, no two
            // can be opposite, so the whole group is one subgroup (true of nearly every group).
            bool one_subgroup = true;
            const float ls = length(mean_s), lt = length(mean_t);
            for (std::size_t i = 0; i < k && one_subgroup; ++i) {
                one_subgroup =
                    dot(proj_s[i], mean_s) > 0.02f * ls && dot(proj_t[i], mean_t) > 0.02f * lt;
            }
            if (one_subgroup) {
                const Vec3 os = evaluate(sorted.data(), k, g.vertex, n);
                for (std::uint32_t f : sorted) {
                    write(f, g.vertex, os, g.orient);
                }
                continue;
            }
            subgroup_faces.clear();
            subgroup_offset.clear();
            subgroup_os.clear();
            for (std::size_t i = 0; i < k; ++i) {
                const std::uint32_t f = sorted[i];
                members.clear();
                for (std::size_t j = 0; j < k; ++j) {
                    const std::uint32_t t = sorted[j];
                    const bool any = ((info[f].flags | info[t].flags) & kGroupWithAny) != 0;
                    if (any || f == t ||
                        (dot(proj_s[i], proj_s[j]) > kThresholdCos &&
                         dot(proj_t[i], proj_t[j]) > kThresholdCos)) {
                        members.push_back(t); // ascending, as sorted is
                    }
                }
                std::size_t l = 0;
                for (; l < subgroup_offset.size(); ++l) {
                    const std::size_t begin = subgroup_offset[l];
                    const std::size_t end = l + 1 < subgroup_offset.size() ? subgroup_offset[l + 1]
                                                                           : subgroup_faces.size();
                    if (end - begin == members.size() &&
                        std::equal(members.begin(), members.end(),
                                   subgroup_faces.begin() + std::ptrdiff_t(begin))) {
                        break;
                    }
                }
                if (l == subgroup_offset.size()) {
                    subgroup_offset.push_back(std::uint32_t(subgroup_faces.size()));
                    subgroup_faces.insert(subgroup_faces.end(), members.begin(), members.end());
                    subgroup_os.push_back(evaluate(members.data(), members.size(), g.vertex, n));
                }
                write(f, g.vertex, subgroup_os[l], g.orient);
            }
        }
    }

    /// Degenerate triangles borrow a good corner's space.
    void degenerate_corners() {
        // A degenerate triangle's corner takes the space of the first good corner on the same
        // welded vertex.
        if (!degenerate.empty()) {
            HugeVector<std::uint32_t> first(nv, UINT32_MAX);
            for (std::size_t e = nt * 3; e-- > 0;) {
                first[tri[e]] = good[e / 3] * 3 + std::uint32_t(e % 3);
            }
            for (std::uint32_t t : degenerate) {
                for (int c = 0; c < 3; ++c) {
                    const std::uint32_t w = rep[m.indices[t * 3 + std::size_t(c)]];
                    if (first[w] != UINT32_MAX) {
                        corner[t * 3 + std::size_t(c)] = corner[first[w]];
                    }
                }
            }
        }
    }

    /// Corners into output vertices.
    void emit_vertices() {
        // Corners become output vertices: corners of one input vertex with equal frames share it,
        // others are appended as copies.
        out.source_vertex.resize(nv);
        out.tangents.assign(nv * 4, 0.0f);
        out.normals.resize(nv * 3);
        out.indices.resize(nt_all * 3);
        HugeVector<std::uint32_t> next_copy(nv, UINT32_MAX);
        HugeVector<std::uint8_t> used(nv, 0);
        std::vector<std::uint8_t> fell_back(nv, 0);
        for (std::size_t v = 0; v < nv; ++v) {
            out.source_vertex[v] = std::uint32_t(v);
        }
        for (std::size_t k = 0; k < nt_all * 3; ++k) {
            const std::uint32_t v = m.indices[k];
            const Space &s = corner[k];
            const Vec3 n = unit_normal(v);
            Vec3 t = s.os;
            float w = s.orient ? 1.0f : -1.0f;
            const bool fallback = !s.assigned || !not_zero(t) || !finite(t);
            if (fallback) {
                // The reference leaves such corners at its default (1, 0, 0); dot3 gives them a
                // frame from the normal instead, and counts them.
                t = fallback_tangent(n);
                w = 1.0f;
            }
            std::uint32_t o = v;
            if (used[v]) {
                for (;;) {
                    const float *have = &out.tangents[std::size_t(o) * 4];
                    if (have[0] == t.x && have[1] == t.y && have[2] == t.z && have[3] == w) {
                        break;
                    }
                    if (next_copy[o] == UINT32_MAX) {
                        const std::uint32_t copy = std::uint32_t(out.source_vertex.size());
                        out.source_vertex.push_back(v);
                        out.tangents.resize(out.tangents.size() + 4);
                        next_copy.push_back(UINT32_MAX);
                        fell_back.push_back(0);
                        next_copy[o] = copy;
                        o = copy;
                        float *dst = &out.tangents[std::size_t(o) * 4];
                        dst[0] = t.x, dst[1] = t.y, dst[2] = t.z, dst[3] = w;
                        break;
                    }
                    o = next_copy[o];
                }
            } else {
                used[v] = 1;
                float *dst = &out.tangents[std::size_t(v) * 4];
                dst[0] = t.x, dst[1] = t.y, dst[2] = t.z, dst[3] = w;
            }
            out.indices[k] = o;
            fell_back[o] = fallback ? 1 : fell_back[o];
        }
        out.fallback_vertices = std::size_t(std::count(fell_back.begin(), fell_back.end(), 1));
        out.fallback = std::move(fell_back);
        const std::size_t total = out.source_vertex.size();
        out.normals.resize(total * 3);
        for (std::size_t o = 0; o < total; ++o) {
            std::memcpy(&out.normals[o * 3], &m.normals[std::size_t(out.source_vertex[o]) * 3], 12);
        }
        // Input vertices no triangle uses get a frame from their normal (not counted: nothing is
        // drawn with them).
        for (std::size_t v = 0; v < nv; ++v) {
            if (!used[v]) {
                const Vec3 t = fallback_tangent(unit_normal(std::uint32_t(v)));
                float *dst = &out.tangents[v * 4];
                dst[0] = t.x, dst[1] = t.y, dst[2] = t.z, dst[3] = 1.0f;
            }
        }
        out.split_vertices = total - nv;
    }

    const Prepared &m;
    Basis &out;
    const int threads;
    const std::size_t nv, nt_all;
    const float *given_n; // 3 a vertex: the normals as given
    const HugeVector<std::uint32_t> rep;
    HugeVector<std::uint32_t> tri;  // welded corner vertices of good triangles, 3 each
    HugeVector<std::uint32_t> good; // original triangle of each good triangle
    std::vector<std::uint32_t> degenerate;
    std::size_t nt = 0;
    HugeVector<TriInfo> info;
    HugeVector<Group> groups;
    HugeVector<std::uint32_t> group_faces;
    HugeVector<Space> corner;
};

} // namespace

void mikktspace(const Prepared &m, int threads, Basis &out) {
    MikkTSpace(m, threads, out).run();
}

} // namespace dot3::basis_detail
