#pragma once
// Shared pieces of the basis methods (private).

#include "bases/basis_math.hpp"
#include "dot3/basis.hpp"

#include <cstdint>
#include <vector>

namespace dot3::basis_detail {

/// The mesh a method works on: normals present and unit, indices validated.
struct Prepared {
    std::span<const float> positions;
    std::span<const float> uvs;
    std::span<const std::uint32_t> indices;
    std::vector<float> normals; ///< 3 a vertex, unit
    /// The caller's normals exactly as given (3 a vertex; empty when flat ones were made).
    /// MikkTSpace welds and projects with these, as its reference does, unit or not.
    std::span<const float> given_normals;
    // When no normals were given the mesh is expanded to one vertex per corner:
    std::vector<float> own_positions, own_uvs;
    std::vector<std::uint32_t> own_indices, source_vertex;
    bool flat = false;
    std::size_t vertex_count() const { return positions.size() / 3; }
};

/// MikkTSpace: writes the basis's tangents and vertex mapping (its indices hold the input mesh's
/// triangles over output vertices).
void mikktspace(const Prepared &mesh, Basis &out);

} // namespace dot3::basis_detail
