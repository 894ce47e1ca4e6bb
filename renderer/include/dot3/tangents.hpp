#pragma once
// `dot3 tangents` and POST /v1/tangents: an asset written back as GLB with TANGENT added.

#include "dot3/basis.hpp"
#include "dot3/scene.hpp"

#include <span>
#include <vector>

namespace dot3 {

/// Loads a GLB or glTF (checked as load_gltf does), computes TANGENT with `method` on every
/// triangle primitive that has UVs (the normal texture's set, else TEXCOORD_0), and writes a
/// self-contained GLB: one buffer, images embedded as they were (never re-encoded), everything
/// else unchanged. Where a vertex needs two frames (a mirror seam, or MikkTSpace's split), the
/// primitive's attributes are re-indexed; a primitive without NORMAL also gets the flat normals
/// its tangents were computed against (glTF ignores TANGENT without NORMAL).
Result<std::vector<std::uint8_t>> add_tangents(std::span<const std::uint8_t> model,
                                               const FileMap &files = {},
                                               BasisMethod method = BasisMethod::mikktspace,
                                               const LoadLimits &limits = {});

} // namespace dot3
