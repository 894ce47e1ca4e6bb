#pragma once
// Texture-space (tangent) bases from positions, normals and UVs. Pure CPU code: no GL.
//
// Conventions (docs/scene-document.md): glTF's. Positions and normals in a right-handed space; UVs
// with the origin at the top left (v grows downward). The output tangent is glTF's TANGENT: xyz a
// unit vector along increasing u, w = +1 or -1, bitangent = cross(normal, tangent.xyz) * w, which
// points toward decreasing v. A standard, unmirrored glTF mapping gets w = +1.

#include "dot3/result.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace dot3 {

/// How bases are built.
enum class BasisMethod {
    /// NVIDIA, "Texture Space Bump Maps": per-triangle texture gradients S = dP/ds, T = dP/dt and
    /// S x T, summed per vertex over the faces that share it and normalized; vertices whose faces
    /// disagree in handedness are split so each side keeps its own frame.
    seed,
    /// Morten Mikkelsen's MikkTSpace (the glTF default when TANGENT is absent), written from the
    /// published algorithm; agrees with the reference implementation per corner.
    mikktspace,
};

/// A triangle mesh as flat arrays. Spans must stay valid for the call.
struct BasisInput {
    std::span<const float> positions;       ///< 3 floats a vertex
    std::span<const float> normals;         ///< 3 floats a vertex, or empty (flat normals are made)
    std::span<const float> uvs;             ///< 2 floats a vertex (required)
    std::span<const std::uint32_t> indices; ///< 3 a triangle, each < vertex count (validated)
};

struct BasisOptions {
    BasisMethod method = BasisMethod::mikktspace;
    /// Seed method: also keep, per vertex, the average original magnitudes of S and T (the deck's
    /// rescale for stretched mappings), in Basis::magnitudes.
    bool anisotropic = false;
    /// Fill Basis::triangles (lint's facts). When false it is left empty and the facts only lint
    /// reads (areas, stretch, skew) are not computed; the bases are the same either way.
    bool triangle_facts = true;
    /// Threads for the passes that are independent per triangle, per vertex or per MikkTSpace
    /// group, on meshes large enough to gain (smaller ones use one). The result is bit-identical
    /// for any value; the calling thread is one of them. dot3d keeps 1 (a thread per job).
    int threads = 1;
    /// Where no vertex is split and normals were given (source_vertex is the identity), leave
    /// Basis::indices empty instead of copying the input's indices, which are then the output's.
    bool indices_only_when_split = false;
    /// MikkTSpace on a large mesh (2^18 triangles or more): recompute each triangle's texture
    /// derivatives where they are read instead of keeping them (~24 bytes a triangle less at the
    /// peak, ~20% more CPU for the bases). For a process that computes one mesh's bases once and
    /// whose peak matters (dot3 tangents); a server computing many keeps them. Same bases.
    bool lean_scratch = false;
};

/// What lint needs to know about one input triangle.
struct TriangleFacts {
    /// +1 for a standard mapping, -1 where the texture is mirrored ("applied backwards": S x T
    /// opposes the face normal), 0 for a degenerate triangle.
    std::int8_t handedness = 0;
    bool geometry_degenerate = false; ///< zero area or collinear corners
    bool uv_degenerate = false;       ///< zero UV area
    float geometric_area = 0;         ///< in position units squared
    float uv_area = 0;                ///< in UV units squared (unsigned)
    float stretch = 1;                ///< |S| / |T|: 1 for an isotropic mapping (0 when degenerate)
    float skew_degrees = 90; ///< angle between S and T (to 0.004 degrees): 90 when orthogonal
};

/// Per-vertex bases over a possibly re-indexed copy of the mesh. When normals were given, output
/// vertex i < input vertex count copies input vertex i, and vertices that had to be split (mirror
/// seams, corners MikkTSpace gives different frames) are appended after them. Without normals
/// every corner becomes its own vertex (flat normals). source_vertex is the mapping either way.
/// indices is empty only where BasisOptions::indices_only_when_split allowed it (the input's).
struct Basis {
    std::vector<std::uint32_t>
        source_vertex;                    ///< for each output vertex, the input vertex it copies
    std::vector<std::uint32_t> indices;   ///< 3 a triangle, over output vertices, same order
    std::vector<float> normals;           ///< 3 a vertex, unit (input normals, or flat ones)
    std::vector<float> tangents;          ///< 4 a vertex: unit xyz, w = +1 or -1
    std::vector<float> magnitudes;        ///< 2 a vertex: mean |S|, |T| (anisotropic seed only)
    std::vector<TriangleFacts> triangles; ///< one per input triangle (if triangle_facts)
    std::vector<std::uint8_t> fallback;   ///< per vertex: 1 if its frame came from the normal
    std::size_t fallback_vertices =
        0;                          ///< vertices with no valid contribution: frame from the normal
    std::size_t split_vertices = 0; ///< output vertices appended by splitting
    bool flat_normals = false;      ///< no normals were given: flat ones were made
};

/// Computes bases. Errors: invalid_argument when arrays disagree in size; unusable when there are
/// no UVs (`uv_missing`) or an index is out of range. Degenerate triangles contribute nothing and
/// never produce NaN or Inf.
Result<Basis> compute_basis(const BasisInput &input, const BasisOptions &options = {});

/// The facts of one triangle from its corners (positions p[3], uvs uv[3], and an optional
/// reference normal to orient the face by; null: the winding's own normal).
TriangleFacts triangle_facts(const float *p0, const float *p1, const float *p2, const float *uv0,
                             const float *uv1, const float *uv2, const float *reference_normal);

} // namespace dot3
