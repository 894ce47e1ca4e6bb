// Texture-space bases: analytic checks of the seed method and shared behaviour of both methods.

#include "dot3/basis.hpp"

#include "meshes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

namespace {

using dot3::Basis;
using dot3::BasisMethod;
using dot3::BasisOptions;
using dot3::test::TestMesh;

constexpr float kEps = 1e-5f;

Basis compute(const TestMesh &m, BasisMethod method, bool anisotropic = false) {
    BasisOptions o;
    o.method = method;
    o.anisotropic = anisotropic;
    auto r = dot3::compute_basis({m.positions, m.normals, m.uvs, m.indices}, o);
    EXPECT_TRUE(r) << (r ? "" : r.error().message);
    return r ? std::move(r.value()) : Basis{};
}

void expect_tangent(const Basis &b, std::size_t v, float x, float y, float z, float w,
                    float eps = kEps) {
    ASSERT_LT(v * 4 + 3, b.tangents.size());
    EXPECT_NEAR(b.tangents[v * 4], x, eps) << "vertex " << v;
    EXPECT_NEAR(b.tangents[v * 4 + 1], y, eps) << "vertex " << v;
    EXPECT_NEAR(b.tangents[v * 4 + 2], z, eps) << "vertex " << v;
    EXPECT_EQ(b.tangents[v * 4 + 3], w) << "vertex " << v;
}

void expect_all_finite_unit(const Basis &b) {
    for (std::size_t v = 0; v < b.tangents.size() / 4; ++v) {
        const float *t = &b.tangents[v * 4];
        ASSERT_TRUE(std::isfinite(t[0]) && std::isfinite(t[1]) && std::isfinite(t[2])) << v;
        EXPECT_NEAR(std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]), 1.0f, 1e-4f) << v;
        EXPECT_TRUE(t[3] == 1.0f || t[3] == -1.0f) << v;
    }
}

class BothMethods : public ::testing::TestWithParam<BasisMethod> {};
INSTANTIATE_TEST_SUITE_P(Basis, BothMethods,
                         ::testing::Values(BasisMethod::seed, BasisMethod::mikktspace),
                         [](const auto &p) {
                             return p.param == BasisMethod::seed ? "Seed" : "Mikktspace";
                         });

TEST_P(BothMethods, StandardGltfMappingIsPlusXWithPositiveW) {
    const TestMesh m = dot3::test::plane(3);
    const Basis b = compute(m, GetParam());
    ASSERT_EQ(b.source_vertex.size(), m.vertex_count());
    EXPECT_EQ(b.split_vertices, 0u);
    for (std::size_t v = 0; v < m.vertex_count(); ++v) {
        expect_tangent(b, v, 1, 0, 0, 1);
    }
    for (const auto &f : b.triangles) {
        EXPECT_EQ(f.handedness, 1);
        EXPECT_NEAR(f.stretch, 1.0f, kEps);
        EXPECT_NEAR(f.skew_degrees, 90.0f, 5e-3f);
        EXPECT_FALSE(f.uv_degenerate);
        EXPECT_FALSE(f.geometry_degenerate);
    }
}

TEST_P(BothMethods, MirroredUvFlipsHandedness) {
    // u = (1 - x) / 2: the texture runs backwards along x.
    const TestMesh m =
        dot3::test::plane(2, [](float x, float, float &u, float &) { u = (1 - x) / 2; });
    const Basis b = compute(m, GetParam());
    for (std::size_t v = 0; v < m.vertex_count(); ++v) {
        expect_tangent(b, v, -1, 0, 0, -1);
    }
    for (const auto &f : b.triangles) {
        EXPECT_EQ(f.handedness, -1);
    }
    // glTF: bitangent = cross(N, T) * w = cross(+Z, -X) * -1 = +Y, toward decreasing v.
}

