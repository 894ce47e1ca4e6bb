// The disagreements with the MikkTSpace reference that the differential harness
// (mikktspace_diff_test) found, each cut down to a few triangles and kept as a GLB in
// tests/reference/mikktspace/: dot3 must agree with the reference on every corner where the
// reference produces a tangent (0.01 degrees, the same w). Each test names the rule the case
// pins down; the last one checks every GLB in the folder, so a case dropped there is not lost.

#include "mikktspace_diff.hpp"
#include "oracle.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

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

// The one place dot3 and the reference part on purpose besides the default (1,0,0) corners: the
// reference sorts its edges but never sorts their last run (the edges at the vertex it numbers
// last), so shared edges there can go unpaired and groups split (163 degrees here). dot3 pairs
// every shared edge, which is what the reference gives once that run is sorted (README,
// "Texture-space bases").
TEST(MikktspaceRegression, UnsortedLastEdgeRunIsTheOnlyDifference) {
    const dot3::test::TestMesh m =
        dot3::test::read_mesh_glb((kCases / "last_edge_run_unsorted.glb").string());
    ASSERT_FALSE(m.indices.empty());
    dot3::test::ReferenceServer reference;
    const dot3::test::MikkDiff d = dot3::test::diff_mikktspace(m, reference);
    EXPECT_TRUE(d.agrees()) << dot3::test::describe(d);
    EXPECT_GT(d.last_run_only, 0u) << "the reference no longer differs here: drop the README note";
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
