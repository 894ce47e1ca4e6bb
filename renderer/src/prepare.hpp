#pragma once
// CPU side of a render: per-vertex bases and attributes, camera matrices, lights. No GL.

#include "dot3/render.hpp"

#include <array>
#include <memory>
#include <vector>

namespace dot3::detail {

using Mat4 = std::array<float, 16>; // column-major

/// Interleaved vertex: position 3, normal 3, tangent 4, normal-map uv 2, material uv 2,
/// anisotropic scale 2.
inline constexpr int kVertexFloats = 16;

struct PreparedPrimitive {
    std::vector<float> vertices;          ///< kVertexFloats a vertex
    std::vector<std::uint32_t> indices;
    std::vector<std::uint8_t> lint;       ///< per triangle: 0 clean, else 1 + index into lint colours
    const Material *material = nullptr;
    bool has_uvs = false;
};

} // namespace dot3::detail

namespace dot3 {
/// Bases, vertex arrays and bounds of a scene for one basis choice (see render.hpp).
struct PreparedGeometry {
    std::vector<detail::PreparedPrimitive> primitives;
    Vec3f centre{};
    float radius = 1;       ///< bounding sphere about centre, with the framing margin
    std::size_t triangles = 0, fallback_vertices = 0;
    std::vector<std::string> notes;
    std::size_t bytes() const;
};
} // namespace dot3

namespace dot3::detail {

struct PreparedScene {
    std::shared_ptr<const PreparedGeometry> owned;  ///< set when prepare() computed it
    const PreparedGeometry *geometry = nullptr;
    Mat4 view_projection{};
    Vec3f eye{};
    std::vector<Light> lights;            ///< world space, at most 8
    Vec3f ambient{};
    bool anisotropic = false;
};

/// Builds everything the GPU needs, reusing `geometry` when given. Errors as render().
Result<PreparedScene> prepare(const Scene &scene, const RenderOptions &options, RenderStats *stats,
                              const PreparedGeometry *geometry);

/// Lint finding shown for a triangle by the lint view: 0 none, 1 degenerate, 2 mirrored,
/// 3 stretched, 4 skewed.
std::uint8_t lint_class(const TriangleFacts &facts);

} // namespace dot3::detail