TEST_P(BothMethods, UvRotated90DegreesTurnsTheTangent) {
    // u = (1 - y) / 2, v = (1 - x) / 2: texture u runs down the plane, v right to left.
    const TestMesh m = dot3::test::plane(2, [](float x, float y, float &u, float &v) {
        u = (1 - y) / 2;
        v = (1 - x) / 2;
    });
    const Basis b = compute(m, GetParam());
    // s = u grows toward -y; t = 1 - v grows toward +x. S = -Y, T = +X, S x T = +Z: unmirrored.
    for (std::size_t v = 0; v < m.vertex_count(); ++v) {
        expect_tangent(b, v, 0, -1, 0, 1);
    }
}

TEST_P(BothMethods, MissingUvsIsUvMissingError) {
    TestMesh m = dot3::test::plane(1);
    m.uvs.clear();
    BasisOptions o;
    o.method = GetParam();
    auto r = dot3::compute_basis({m.positions, m.normals, m.uvs, m.indices}, o);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, dot3::ErrorCode::unusable);
    EXPECT_NE(r.error().message.find("uv_missing"), std::string::npos);
}

TEST_P(BothMethods, IndexOutOfRangeIsTypedError) {
    TestMesh m = dot3::test::plane(1);
    m.indices[4] = 99;
    BasisOptions o;
    o.method = GetParam();
    auto r = dot3::compute_basis({m.positions, m.normals, m.uvs, m.indices}, o);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, dot3::ErrorCode::unusable);
    EXPECT_NE(r.error().message.find("index_out_of_range"), std::string::npos);
    EXPECT_NE(r.error().message.find("indices[4]"), std::string::npos);
}

TEST_P(BothMethods, DegenerateTrianglesGiveNoNanAndCountFallbacks) {
    TestMesh m = dot3::test::plane(1);
    // Append: a zero-area triangle (collinear), a zero-UV-area triangle, and an isolated
    // triangle whose three corners coincide.
    const auto add = [&](std::initializer_list<float> p, std::initializer_list<float> uv) {
        const std::uint32_t base = std::uint32_t(m.vertex_count());
        m.positions.insert(m.positions.end(), p);
        m.uvs.insert(m.uvs.end(), uv);
        for (int i = 0; i < 3; ++i) {
            m.normals.insert(m.normals.end(), {0, 0, 1});
        }
        m.indices.insert(m.indices.end(), {base, base + 1, base + 2});
    };
    add({0, 0, 1, 1, 0, 1, 2, 0, 1}, {0, 0, 0.5f, 0.5f, 1, 0});             // collinear
    add({0, 0, 2, 1, 0, 2, 0, 1, 2}, {0.3f, 0.3f, 0.3f, 0.3f, 0.3f, 0.3f}); // zero UV area
    add({5, 5, 5, 5, 5, 5, 5, 5, 5}, {0, 0, 1, 0, 0, 1});                   // a point
    const Basis b = compute(m, GetParam());
    expect_all_finite_unit(b);
    const auto &facts = b.triangles;
    ASSERT_EQ(facts.size(), 5u);
    EXPECT_TRUE(facts[2].geometry_degenerate);
    EXPECT_TRUE(facts[3].uv_degenerate);
    EXPECT_TRUE(facts[4].geometry_degenerate);
    EXPECT_EQ(facts[2].handedness, 0);
    EXPECT_EQ(facts[3].handedness, 0);
    // The nine corners of the bad triangles have no valid contribution.
    EXPECT_GE(b.fallback_vertices, 3u);
    EXPECT_LE(b.fallback_vertices, 9u);
    // The good quad is untouched.
    for (std::size_t v = 0; v < 4; ++v) {
        expect_tangent(b, v, 1, 0, 0, 1);
    }
}

TEST_P(BothMethods, NoNormalsMakesFlatNormals) {
    TestMesh m = dot3::test::plane(2);
    m.normals.clear();
    const Basis b = compute(m, GetParam());
    EXPECT_TRUE(b.flat_normals);
    ASSERT_EQ(b.source_vertex.size() % 3, 0u);
    for (std::size_t v = 0; v < b.normals.size() / 3; ++v) {
        EXPECT_NEAR(b.normals[v * 3 + 2], 1.0f, kEps);
        expect_tangent(b, v, 1, 0, 0, 1);
    }
    // Every output vertex maps back to a vertex of the input.
    for (auto s : b.source_vertex) {
        EXPECT_LT(s, m.vertex_count());
    }
}

