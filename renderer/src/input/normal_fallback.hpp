#pragma once
// The normal dot3 gives a vertex whose NORMAL glTF leaves undefined: one of zero length or with a
// component that is not finite (glTF 2.0 requires unit NORMALs and says nothing of these; a
// renderer that normalizes them gets NaN, drawn black on llvmpipe). Both loaders (the glTF's
// NORMAL, the scene document's "normals") replace them here, and lint reports the vertices as
// `normal_invalid`.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace dot3 {

/// Whether any normal in `normals` (3 floats a vertex) is of zero length or has a non-finite
/// component: one replace_invalid_normals would replace.
bool has_invalid_normal(std::span<const float> normals);

/// Replaces each normal in `normals` (3 floats a vertex, as many vertices as `positions` holds, 3
/// floats each) whose length is zero or that has a non-finite component by the area-weighted
/// normal of the triangles in `indices` (3 a triangle, each below the vertex count) that use it:
/// the sum of their unnormalized face normals cross(p1 - p0, p2 - p0), each twice its triangle's
/// area, normalized; counter-clockwise winding faces the front, as glTF's. A vertex no triangle of
/// non-zero area uses gets +Z (it covers no pixel). Non-zero normals of another length are left as
/// they are (the renderer normalizes them). Returns the vertices replaced, in ascending order.
std::vector<std::uint32_t> replace_invalid_normals(std::span<const float> positions,
                                                   std::span<const std::uint32_t> indices,
                                                   std::span<float> normals);

/// The note a render carries for a primitive whose normals were replaced, `where` naming it
/// ("meshes[0].primitives[0]", "$.mesh.normals").
std::string invalid_normals_note(const std::string &where, std::size_t replaced);

} // namespace dot3
