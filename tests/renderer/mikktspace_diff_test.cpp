// Differential test of dot3's MikkTSpace against the npm reference (tests/support/oracle.hpp, one
// node process for the whole run): seeded meshes built with the features that break
// implementations, and seeded mutations of the real glTF files Debian's assimp-testmodels ships.
// Per corner where the reference produces a tangent: at most 0.01 degrees apart, the same w
// (tests/support/mikktspace_diff.hpp). Corners where the reference leaves its default (1,0,0) are
// skipped: dot3 builds a frame from the normal there on purpose (README, "Texture-space bases").
//
// Each test runs a fixed set of cases, then more seeds until its time is up:
//   DOT3_MIKK_DIFF_SECONDS  seconds per test (default 4); e.g. 600 for a long run
//   DOT3_MIKK_DIFF_SEED     first seed (default 1); a failure names the seed that shows it
// A disagreement is cut down to a few triangles and written as a GLB under the build folder's
// test-artifacts/mikktspace-diff/, ready to become a case of mikktspace_regression_test.

#include "gltf_builder.hpp"
#include "meshes.hpp"
#include "mikktspace_diff.hpp"
#include "oracle.hpp"

#include "dot3/scene.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <random>
#include <string>

namespace {

using dot3::test::TestMesh;
using Rng = std::mt19937;
namespace fs = std::filesystem;
constexpr float kPi = 3.14159265358979f;

double env_number(const char *name, double fallback) {
    const char *text = std::getenv(name);
    return text != nullptr && *text != '\0' ? std::atof(text) : fallback;
}

float uniform(Rng &rng, float lo, float hi) {
    return std::uniform_real_distribution<float>(lo, hi)(rng);
}
int between(Rng &rng, int lo, int hi) {
    return std::uniform_int_distribution<int>(lo, hi)(rng);
}
bool chance(Rng &rng, float p) {
    return uniform(rng, 0, 1) < p;
}

std::uint32_t add_vertex(TestMesh &m, const float p[3], const float n[3], const float uv[2]) {
    m.positions.insert(m.positions.end(), p, p + 3);
    m.normals.insert(m.normals.end(), n, n + 3);
    m.uvs.insert(m.uvs.end(), uv, uv + 2);
    return std::uint32_t(m.vertex_count() - 1);
}
// Appends vertex v of `from` to `to`; returns its index there.
std::uint32_t copy_vertex(TestMesh &to, const TestMesh &from, std::uint32_t v) {
    const float p[3] = {from.positions[v * 3], from.positions[v * 3 + 1],
                        from.positions[v * 3 + 2]};
    const float n[3] = {from.normals[v * 3], from.normals[v * 3 + 1], from.normals[v * 3 + 2]};
    const float uv[2] = {from.uvs[v * 2], from.uvs[v * 2 + 1]};
    return add_vertex(to, p, n, uv);
}
std::uint32_t copy_vertex(TestMesh &m, std::uint32_t v) {
    return copy_vertex(m, m, v);
}
std::uint32_t random_triangle(Rng &rng, const TestMesh &m) {
    return std::uint32_t(between(rng, 0, int(m.triangle_count()) - 1));
}

// ---- Base meshes ----------------------------------------------------------------------------

// A cap or a pole: `k` triangles around one centre (a cone of height h, flat when 0), its UVs a
// disc around the centre, a pole strip (the centre split per triangle, as a UV sphere's pole) or
// one pole vertex; optionally the wall below it, with its own UVs along a hard edge.
TestMesh fan(Rng &rng, std::string &what) {
    TestMesh m;
    const int k = between(rng, 3, 64);
    const float h = chance(rng, 0.3f) ? 0.0f : uniform(rng, 0.05f, 1.5f);
    const int mode = between(rng, 0, 2);
    const bool smooth_apex = chance(rng, 0.5f);
    what = "fan k=" + std::to_string(k) + " mode=" + std::to_string(mode);
    std::vector<float> angle(std::size_t(k) + 1), radius(std::size_t(k) + 1);
    for (int i = 0; i <= k; ++i) {
        angle[std::size_t(i)] =
            2 * kPi * (float(i) + uniform(rng, -0.3f, 0.3f) * float(i % k != 0)) / float(k);
        radius[std::size_t(i)] = i == k ? radius[0] : uniform(rng, 0.7f, 1.3f);
    }
    const float apex[3] = {0, 0, h};
    const float up[3] = {0, 0, 1};
    std::vector<std::uint32_t> ring, apexes;
    for (int i = 0; i <= k; ++i) {
        const float a = angle[std::size_t(i)], r = radius[std::size_t(i)];
        const float p[3] = {r * std::cos(a), r * std::sin(a), 0};
        const float l = std::sqrt(h * h + 1);
        const float n[3] = {std::cos(a) * h / l, std::sin(a) * h / l, 1 / l};
        const float uv_disc[2] = {0.5f + 0.5f * r * std::cos(a), 0.5f - 0.5f * r * std::sin(a)};
        const float uv_pole[2] = {float(i) / float(k), 0.1f};
        if (i < k || mode != 0) {
            ring.push_back(add_vertex(m, p, smooth_apex ? up : n, mode == 0 ? uv_disc : uv_pole));
        }
    }
    const float centre_uv[2] = {0.5f, mode == 0 ? 0.5f : 0.0f};
    const std::uint32_t centre = add_vertex(m, apex, up, centre_uv);
    for (int i = 0; i < k; ++i) {
        std::uint32_t c = centre;
        if (mode == 1) {
            const float uv[2] = {(float(i) + 0.5f) / float(k), 0.0f};
            c = add_vertex(m, apex, up, uv);
        }
        const std::uint32_t a = ring[std::size_t(i)];
        const std::uint32_t b =
            mode == 0 ? ring[std::size_t((i + 1) % k)] : ring[std::size_t(i + 1)];
        m.indices.insert(m.indices.end(), {c, a, b});
    }
    if (chance(rng, 0.5f)) {
        // The wall: a band of quads below the rim, u around and v down.
        std::vector<std::uint32_t> top, bottom;
        for (int i = 0; i <= k; ++i) {
            const float a = angle[std::size_t(i)], r = radius[std::size_t(i)];
            const float n[3] = {std::cos(a), std::sin(a), 0};
            const float pt[3] = {r * std::cos(a), r * std::sin(a), 0};
            const float pb[3] = {r * std::cos(a), r * std::sin(a), -1};
            const float ut[2] = {float(i) / float(k), 0.2f}, ub[2] = {float(i) / float(k), 1.0f};
            top.push_back(add_vertex(m, pt, n, ut));
            bottom.push_back(add_vertex(m, pb, n, ub));
        }
        for (std::size_t i = 0; i < std::size_t(k); ++i) {
            m.indices.insert(m.indices.end(), {top[i], bottom[i], top[i + 1]});
            m.indices.insert(m.indices.end(), {top[i + 1], bottom[i], bottom[i + 1]});
        }
        what += " +wall";
    }
    return m;
}

// A plane with one of several UV maps: standard, mirrored about x = 0 (two islands sharing the
// seam's vertices), rotated, sheared, or folded in v.
TestMesh mapped_plane(Rng &rng, std::string &what) {
    const int n = between(rng, 1, 12);
    const int map = between(rng, 0, 4);
    const float turn = uniform(rng, 0, 2 * kPi), shear = uniform(rng, -3, 3);
    what = "plane n=" + std::to_string(n) + " map=" + std::to_string(map);
    return dot3::test::plane(n, [&](float x, float y, float &u, float &v) {
        switch (map) {
        case 1: u = std::fabs(x); break;
        case 2: {
            const float u0 = u - 0.5f, v0 = v - 0.5f;
            u = std::cos(turn) * u0 - std::sin(turn) * v0;
            v = std::sin(turn) * u0 + std::cos(turn) * v0;
            break;
        }
        case 3: u += shear * v; break;
        case 4: v = std::fabs(y); break;
        default: break;
        }
    });
}

TestMesh base_mesh(Rng &rng, std::string &what) {
    TestMesh m;
    switch (between(rng, 0, 5)) {
    case 0:
    case 1: m = fan(rng, what); break;
    case 2: {
        const int s = between(rng, 3, 64), r = between(rng, 2, 24);
        what = "sphere " + std::to_string(s) + "x" + std::to_string(r);
        m = dot3::test::sphere(s, r);
        break;
    }
    case 3: m = mapped_plane(rng, what); break;
    case 4: {
        const int s = between(rng, 3, 40), r = between(rng, 3, 20);
        what = "torus " + std::to_string(s) + "x" + std::to_string(r);
        m = dot3::test::torus(s, r);
        break;
    }
    default: {
        const int s = between(rng, 3, 40), r = between(rng, 1, 6);
        what = "cylinder " + std::to_string(s) + "x" + std::to_string(r);
        m = dot3::test::cylinder(s, r);
        break;
    }
    }
    if (chance(rng, 0.5f)) {
        dot3::test::transform(m, uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, 0.01f, 1),
                              uniform(rng, 0, 2 * kPi), uniform(rng, 0.01f, 100),
                              uniform(rng, 0.01f, 100), uniform(rng, 0.01f, 100));
        what += " transformed";
    }
    return m;
}

