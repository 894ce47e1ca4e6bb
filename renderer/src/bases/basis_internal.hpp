#pragma once
// Shared pieces of the basis methods (private).

#include "bases/basis_math.hpp"
#include "dot3/basis.hpp"

#include <algorithm>
#include <cstdint>
#include <system_error>
#include <thread>
#include <vector>

namespace dot3::basis_detail {

/// The mesh a method works on: normals present and unit, indices validated.
struct Prepared {
    std::span<const float> positions;
    std::span<const float> uvs;
    std::span<const std::uint32_t> indices;
    /// 3 a vertex, unit; MikkTSpace without triangle facts gets them empty where normals were
    /// given, and makes them itself once its passes are done.
    std::vector<float> normals;
    /// The caller's normals exactly as given (3 a vertex; empty when flat ones were made).
    /// MikkTSpace welds and projects with these, as its reference does, unit or not.
    std::span<const float> given_normals;
    // When no normals were given the mesh is expanded to one vertex per corner:
    std::vector<float> own_positions, own_uvs;
    std::vector<std::uint32_t> own_indices, source_vertex;
    bool flat = false;
    std::size_t vertex_count() const { return positions.size() / 3; }
};

/// Fills m.normals with m.given_normals made unit (unit_normal), a vertex per item of parallel_for.
void make_unit_normals(Prepared &m, int threads);

/// The checks compute_basis makes of its input before anything is computed (its errors).
Status check_input(const BasisInput &input);

/// Below this many items a pass runs on one thread: starting one costs more than it saves.
constexpr std::size_t kParallelMinimum = std::size_t(1) << 15;

/// Runs body(begin, end) over [0, n) split into `threads` contiguous ranges, the first on the
/// calling thread (a thread that cannot be started runs its range there too). Each range must
/// write only its own items, so the result is the one a single body(0, n) gives.
template <class Body> void parallel_for(std::size_t n, int threads, const Body &body) {
    const std::size_t parts = n < kParallelMinimum ? 1 : std::size_t(std::clamp(threads, 1, 64));
    std::vector<std::thread> helpers;
    for (std::size_t i = 1; i < parts; ++i) {
        const std::size_t begin = n * i / parts, end = n * (i + 1) / parts;
        try {
            helpers.emplace_back([&body, begin, end] { body(begin, end); });
        } catch (const std::system_error &) {
            body(begin, end);
        }
    }
    body(std::size_t(0), n / parts);
    for (auto &t : helpers) {
        t.join();
    }
}

/// MikkTSpace: writes the basis's tangents, normals (the mesh's, moved) and vertex mapping (its
/// indices hold the input mesh's triangles over output vertices, or stay empty where options
/// allow it). Threads and indices as `options` say.
void mikktspace(Prepared &mesh, const BasisOptions &options, Basis &out);

} // namespace dot3::basis_detail
