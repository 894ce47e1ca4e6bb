#pragma once
// `dot3 tangents` and POST /v1/tangents: an asset written back as GLB with TANGENT added.

#include "dot3/basis.hpp"
#include "dot3/scene.hpp"

#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace dot3 {

/// A GLB as pieces in file order: their concatenation is the file.
using GlbPieces = std::span<const std::span<const std::uint8_t>>;
/// Receives a GLB's pieces once; its status is write_tangents's.
using GlbWriter = std::function<Status(GlbPieces)>;

/// Loads a GLB or glTF (checked as load_gltf does), computes TANGENT with `method` on every
/// triangle primitive that has UVs (the normal texture's set, else TEXCOORD_0), and writes a
/// self-contained GLB: one buffer, images embedded as they were (never re-encoded), everything
/// else unchanged. Where a vertex needs two frames (a mirror seam, or MikkTSpace's split), the
/// primitive's attributes are re-indexed; a primitive without NORMAL also gets the flat normals
/// its tangents were computed against (glTF ignores TANGENT without NORMAL). `threads` (1 or more)
/// is handed to compute_basis (BasisOptions::threads): the output is the same bytes for any value.
/// `notes`, when given, receives what the answer should tell its user, e.g. that Draco or meshopt
/// data was decoded and the copy is written uncompressed.
Result<std::vector<std::uint8_t>> add_tangents(std::span<const std::uint8_t> model,
                                               const FileMap &files = {},
                                               BasisMethod method = BasisMethod::mikktspace,
                                               const LoadLimits &limits = {}, int threads = 1,
                                               std::vector<std::string> *notes = nullptr);

/// As add_tangents, but hands the GLB to `write` as pieces (add_tangents concatenates them): the
/// input's buffer bytes are passed where they lie, after the header and JSON and before the new
/// accessors' bytes, so a caller can write a file in one pass without holding the GLB whole.
/// The pieces are valid during the call only. Returns the first error, or `write`'s status.
/// A GLB's BIN chunk is read and written where it lies in `model`, never copied. `parsed`, when
/// given, is called only when the parsed model holds its own copy of every buffer instead (a
/// model with compressed data, a glTF) and `model` is no longer read: a caller that maps the
/// file may drop its pages there, so the input is not held twice while the bases are computed.
Status write_tangents(std::span<const std::uint8_t> model, const GlbWriter &write,
                      const FileMap &files = {}, BasisMethod method = BasisMethod::mikktspace,
                      const LoadLimits &limits = {}, int threads = 1,
                      std::vector<std::string> *notes = nullptr,
                      const std::function<void()> &parsed = {});

/// add_tangents for a scene document (docs/scene-document.md), checked whole as a render checks
/// it: its `gltf` is written as add_tangents writes a glTF; its `mesh` becomes one primitive
/// (POSITION, NORMAL and TEXCOORD_0 where given, the indices) with a metallic-roughness material
/// from its material (base colour, metallic, roughness, emissive, the normal map's scale) and its
/// base colour and normal textures embedded as given (a `normal_y: "down"` map re-encoded as PNG
/// with green flipped, as glTF reads green-up). What has no place in a GLB (lights, camera,
/// output, the dot3-only material fields) is left out, and `notes` says so.
Result<std::vector<std::uint8_t>>
add_tangents_to_document(std::string_view document, const FileMap &files = {},
                         BasisMethod method = BasisMethod::mikktspace,
                         const LoadLimits &limits = {}, int threads = 1,
                         std::vector<std::string> *notes = nullptr);

} // namespace dot3