TEST_P(BothMethods, CylinderTangentsFollowTheCircumference) {
    const TestMesh m = dot3::test::cylinder(48, 3);
    const Basis b = compute(m, GetParam());
    expect_all_finite_unit(b);
    for (std::size_t o = 0; o < b.source_vertex.size(); ++o) {
        const std::size_t v = b.source_vertex[o];
        const float x = m.positions[v * 3], z = m.positions[v * 3 + 2];
        // d/da (sin a, y, cos a) = (cos a, 0, -sin a) = (z, 0, -x)
        expect_tangent(b, o, z, 0, -x, 1, 2e-3f);
    }
}

TEST(Basis, SeedAnisotropicMappingKeepsMagnitudes) {
    // u = x (scale 2 over [-1,1] -> [ -1, 1 ]... ) : u = x + 1, v = (1 - y) / 4.
    // s = u grows 1 per unit x: |S| = |dP/ds| = 1. t = 1 - v grows 1/4 per unit y: |T| = 4.
    const TestMesh m = dot3::test::plane(2, [](float x, float y, float &u, float &v) {
        u = x + 1;
        v = (1 - y) / 4;
    });
    const Basis b = compute(m, BasisMethod::seed, true);
    ASSERT_EQ(b.magnitudes.size(), m.vertex_count() * 2);
    for (std::size_t v = 0; v < m.vertex_count(); ++v) {
        expect_tangent(b, v, 1, 0, 0, 1);
        EXPECT_NEAR(b.magnitudes[v * 2], 1.0f, kEps);
        EXPECT_NEAR(b.magnitudes[v * 2 + 1], 4.0f, kEps);
    }
    for (const auto &f : b.triangles) {
        EXPECT_NEAR(f.stretch, 0.25f, kEps);
    }
}

TEST(Basis, SeedSkewedMappingReportsTheAngle) {
    // s = (x + y) / 2, t = y / 2 -> P = (2s - 2t, 2t): S = (2, 0), T = (-2, 2); angle 135 degrees.
    const TestMesh m = dot3::test::plane(2, [](float x, float y, float &u, float &v) {
        u = (x + y) / 2;
        v = 1 - y / 2;
    });
    const Basis b = compute(m, BasisMethod::seed);
    for (std::size_t v = 0; v < m.vertex_count(); ++v) {
        expect_tangent(b, v, 1, 0, 0, 1);
    }
    for (const auto &f : b.triangles) {
        EXPECT_NEAR(f.skew_degrees, 135.0f, 5e-3f);
        EXPECT_NEAR(f.stretch, 1.0f / std::sqrt(2.0f), 1e-5f);
    }
}

TEST(Basis, SeedSplitsSharedVerticesAtAMirrorSeam) {
    // Two quads sharing the edge x = 0; the right one's texture is mirrored (u = |x|).
    TestMesh m = dot3::test::plane(2, [](float x, float y, float &u, float &v) {
        u = std::fabs(x);
        v = (1 - y) / 2;
    });
    // Left half: u decreases with x (u = -x): mirrored; right half: standard.
    const Basis b = compute(m, BasisMethod::seed);
    // The seam column x = 0 has 3 vertices, used from both sides: each gets a copy.
    EXPECT_EQ(b.split_vertices, 3u);
    ASSERT_EQ(b.source_vertex.size(), m.vertex_count() + 3);
    for (std::size_t t = 0; t < m.triangle_count(); ++t) {
        // Centroid side decides the expected frame.
        float cx = 0;
        for (int c = 0; c < 3; ++c) {
            cx += m.positions[m.indices[t * 3 + c] * 3];
        }
        const bool right = cx > 0;
        EXPECT_EQ(b.triangles[t].handedness, right ? 1 : -1);
        for (int c = 0; c < 3; ++c) {
            const std::uint32_t o = b.indices[t * 3 + c];
            expect_tangent(b, o, right ? 1.0f : -1.0f, 0, 0, right ? 1.0f : -1.0f);
        }
    }
}

