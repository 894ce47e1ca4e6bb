// The disagreements with the MikkTSpace reference that the differential harness
// (mikktspace_diff_test) found, each cut down to a few triangles and kept as a GLB in
// tests/reference/mikktspace/: dot3 must agree with the reference on every corner where the
// reference produces a tangent (0.01 degrees, the same w). Each test names the rule the case
// pins down; the last one checks every GLB in the folder, so a case dropped there is not lost.

#include "mikktspace_diff.hpp"
#include "oracle.hpp"

#include "dot3/basis.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
const fs::path kCases = fs::path(DOT3_SOURCE_DIR) / "tests/reference/mikktspace";

void expect_agrees(const fs::path &file) {
    const dot3::test::TestMesh m = dot3::test::read_mesh_glb(file.string());
    ASSERT_FALSE(m.indices.empty()) << file << " is missing or not a mesh GLB";
    dot3::test::ReferenceServer reference;
    const dot3::test::MikkDiff d = dot3::test::diff_mikktspace(m, reference);
    EXPECT_TRUE(d.agrees()) << file.filename() << ": " << dot3::test::describe(d) << "\n"
                            << dot3::test::disagreeing_corners(m, reference);
    EXPECT_GT(d.compared, 0u) << file.filename();
}

// The reference projects onto the normal plane with the normals exactly as given, unit or not
// (v - (n . v) n): dot3 used to normalize them first.
TEST(MikktspaceRegression, NonUnitNormalsProjectAsGiven) {
    expect_agrees(kCases / "non_unit_normals.glb");
}

TEST(MikktspaceRegression, NonOrthogonalNormalsProjectAsGiven) {
    expect_agrees(kCases / "non_orthogonal_normals.glb");
}

// 8-bit normals (KHR_mesh_quantization) are a little off unit length: the same rule, the most
// common way real assets meet it.
TEST(MikktspaceRegression, QuantizedNormalsProjectAsGiven) {
    expect_agrees(kCases / "quantized_normals.glb");
}

// Corners whose projected derivatives nearly cancel amplify one ulp of the angle weight: the
// reference takes acos in double and rounds it to float (dot3 used acosf).
TEST(MikktspaceRegression, AngleWeightIsAcosInDoubleRoundedToFloat) {
    expect_agrees(kCases / "angle_weight_fan_wall_a.glb");
    expect_agrees(kCases / "angle_weight_fan_wall_b.glb");
}

// The reference welds on (s, t) = (u, 1 - v): two corners whose v differ but round to one t are
// one vertex to it, so the quad's two triangles share their diagonal and one frame per corner.
TEST(MikktspaceRegression, TwoVThatRoundToOneTAreOneVertex) {
    dot3::test::TestMesh m;
    m.positions = {0, 0, 0, 1, 0, 0, 1, 1, 0.5f, 0, 1, 0, 1, 1, 0.5f};
    m.normals = {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1};
    // Vertex 4 is vertex 2 with v = 1e-9 instead of 0: 1 - 1e-9 rounds to 1 in float.
    m.uvs = {0, 1, 1, 0.6f, 1, 0, 0.7f, 0.1f, 1, 1e-9f};
    m.indices = {0, 1, 2, 0, 4, 3};
    dot3::test::ReferenceServer reference;
    const dot3::test::MikkDiff d = dot3::test::diff_mikktspace(m, reference);
    EXPECT_TRUE(d.agrees()) << dot3::test::describe(d) << "\n"
                            << dot3::test::disagreeing_corners(m, reference);
    EXPECT_EQ(d.compared, 6u);
}

// Whether the reference's unsorted last run of edges changes its tangents on this mesh: some
// corner where it produces a tangent differs from the one it gives once the run is sorted (a far
// triangle appended takes the last run). Then the case exercises that run.
bool last_run_matters(const dot3::test::TestMesh &m, dot3::test::ReferenceServer &reference) {
    std::string error;
    const std::vector<float> as_is = reference.tangents(m, error);
    const std::vector<float> sorted = reference.tangents(dot3::test::with_far_triangle(m), error);
    if (!error.empty()) {
        ADD_FAILURE() << error;
        return false;
    }
    for (std::size_t k = 0; k < m.indices.size(); ++k) {
        const float *a = &as_is[k * 4], *b = &sorted[k * 4];
        const double cx = double(a[1]) * b[2] - double(a[2]) * b[1];
        const double cy = double(a[2]) * b[0] - double(a[0]) * b[2];
        const double cz = double(a[0]) * b[1] - double(a[1]) * b[0];
        const double dot = double(a[0]) * b[0] + double(a[1]) * b[1] + double(a[2]) * b[2];
        const double degrees = std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), dot) * 180 / M_PI;
        if (a[3] != b[3] || !(degrees <= dot3::test::kMikkMaxDegrees)) {
            return true;
        }
    }
    return false;
}

