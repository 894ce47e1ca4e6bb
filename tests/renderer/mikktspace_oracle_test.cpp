// dot3's MikkTSpace against the reference (npm `mikktspace`, a WASM build of a faithful port),
// per corner: p99 <= 0.1 degrees and max <= 1 degree of angle, identical w. Corners where the
// reference has no frame of its own (it writes its default (1,0,0), w -1) are where dot3 builds a
// frame from the normal instead; the test checks that this is the only place they differ.

#include "dot3/basis.hpp"

#include "meshes.hpp"
#include "oracle.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

namespace {

using dot3::test::TestMesh;

struct Agreement {
    std::size_t corners = 0, compared = 0, sign_mismatches = 0, reference_default = 0;
    double p99 = 0, max = 0;
};

Agreement compare(const TestMesh &m, bool lean_scratch = false) {
    Agreement a;
    std::string error;
    const std::vector<float> ref = dot3::test::reference_mikktspace(m, error);
    EXPECT_TRUE(error.empty()) << error;
    if (ref.empty()) {
        return a;
    }
    dot3::BasisOptions o;
    o.method = dot3::BasisMethod::mikktspace;
    o.lean_scratch = lean_scratch;
    auto r = dot3::compute_basis({m.positions, m.normals, m.uvs, m.indices}, o);
    EXPECT_TRUE(r);
    if (!r) {
        return a;
    }
    const dot3::Basis &b = *r;
    std::vector<double> angles;
    a.corners = m.indices.size();
    for (std::size_t k = 0; k < m.indices.size(); ++k) {
        const std::uint32_t v = b.indices[k];
        const float *mine = &b.tangents[v * 4];
        const float *theirs = &ref[k * 4];
        if (b.fallback[v]) {
            // Only where the reference has no frame of its own.
            EXPECT_TRUE(theirs[0] == 1 && theirs[1] == 0 && theirs[2] == 0) << "corner " << k;
            ++a.reference_default;
            continue;
        }
        if (mine[3] != theirs[3]) {
            ++a.sign_mismatches;
        }
        // atan2(|a x b|, a . b) in double: acos of a float dot product near 1 cannot resolve
        // angles below about 0.02 degrees.
        const double ax = mine[0], ay = mine[1], az = mine[2];
        const double bx = theirs[0], by = theirs[1], bz = theirs[2];
        const double cx = ay * bz - az * by, cy = az * bx - ax * bz, cz = ax * by - ay * bx;
        angles.push_back(
            std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz) *
            180.0 / M_PI);
    }
    a.compared = angles.size();
    if (!angles.empty()) {
        std::sort(angles.begin(), angles.end());
        a.p99 =
            angles[std::min(angles.size() - 1, std::size_t(std::ceil(angles.size() * 0.99)) - 1)];
        a.max = angles.back();
    }
    return a;
}

void expect_agreement(const TestMesh &m, const char *name, bool lean_scratch = false) {
    const Agreement a = compare(m, lean_scratch);
    SCOPED_TRACE(name);
    EXPECT_GT(a.compared, 0u);
    EXPECT_EQ(a.sign_mismatches, 0u);
    EXPECT_LE(a.p99, 0.1) << name;
    EXPECT_LE(a.max, 1.0) << name;
    std::printf("%-28s corners %6zu compared %6zu reference-default %3zu p99 %.5f max %.5f deg\n",
                name, a.corners, a.compared, a.reference_default, a.p99, a.max);
}

TestMesh soup(const TestMesh &m) {
    TestMesh s;
    for (std::uint32_t i : m.indices) {
        s.positions.insert(s.positions.end(), &m.positions[i * 3], &m.positions[i * 3 + 3]);
        s.normals.insert(s.normals.end(), &m.normals[i * 3], &m.normals[i * 3 + 3]);
        s.uvs.insert(s.uvs.end(), &m.uvs[i * 2], &m.uvs[i * 2 + 2]);
        s.indices.push_back(std::uint32_t(s.indices.size()));
    }
    return s;
}

TEST(MikktspaceOracle, Plane) {
    expect_agreement(dot3::test::plane(8), "plane");
}

TEST(MikktspaceOracle, Sphere) {
    expect_agreement(dot3::test::sphere(32, 16), "sphere");
}

TEST(MikktspaceOracle, Torus) {
    expect_agreement(dot3::test::torus(40, 20), "torus");
}

TEST(MikktspaceOracle, Cylinder) {
    expect_agreement(dot3::test::cylinder(24, 4), "cylinder");
}

TEST(MikktspaceOracle, MirroredHalvesWithSharedSeam) {
    expect_agreement(dot3::test::plane(8,
                                       [](float x, float y, float &u, float &v) {
                                           u = std::fabs(x);
                                           v = (1 - y) / 2;
                                       }),
                     "mirror seam (shared)");
}

TEST(MikktspaceOracle, MirroredSphereHalves) {
    TestMesh m = dot3::test::sphere(32, 16);
    for (std::size_t v = 0; v < m.vertex_count(); ++v) {
        m.uvs[v * 2] = std::fabs(m.uvs[v * 2] - 0.5f) * 2; // u mirrored about the middle
    }
    expect_agreement(m, "mirrored sphere halves");
}