TEST(Basis, MikktspaceAlsoSplitsAtAMirrorSeam) {
    TestMesh m = dot3::test::plane(2, [](float x, float y, float &u, float &v) {
        u = std::fabs(x);
        v = (1 - y) / 2;
    });
    const Basis b = compute(m, BasisMethod::mikktspace);
    EXPECT_EQ(b.split_vertices, 3u);
    for (std::size_t t = 0; t < m.triangle_count(); ++t) {
        float cx = 0;
        for (int c = 0; c < 3; ++c) {
            cx += m.positions[m.indices[t * 3 + c] * 3];
        }
        const bool right = cx > 0;
        for (int c = 0; c < 3; ++c) {
            expect_tangent(b, b.indices[t * 3 + c], right ? 1.0f : -1.0f, 0, 0,
                           right ? 1.0f : -1.0f);
        }
    }
}

TEST(Basis, MikktspaceDoesNotDependOnIndexing) {
    const TestMesh indexed = dot3::test::sphere(12, 8);
    TestMesh soup;
    for (std::uint32_t i : indexed.indices) {
        soup.positions.insert(soup.positions.end(), &indexed.positions[i * 3],
                              &indexed.positions[i * 3 + 3]);
        soup.normals.insert(soup.normals.end(), &indexed.normals[i * 3],
                            &indexed.normals[i * 3 + 3]);
        soup.uvs.insert(soup.uvs.end(), &indexed.uvs[i * 2], &indexed.uvs[i * 2 + 2]);
        soup.indices.push_back(std::uint32_t(soup.indices.size()));
    }
    const Basis a = compute(indexed, BasisMethod::mikktspace);
    const Basis b = compute(soup, BasisMethod::mikktspace);
    for (std::size_t k = 0; k < indexed.indices.size(); ++k) {
        for (int i = 0; i < 4; ++i) {
            EXPECT_EQ(a.tangents[a.indices[k] * 4 + i], b.tangents[b.indices[k] * 4 + i])
                << "corner " << k;
        }
    }
}

TEST(Basis, TriangleFactsOfASingleTriangle) {
    const float p[9] = {0, 0, 0, 2, 0, 0, 0, 1, 0};
    const float uv[6] = {0, 1, 1, 1, 0, 0}; // u along x (2 units = 1 u), t = 1 - v along y
    const float n[3] = {0, 0, 1};
    const auto f = dot3::triangle_facts(p, p + 3, p + 6, uv, uv + 2, uv + 4, n);
    EXPECT_EQ(f.handedness, 1);
    EXPECT_NEAR(f.geometric_area, 1.0f, kEps);
    EXPECT_NEAR(f.uv_area, 0.5f, kEps);
    EXPECT_NEAR(f.stretch, 2.0f, kEps); // |S| = 2, |T| = 1
    EXPECT_NEAR(f.skew_degrees, 90.0f, 5e-3f);
    // Seen from behind (normal -Z) the same mapping is mirrored.
    const float back[3] = {0, 0, -1};
    EXPECT_EQ(dot3::triangle_facts(p, p + 3, p + 6, uv, uv + 2, uv + 4, back).handedness, -1);
}

} // namespace