// ---- Mutations --------------------------------------------------------------------------------

// Each one changes a random part of the mesh in one way that breaks implementations.
struct Mutation {
    const char *name;
    std::function<void(TestMesh &, Rng &)> apply;
};

// Corners of a few random triangles that use vertex v move to `to`.
void redirect_some(TestMesh &m, Rng &rng, std::uint32_t v, std::uint32_t to) {
    for (auto &i : m.indices) {
        if (i == v && chance(rng, 0.5f)) {
            i = to;
        }
    }
}

std::uint32_t some_vertices(const TestMesh &m, Rng &rng) {
    return std::uint32_t(
        std::max<std::size_t>(1, m.vertex_count() / std::size_t(between(rng, 3, 20))));
}
std::uint32_t some_triangles(const TestMesh &m, Rng &rng) {
    return std::uint32_t(
        std::max<std::size_t>(1, m.triangle_count() / std::size_t(between(rng, 3, 20))));
}

const std::vector<Mutation> &mutations() {
    static const std::vector<Mutation> kList = {
        {"near-duplicate positions (1 ulp)",
         [](TestMesh &m, Rng &rng) {
             for (std::uint32_t i = some_vertices(m, rng); i-- > 0;) {
                 const auto v = std::uint32_t(between(rng, 0, int(m.vertex_count()) - 1));
                 const std::uint32_t copy = copy_vertex(m, v);
                 float &x = m.positions[copy * 3 + std::size_t(between(rng, 0, 2))];
                 x = std::nextafter(x, chance(rng, 0.5f) ? INFINITY : -INFINITY);
                 redirect_some(m, rng, v, copy);
             }
         }},
        {"equal positions, other UVs",
         [](TestMesh &m, Rng &rng) {
             for (std::uint32_t i = some_vertices(m, rng); i-- > 0;) {
                 const auto v = std::uint32_t(between(rng, 0, int(m.vertex_count()) - 1));
                 const std::uint32_t copy = copy_vertex(m, v);
                 const float step = chance(rng, 0.5f) ? 1e-6f : uniform(rng, -0.5f, 0.5f);
                 m.uvs[copy * 2 + std::size_t(between(rng, 0, 1))] += step;
                 redirect_some(m, rng, v, copy);
             }
         }},
        {"zero UV area beside valid triangles",
         [](TestMesh &m, Rng &rng) {
             for (std::uint32_t i = some_triangles(m, rng); i-- > 0;) {
                 const std::uint32_t t = random_triangle(rng, m);
                 const int c = between(rng, 0, 2);
                 std::uint32_t *tri = &m.indices[t * 3];
                 const std::uint32_t a = tri[c], b = tri[(c + 1) % 3], d = tri[(c + 2) % 3];
                 const std::uint32_t copy = copy_vertex(m, a);
                 const bool on_corner = chance(rng, 0.5f);
                 for (int k = 0; k < 2; ++k) {
                     // On another corner's UV, or on the line between the other two (collinear).
                     m.uvs[copy * 2 + std::size_t(k)] =
                         on_corner ? m.uvs[b * 2 + std::size_t(k)]
                                   : 0.5f * (m.uvs[b * 2 + std::size_t(k)] +
                                             m.uvs[d * 2 + std::size_t(k)]);
                 }
                 m.indices[t * 3 + std::size_t(c)] = copy;
             }
         }},
        {"near-degenerate UV triangles",
         [](TestMesh &m, Rng &rng) {
             for (std::uint32_t i = some_triangles(m, rng); i-- > 0;) {
                 const std::uint32_t t = random_triangle(rng, m);
                 const int c = between(rng, 0, 2);
                 const std::uint32_t a = m.indices[t * 3 + std::size_t(c)],
                                     b = m.indices[t * 3 + std::size_t((c + 1) % 3)],
                                     d = m.indices[t * 3 + std::size_t((c + 2) % 3)];
                 const std::uint32_t copy = copy_vertex(m, a);
                 const float s = uniform(rng, 0, 1), e = std::pow(10.0f, uniform(rng, -9, -3));
                 const float du = m.uvs[d * 2] - m.uvs[b * 2],
                             dv = m.uvs[d * 2 + 1] - m.uvs[b * 2 + 1];
                 m.uvs[copy * 2] = m.uvs[b * 2] + s * du - e * dv;
                 m.uvs[copy * 2 + 1] = m.uvs[b * 2 + 1] + s * dv + e * du;
                 m.indices[t * 3 + std::size_t(c)] = copy;
             }
         }},
        {"zero-area geometric triangles",
         [](TestMesh &m, Rng &rng) {
             for (std::uint32_t i = some_triangles(m, rng); i-- > 0;) {
                 const std::uint32_t t = random_triangle(rng, m);
                 const std::uint32_t a = m.indices[t * 3], b = m.indices[t * 3 + 1];
                 std::uint32_t third;
                 switch (between(rng, 0, 2)) {
                 case 0: // collinear: a vertex on the edge's midpoint, with its own UV
                     third = copy_vertex(m, a);
                     for (int k = 0; k < 3; ++k) {
                         m.positions[third * 3 + std::size_t(k)] =
                             0.5f * (m.positions[a * 3 + std::size_t(k)] +
                                     m.positions[b * 3 + std::size_t(k)]);
                     }
                     m.uvs[third * 2] += uniform(rng, -0.2f, 0.2f);
                     break;
                 case 1: // two corners at one position, the copy with another UV
                     third = copy_vertex(m, a);
                     m.uvs[third * 2 + 1] += uniform(rng, -0.2f, 0.2f);
                     break;
                 default: // a repeated index
                     third = a;
                     break;
                 }
                 const std::size_t at = std::size_t(random_triangle(rng, m)) * 3;
                 m.indices.insert(m.indices.begin() + std::ptrdiff_t(at), {a, b, third});
             }
         }},
        {"slivers",
         [](TestMesh &m, Rng &rng) {
             for (std::uint32_t i = some_triangles(m, rng); i-- > 0;) {
                 const std::uint32_t t = random_triangle(rng, m);
                 const std::uint32_t a = m.indices[t * 3], b = m.indices[t * 3 + 1],
                                     c = m.indices[t * 3 + 2];
                 const std::uint32_t copy = copy_vertex(m, c);
                 const float s = uniform(rng, 0.1f, 0.9f),
                             e = std::pow(10.0f, uniform(rng, -6, -2));
                 for (int k = 0; k < 3; ++k) {
                     const float on = m.positions[a * 3 + std::size_t(k)] +
                                      s * (m.positions[b * 3 + std::size_t(k)] -
                                           m.positions[a * 3 + std::size_t(k)]);
                     m.positions[copy * 3 + std::size_t(k)] =
                         on + e * (m.positions[c * 3 + std::size_t(k)] - on);
                 }
                 m.indices[t * 3 + 2] = copy;
             }
         }},
        {"mirrored UV islands sharing edges",
         [](TestMesh &m, Rng &rng) {
             const int axis = between(rng, 0, 1);
             const float at = uniform(rng, 0.2f, 0.8f);
             for (std::size_t v = 0; v < m.vertex_count(); ++v) {
                 float &x = m.uvs[v * 2 + std::size_t(axis)];
                 x = x > at ? 2 * at - x : x;
             }
         }},
        {"non-unit normals",
         [](TestMesh &m, Rng &rng) {
             const bool all = chance(rng, 0.5f);
             for (std::size_t v = 0; v < m.vertex_count(); ++v) {
                 if (all || chance(rng, 0.3f)) {
                     const float s = std::pow(2.0f, uniform(rng, -3, 3));
                     for (int k = 0; k < 3; ++k) {
                         m.normals[v * 3 + std::size_t(k)] *= s;
                     }
                 }
             }
         }},
        {"non-orthogonal normals",
         [](TestMesh &m, Rng &rng) {
             const float tilt = uniform(rng, 0.01f, 0.8f);
             for (float &x : m.normals) {
                 x += uniform(rng, -tilt, tilt);
             }
         }},
        {"quantized normals (8-bit snorm)",
         [](TestMesh &m, Rng &) {
             for (float &x : m.normals) {
                 x = std::max(-1.0f, std::round(x * 127.0f) / 127.0f);
             }
         }},
        {"repeated and reversed triangles",
         [](TestMesh &m, Rng &rng) {
             for (std::uint32_t i = some_triangles(m, rng); i-- > 0;) {
                 const std::uint32_t t = random_triangle(rng, m);
                 std::uint32_t tri[3] = {m.indices[t * 3], m.indices[t * 3 + 1],
                                         m.indices[t * 3 + 2]};
                 if (chance(rng, 0.5f)) {
                     std::swap(tri[1], tri[2]);
                 }
                 m.indices.insert(m.indices.end(), tri, tri + 3);
             }
         }},
        {"shuffled triangles and corners",
         [](TestMesh &m, Rng &rng) {
             std::vector<std::array<std::uint32_t, 3>> tris(m.triangle_count());
             for (std::size_t t = 0; t < tris.size(); ++t) {
                 const int r = between(rng, 0, 2);
                 for (int c = 0; c < 3; ++c) {
                     tris[t][std::size_t(c)] = m.indices[t * 3 + std::size_t((c + r) % 3)];
                 }
             }
             std::shuffle(tris.begin(), tris.end(), rng);
             for (std::size_t t = 0; t < tris.size(); ++t) {
                 std::copy(tris[t].begin(), tris[t].end(), &m.indices[t * 3]);
             }
         }},
    };
    return kList;
}