void expect_agrees_where_last_run_matters(const dot3::test::TestMesh &m) {
    dot3::test::ReferenceServer reference;
    EXPECT_TRUE(last_run_matters(m, reference))
        << "the reference's last edge run no longer matters here: the case tests nothing";
    const dot3::test::MikkDiff d = dot3::test::diff_mikktspace(m, reference);
    EXPECT_TRUE(d.agrees()) << dot3::test::describe(d) << "\n"
                            << dot3::test::disagreeing_corners(m, reference);
    EXPECT_GT(d.compared, 0u);
}

// The reference sorts its edges to pair the shared ones, but never sorts the last run of them (the
// edges from the vertex it numbers last): a shared edge there pairs only where its quicksort left
// the two halves side by side, and a group of faces splits where they are not (163 degrees on
// this case from the harness). dot3 reproduces the reference's numbering and that quicksort's
// order for the run.
TEST(MikktspaceRegression, UnsortedLastEdgeRunPairsAsTheReferenceDoes) {
    const dot3::test::TestMesh m =
        dot3::test::read_mesh_glb((kCases / "last_edge_run_unsorted.glb").string());
    ASSERT_FALSE(m.indices.empty());
    expect_agrees_where_last_run_matters(m);
}

// The same on a UV sphere of 46 segments (the only sphere or torus of 4 to 159 segments where it
// shows by more than 0.01 degrees): the vertex the reference numbers last, beside the pole, has
// edges to two vertices numbered above it, and its quicksort puts one's edge between the other's
// two halves.
TEST(MikktspaceRegression, UnsortedLastEdgeRunOnASphere) {
    expect_agrees_where_last_run_matters(dot3::test::sphere(46, 23));
}

// A mesh whose last triangle reuses its first vertices: more than 4096 vertices could then be the
// one the reference numbers last, and dot3 numbers every vertex as the reference's weld does to
// find it (a path the harness's shuffled meshes take too).
TEST(MikktspaceRegression, EveryVertexNumberedWhenTheLastTriangleReusesTheFirstVertices) {
    dot3::test::TestMesh m = dot3::test::torus(100, 50);
    std::rotate(m.indices.begin(), m.indices.begin() + 3, m.indices.end());
    dot3::test::ReferenceServer reference;
    const dot3::test::MikkDiff d = dot3::test::diff_mikktspace(m, reference);
    EXPECT_TRUE(d.agrees()) << dot3::test::describe(d) << "\n"
                            << dot3::test::disagreeing_corners(m, reference);
    EXPECT_GT(d.compared, 0u);
}

TEST(MikktspaceRegression, EveryFoundCaseAgrees) {
    int cases = 0;
    for (const auto &entry : fs::directory_iterator(kCases)) {
        if (entry.path().extension() == ".glb") {
            SCOPED_TRACE(entry.path().filename().string());
            expect_agrees(entry.path());
            ++cases;
        }
    }
    EXPECT_GT(cases, 0);
}

} // namespace

// Not from the harness (a file's positions are finite; a direct compute_basis caller's need not
// be): the reference's weld splits its cells at the middle of their bounds, and a NaN position
// first in a cell made that middle NaN, which dot3 split forever. The call must return, with a
// finite frame on every vertex. The torus's last triangle reuses its first vertices, so dot3
// numbers every vertex as the reference's weld does; the NaN vertex is its first corner's.
TEST(MikktspaceRegression, NonFinitePositionsEndTheWeldsSplit) {
    dot3::test::TestMesh m = dot3::test::torus(100, 50);
    std::rotate(m.indices.begin(), m.indices.begin() + 3, m.indices.end());
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    const std::uint32_t v0 = m.indices[0], v1 = m.indices[4], v2 = m.indices[8];
    std::fill_n(m.positions.begin() + std::ptrdiff_t(v0) * 3, 3, nan);
    m.positions[std::size_t(v1) * 3] = inf; // and infinities of both signs on one axis
    m.positions[std::size_t(v2) * 3] = -inf;
    dot3::BasisOptions o;
    o.method = dot3::BasisMethod::mikktspace;
    const auto r = dot3::compute_basis({m.positions, m.normals, m.uvs, m.indices}, o);
    ASSERT_TRUE(r.ok());
    const std::vector<float> &t = r.value().tangents;
    ASSERT_EQ(t.size(), r.value().source_vertex.size() * 4);
    for (std::size_t v = 0; v < t.size() / 4; ++v) {
        const float len = std::sqrt(t[v * 4] * t[v * 4] + t[v * 4 + 1] * t[v * 4 + 1] +
                                    t[v * 4 + 2] * t[v * 4 + 2]);
        ASSERT_NEAR(len, 1.0f, 1e-4f) << "vertex " << v;
        ASSERT_EQ(std::fabs(t[v * 4 + 3]), 1.0f) << "vertex " << v;
    }
}