namespace {

// A torus large enough that every parallel pass splits (more triangles, vertices and MikkTSpace
// groups than basis_detail::kParallelMinimum), with u mirrored past 0.5 so seams split vertices.
dot3::test::TestMesh large_mirrored_torus() {
    auto m = dot3::test::torus(300, 150);
    for (std::size_t v = 0; v < m.uvs.size() / 2; ++v) {
        if (m.uvs[v * 2] > 0.5f) {
            m.uvs[v * 2] = 1.0f - m.uvs[v * 2];
        }
    }
    return m;
}

template <class T> bool same_bits(const std::vector<T> &a, const std::vector<T> &b) {
    return a.size() == b.size() &&
           (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

} // namespace

TEST_P(BothMethods, ThreadsGiveBitIdenticalBases) {
    const auto m = large_mirrored_torus();
    BasisOptions one;
    one.method = GetParam();
    auto a = compute_basis({m.positions, m.normals, m.uvs, m.indices}, one);
    ASSERT_TRUE(a) << a.error().message;
    ASSERT_GT(a->split_vertices, 0u); // the seam split vertices
    for (int threads : {2, 3}) {
        BasisOptions o = one;
        o.threads = threads;
        auto b = compute_basis({m.positions, m.normals, m.uvs, m.indices}, o);
        ASSERT_TRUE(b) << b.error().message;
        EXPECT_TRUE(same_bits(a->tangents, b->tangents)) << threads << " threads";
        EXPECT_TRUE(same_bits(a->normals, b->normals)) << threads << " threads";
        EXPECT_EQ(a->indices, b->indices) << threads << " threads";
        EXPECT_EQ(a->source_vertex, b->source_vertex) << threads << " threads";
        EXPECT_EQ(a->fallback, b->fallback) << threads << " threads";
        EXPECT_EQ(a->fallback_vertices, b->fallback_vertices);
        ASSERT_EQ(a->triangles.size(), b->triangles.size());
        for (std::size_t t = 0; t < a->triangles.size(); ++t) {
            const auto &x = a->triangles[t], &y = b->triangles[t];
            ASSERT_TRUE(x.handedness == y.handedness && x.stretch == y.stretch &&
                        x.skew_degrees == y.skew_degrees && x.geometric_area == y.geometric_area &&
                        x.uv_area == y.uv_area && x.uv_degenerate == y.uv_degenerate &&
                        x.geometry_degenerate == y.geometry_degenerate)
                << "triangle " << t << ", " << threads << " threads";
        }
    }
}

// Without the facts MikkTSpace makes the unit normals itself, after its passes: the same bits,
// from NORMALs of length 2.5 too.
TEST_P(BothMethods, WithoutTriangleFactsTheBasesAreTheSame) {
    auto m = large_mirrored_torus();
    for (float &n : m.normals) {
        n *= 2.5f;
    }
    BasisOptions o;
    o.method = GetParam();
    auto a = compute_basis({m.positions, m.normals, m.uvs, m.indices}, o);
    o.triangle_facts = false;
    auto b = compute_basis({m.positions, m.normals, m.uvs, m.indices}, o);
    ASSERT_TRUE(a && b);
    EXPECT_EQ(a->triangles.size(), m.indices.size() / 3);
    EXPECT_TRUE(b->triangles.empty());
    EXPECT_TRUE(same_bits(a->tangents, b->tangents));
    EXPECT_TRUE(same_bits(a->normals, b->normals));
    EXPECT_EQ(a->indices, b->indices);
    EXPECT_EQ(a->source_vertex, b->source_vertex);
    EXPECT_EQ(a->fallback, b->fallback);
    EXPECT_GT(a->split_vertices, 0u);
    const float *n = b->normals.data();
    EXPECT_NEAR(std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]), 1.0, 1e-6);
}

// indices_only_when_split: Basis::indices stay empty when no vertex splits (the input's are the
// output's), are filled at a mirror seam, and the bases are the same either way.
TEST_P(BothMethods, IndicesStayEmptyOnlyWhenNothingSplits) {
    const auto mapped = [](bool mirrored) {
        return dot3::test::plane(2, [mirrored](float x, float y, float &u, float &v) {
            u = mirrored ? std::fabs(x) : x + 1;
            v = (1 - y) / 2;
        });
    };
    for (const bool mirrored : {false, true}) {
        const TestMesh m = mapped(mirrored);
        BasisOptions o;
        o.method = GetParam();
        o.indices_only_when_split = true;
        auto lean = dot3::compute_basis({m.positions, m.normals, m.uvs, m.indices}, o);
        ASSERT_TRUE(lean) << lean.error().message;
        const Basis full = compute(m, GetParam());
        EXPECT_EQ(lean->indices.empty(), !mirrored) << "mirrored " << mirrored;
        EXPECT_EQ(full.indices.size(), m.indices.size());
        if (mirrored) {
            EXPECT_EQ(lean->indices, full.indices);
        }
        EXPECT_EQ(lean->source_vertex, full.source_vertex);
        EXPECT_EQ(lean->tangents, full.tangents);
    }
}