// Applies 1 to `most` random mutations; returns their names.
std::string mutate(TestMesh &m, Rng &rng, int most) {
    std::string names;
    for (int i = between(rng, 1, most); i-- > 0;) {
        const Mutation &mu = mutations()[std::size_t(between(rng, 0, int(mutations().size()) - 1))];
        mu.apply(m, rng);
        names += std::string(names.empty() ? "" : ", ") + mu.name;
    }
    return names;
}

// ---- The run ------------------------------------------------------------------------------------

class Harness {
  public:
    explicit Harness(const char *name) : name_(name) {}

    // Checks one case; a disagreement is minimized, written out and reported.
    void check(const TestMesh &m, const std::string &what, std::uint32_t seed) {
        const dot3::test::MikkDiff d = dot3::test::diff_mikktspace(m, reference_);
        ++cases_;
        compared_ += d.compared;
        skipped_ += d.reference_default + d.reference_zero;
        max_ = std::max(max_, d.max_degrees);
        if (!d.error.empty()) {
            ADD_FAILURE() << what << " (seed " << seed << "): " << d.error;
            return;
        }
        if (d.agrees()) {
            return;
        }
        ++failures_;
        std::string where = "(not written: only the first few are)";
        if (failures_ <= kWrittenFailures) {
            const TestMesh small = dot3::test::minimize_disagreement(m, reference_);
            where = std::string(DOT3_TEST_ARTIFACTS) + "/mikktspace-diff/" + name_ + "-seed" +
                    std::to_string(seed) + ".glb";
            if (!dot3::test::write_mesh_glb(small, where)) {
                where += " (could not be written)";
            }
            where += " (" + std::to_string(small.triangle_count()) + " triangles: " +
                     dot3::test::describe(dot3::test::diff_mikktspace(small, reference_)) + ")";
        }
        ADD_FAILURE() << what << " (seed " << seed << ", " << m.triangle_count()
                      << " triangles): " << dot3::test::describe(d)
                      << "\n  minimal case: " << where;
    }

