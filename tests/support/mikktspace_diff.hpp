#pragma once
// The differential check of dot3's MikkTSpace against the npm reference (oracle.hpp), shared by
// the randomized harness (tests/renderer/mikktspace_diff_test.cpp) and the regression cases it
// found (tests/renderer/mikktspace_regression_test.cpp, meshes in tests/reference/mikktspace/).

#include "meshes.hpp"
#include "oracle.hpp"

#include <cstddef>
#include <string>

namespace dot3::test {

/// The target, per corner where the reference produces a tangent: at most this angle between
/// dot3's tangent and the reference's, and the same w.
inline constexpr double kMikkMaxDegrees = 0.01;

/// How one mesh's corners compare.
struct MikkDiff {
    std::size_t corners = 0;           ///< corners of the mesh
    std::size_t compared = 0;          ///< corners where the reference produced a tangent
    std::size_t reference_default = 0; ///< reference left its default (1,0,0), w -1: skipped
    std::size_t reference_zero = 0;    ///< reference gave a zero or non-finite tangent: skipped
    std::size_t disagreements = 0;     ///< compared corners over the angle, or with another w
    std::size_t w_mismatches = 0;
    /// Compared corners on an output vertex dot3 marked as filled from the normal (they count as
    /// disagreements only through their angle or w).
    std::size_t dot3_fallbacks = 0;
    double max_degrees = 0;       ///< over the compared corners
    std::size_t worst_corner = 0; ///< index into the mesh's indices
    std::string error;            ///< the reference or dot3 failed (then nothing was compared)
    /// No disagreement.
    bool agrees() const { return error.empty() && disagreements == 0; }
};

/// Runs dot3 (BasisMethod::mikktspace) and the reference on the mesh and compares per corner.
MikkDiff diff_mikktspace(const TestMesh &mesh, ReferenceServer &reference);

/// A smaller mesh that still disagrees: triangles around the worst corner, then triangles dropped
/// one chunk at a time while a disagreement remains (at most `budget` reference runs). Vertices no
/// triangle uses are dropped; the triangles keep their order.
TestMesh minimize_disagreement(const TestMesh &mesh, ReferenceServer &reference, int budget = 600);

/// The mesh as a GLB (POSITION, NORMAL, TEXCOORD_0, indices: floats exactly as held) written to
/// `path`, creating its folder. False if it could not be written.
bool write_mesh_glb(const TestMesh &mesh, const std::string &path);

/// The first primitive of a GLB that write_mesh_glb wrote (float attributes, uint32 indices, one
/// BIN chunk). Empty mesh if the file cannot be read so.
TestMesh read_mesh_glb(const std::string &path);

/// The mesh with one more triangle, far from the rest and sharing nothing: the reference then
/// numbers that triangle's corners last, so its unsorted last run of sorted edges is that
/// triangle's own and every run of the mesh's edges is sorted.
TestMesh with_far_triangle(const TestMesh &mesh);

/// One line for each corner where dot3 and the reference differ (default corners included):
/// dot3's tangent, the reference's, and the reference's with its last edge run sorted (on
/// with_far_triangle, which tells a difference in that run from any other).
std::string disagreeing_corners(const TestMesh &mesh, ReferenceServer &reference);

/// "corners N compared N default N max D deg (corner K) disagree N w N fallback N".
std::string describe(const MikkDiff &diff);

} // namespace dot3::test