TEST(MikktspaceOracle, DegenerateAndZeroUvAreaTriangles) {
    TestMesh m = dot3::test::plane(6);
    std::mt19937 rng(7);
    std::uniform_int_distribution<std::size_t> pick(0, m.vertex_count() - 1);
    // Zero-UV-area triangles on existing vertices' positions (sharing their welded vertices
    // would need equal UVs too): give some vertices the UV of a neighbour.
    for (int i = 0; i < 5; ++i) {
        const std::size_t v = pick(rng);
        if (v + 1 < m.vertex_count()) {
            m.uvs[v * 2] = m.uvs[(v + 1) * 2];
            m.uvs[v * 2 + 1] = m.uvs[(v + 1) * 2 + 1];
        }
    }
    // Degenerate triangles that reuse good vertices, and one that stands alone.
    for (int i = 0; i < 6; ++i) {
        const std::uint32_t a = std::uint32_t(pick(rng)), b = std::uint32_t(pick(rng));
        m.indices.insert(m.indices.end(), {a, a, b});
    }
    expect_agreement(m, "degenerate + zero uv area");
}

// With BasisOptions::lean_scratch (dot3 tangents), a mesh of 2^18 triangles or more keeps less
// scratch: its derivatives are computed again where they are read. A mirrored torus over that
// size, with degenerate and zero-UV-area triangles, still agrees with the reference, and its
// bases are bit-identical to those computed keeping the derivatives.
TEST(MikktspaceOracle, LargeMeshWithLeanScratch) {
    TestMesh m = dot3::test::torus(520, 260); // 270,400 triangles
    ASSERT_GE(m.triangle_count(), std::size_t(1) << 18);
    for (std::size_t v = 0; v < m.vertex_count(); ++v) {
        m.uvs[v * 2] = std::fabs(m.uvs[v * 2] - 0.5f) * 2;
    }
    for (std::uint32_t v = 0; v + 1 < 600; v += 6) {
        m.uvs[v * 2] = m.uvs[(v + 1) * 2];
        m.uvs[v * 2 + 1] = m.uvs[(v + 1) * 2 + 1];
        m.indices.insert(m.indices.end(), {v, v, v + 1});
    }
    expect_agreement(m, "large mirrored torus", true);
    dot3::BasisOptions o;
    auto kept = dot3::compute_basis({m.positions, m.normals, m.uvs, m.indices}, o);
    o.lean_scratch = true;
    auto lean = dot3::compute_basis({m.positions, m.normals, m.uvs, m.indices}, o);
    ASSERT_TRUE(kept && lean);
    EXPECT_EQ(kept->tangents, lean->tangents);
    EXPECT_EQ(kept->normals, lean->normals);
    EXPECT_EQ(kept->indices, lean->indices);
    EXPECT_EQ(kept->source_vertex, lean->source_vertex);
}

TEST(MikktspaceOracle, RandomRotationsAndScales) {
    std::mt19937 rng(42);
    std::uniform_real_distribution<float> u(-1, 1), s(0.2f, 3.0f), a(0, 6.283f);
    for (int i = 0; i < 4; ++i) {
        TestMesh m = i % 2 ? dot3::test::torus(24, 12) : dot3::test::sphere(24, 12, 2);
        dot3::test::transform(m, u(rng), u(rng), u(rng) + 0.01f, a(rng), s(rng), s(rng), s(rng));
        expect_agreement(m, i % 2 ? "torus rotated+scaled" : "sphere rotated+scaled");
    }
}

TEST(MikktspaceOracle, JitteredUvs) {
    TestMesh m = dot3::test::plane(16);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> j(-0.01f, 0.01f);
    for (auto &x : m.uvs) {
        x += j(rng);
    }
    expect_agreement(m, "jittered uvs");
}

TEST(MikktspaceOracle, UnindexedInputGivesTheSameAnswer) {
    expect_agreement(soup(dot3::test::torus(16, 8)), "torus as a triangle soup");
}

} // namespace

namespace {

// A cone of `segments` triangles around one shared apex vertex (a pole of that many faces), over
// a disc of UVs, and `repeats` copies of one triangle on three shared vertices.
TestMesh fan_and_repeated_triangle(int segments, int repeats) {
    TestMesh m;
    const auto add = [&](float x, float y, float z, float u, float v) {
        const float l = std::sqrt(x * x + y * y + 1.0f);
        for (float c : std::array<float, 3>{x, y, z}) {
            m.positions.push_back(c);
        }
        for (float c : std::array<float, 3>{x / l, y / l, 1.0f / l}) {
            m.normals.push_back(c);
        }
        m.uvs.push_back(u);
        m.uvs.push_back(v);
        return std::uint32_t(m.vertex_count() - 1);
    };
    const std::uint32_t apex = add(0, 0, 1, 0.5f, 0.5f);
    std::vector<std::uint32_t> ring;
    for (int i = 0; i < segments; ++i) {
        const float a = 2 * 3.14159265f * float(i) / float(segments);
        ring.push_back(
            add(std::cos(a), std::sin(a), 0, 0.5f + 0.5f * std::cos(a), 0.5f - 0.5f * std::sin(a)));
    }
    for (int i = 0; i < segments; ++i) {
        for (std::uint32_t v :
             {apex, ring[std::size_t(i)], ring[std::size_t((i + 1) % segments)]}) {
            m.indices.push_back(v);
        }
    }
    const std::uint32_t a = add(3, 0, 0, 0, 0), b = add(4, 0, 0, 1, 0), c = add(3, 1, 0, 0, 1);
    for (int i = 0; i < repeats; ++i) {
        for (std::uint32_t v : {a, b, c}) {
            m.indices.push_back(v);
        }
    }
    return m;
}

} // namespace

// Vertices shared by hundreds of triangles take the linear-time edge pairing (a bucket of more
// than 64 edges); the answer must stay the reference's.
TEST(MikktspaceOracle, LargeFansAndRepeatedTriangles) {
    expect_agreement(fan_and_repeated_triangle(300, 200), "fan_and_repeated_triangle");
}