    ~Harness() {
        std::printf("%s: %zu cases, %zu corners compared, %zu skipped (reference default), max "
                    "%.5f deg, %zu disagreeing cases\n",
                    name_, cases_, compared_, skipped_, max_, failures_);
    }

  private:
    static constexpr std::size_t kWrittenFailures = 8;
    const char *name_;
    dot3::test::ReferenceServer reference_;
    std::size_t cases_ = 0, compared_ = 0, skipped_ = 0, failures_ = 0;
    double max_ = 0;
};

// Runs `one(seed)` for at least `minimum` seeds, then more until the time is up.
void for_seeds(int minimum, const std::function<void(std::uint32_t)> &one) {
    const auto seconds = env_number("DOT3_MIKK_DIFF_SECONDS", 4);
    const auto first = std::uint32_t(env_number("DOT3_MIKK_DIFF_SEED", 1));
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    for (std::uint32_t seed = first;; ++seed) {
        if (int(seed - first) >= minimum && std::chrono::steady_clock::now() >= end) {
            break;
        }
        one(seed);
        if (::testing::Test::HasFatalFailure()) {
            break;
        }
    }
}

TEST(MikktspaceDiff, GeneratedMeshesAgreeWithTheReference) {
    Harness h("generated");
    for_seeds(60, [&](std::uint32_t seed) {
        Rng rng(seed);
        std::string what;
        TestMesh m = base_mesh(rng, what);
        // A quarter of the cases are the base mesh alone.
        if (!chance(rng, 0.25f)) {
            what += ": " + mutate(m, rng, 4);
        }
        h.check(m, what, seed);
    });
}

// The triangle primitives with normals and UVs of every glTF the package ships.
std::vector<std::pair<std::string, TestMesh>> real_meshes() {
    std::vector<std::pair<std::string, TestMesh>> out;
    const fs::path root = "/usr/share/assimp/models/glTF2";
    std::vector<fs::path> files;
    for (const auto &entry : fs::recursive_directory_iterator(root)) {
        const auto ext = entry.path().extension();
        if (entry.is_regular_file() && (ext == ".gltf" || ext == ".glb")) {
            files.push_back(entry.path());
        }
    }
    std::sort(files.begin(), files.end());
    const auto read = [](const fs::path &p) {
        std::ifstream in(p, std::ios::binary);
        return std::vector<std::uint8_t>{std::istreambuf_iterator<char>(in),
                                         std::istreambuf_iterator<char>()};
    };
    for (const fs::path &file : files) {
        dot3::FileMap beside;
        for (const auto &entry : fs::directory_iterator(file.parent_path())) {
            if (entry.is_regular_file() && entry.path() != file) {
                beside.emplace(entry.path().filename().string(), read(entry.path()));
            }
        }
        auto scene = dot3::load_gltf(read(file), beside);
        if (!scene) {
            continue; // the package's broken cases
        }
        for (std::size_t i = 0; i < scene->primitives.size(); ++i) {
            const dot3::Primitive &p = scene->primitives[i];
            if (p.normals.empty() || p.uvs.empty() || p.indices.empty()) {
                continue;
            }
            TestMesh m{p.positions, p.normals, p.uvs[0], p.indices};
            out.emplace_back(fs::relative(file, root).string() + " #" + std::to_string(i),
                             std::move(m));
        }
    }
    return out;
}

// At most `limit` consecutive triangles of the mesh, from a random start, with the vertices they
// use.
TestMesh window(const TestMesh &m, Rng &rng, std::size_t limit) {
    const std::size_t count = std::min(limit, m.triangle_count());
    const std::size_t start = std::size_t(between(rng, 0, int(m.triangle_count() - count)));
    std::vector<std::uint32_t> remap(m.vertex_count(), UINT32_MAX);
    TestMesh out;
    for (std::size_t k = start * 3; k < (start + count) * 3; ++k) {
        const std::uint32_t v = m.indices[k];
        if (remap[v] == UINT32_MAX) {
            remap[v] = copy_vertex(out, m, v);
        }
        out.indices.push_back(remap[v]);
    }
    return out;
}

TEST(MikktspaceDiff, MutatedRealMeshesAgreeWithTheReference) {
    const auto meshes = real_meshes();
    ASSERT_FALSE(meshes.empty())
        << "no glTF under /usr/share/assimp/models/glTF2: scripts/test installs assimp-testmodels";
    Harness h("real");
    // Every primitive once as it is (its first window), then mutated ones.
    for_seeds(int(meshes.size()) * 2, [&](std::uint32_t seed) {
        Rng rng(seed);
        const auto &[name, mesh] = meshes[seed % meshes.size()];
        TestMesh m = window(mesh, rng, 3000);
        std::string what = name;
        if (seed / meshes.size() % 2 == 1 || seed >= 2 * meshes.size()) {
            what += ": " + mutate(m, rng, 3);
        }
        h.check(m, what, seed);
    });
}

} // namespace
