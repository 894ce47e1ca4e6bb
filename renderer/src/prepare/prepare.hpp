#pragma once
// CPU side of a render: per-vertex bases and attributes, camera matrices, lights. No GL.

#include "dot3/render.hpp"

#include <array>
#include <memory>
#include <vector>

namespace dot3::detail {

using Mat4 = std::array<float, 16>; // column-major

/// Interleaved vertex: position 3, normal 3, tangent 4, normal-map uv 2, material uv 2,
/// anisotropic scale 2, then for shading pbr TEXCOORD_0 2, TEXCOORD_1 2 (untransformed; zero
/// where the primitive has no such set) and COLOR_0 4 (white without one).
inline constexpr int kVertexFloats = 24;

struct PreparedPrimitive {
    std::vector<float> vertices; ///< kVertexFloats a vertex
    std::vector<std::uint32_t> indices;
    const Material *material = nullptr;
    bool has_uvs = false;
    /// The vertices' normals are the asset's NORMAL as given (kept TANGENT), not the unit ones the
    /// bases computed with: lint_classes normalizes them as the bases do.
    bool given_normals = false;
    std::size_t source = 0; ///< index into the scene's primitives
    // Deformation (a rigged scene, animate=skin): per vertex joints 4 + weights 4, and per target
    // and vertex 3 RGBA texels: (dP, dS magnitude), (dN, dT magnitude), (dT, 0).
    std::vector<float> skin;
    std::vector<float> morph;
    std::size_t targets = 0;
    std::size_t vertex_count() const { return vertices.size() / kVertexFloats; }
};

/// One frame's deformation of one prepared primitive: the bone matrices (16 floats each; one for
/// an unskinned primitive) and the largest morph weights.
inline constexpr int kMaxActiveTargets = 8;
struct FramePrimitive {
    std::vector<float> matrices;
    bool skinned = false;
    int morph_count = 0;
    std::array<int, kMaxActiveTargets> morph_index{};
    std::array<float, kMaxActiveTargets> morph_weight{};
};

} // namespace dot3::detail

namespace dot3 {
/// Bases, vertex arrays and bounds of a scene for one basis choice (see render.hpp).
struct PreparedGeometry {
    std::vector<detail::PreparedPrimitive> primitives;
    Vec3f centre{};
    float radius = 1; ///< bounding sphere about centre, with the framing margin
    std::size_t triangles = 0, fallback_vertices = 0;
    std::vector<std::string> notes;
    bool deformable = false; ///< carries skin and morph data for the vertex shader
    std::size_t bytes() const;
};
} // namespace dot3

namespace dot3::detail {

/// One frame of a render (a frame sheet has several): the geometry it draws (its own where the
/// bases were recomputed, else the shared one) and its deformation (empty: static).
struct Frame {
    std::shared_ptr<const PreparedGeometry> owned;
    const PreparedGeometry *geometry = nullptr;
    std::vector<FramePrimitive> primitives; ///< one per geometry primitive, or empty
};

struct PreparedScene {
    std::shared_ptr<const PreparedGeometry> owned; ///< set when prepare() computed it
    const PreparedGeometry *geometry = nullptr;
    std::vector<Frame> frames; ///< at least one
    int columns = 1, rows = 1;
    Vec3f centre{}; ///< the framed sphere, over every frame
    float radius = 1;
    Mat4 view_projection{};
    Vec3f eye{};
    std::vector<Light> lights; ///< world space, at most 8
    Vec3f ambient{};
    bool anisotropic = false;
};

/// Builds everything the GPU needs, reusing `geometry` when given. Errors as render().
Result<PreparedScene> prepare(const Scene &scene, const RenderOptions &options, RenderStats *stats,
                              const PreparedGeometry *geometry);

/// Work bounds of one render over all its frames (too_large past them).
/// How the renderer reads a texture, which decides how the GPU holds it: colour textures as
/// sRGB and other data at 8 bits a channel; `normal`, a normal map read at 16 bits (llvmpipe
/// filters 8-bit textures in 8-bit fixed point, which bent the filtered normals by about 0.2
/// degrees on average: the RenderNormals tests).
enum class TextureUse { color, data, normal };

/// How a render reads its normal maps: at 16 bits for the normal view, whose output is a
/// measurement; as other data for the rest, where a shaded pixel does not show the difference
/// and a 4096^2 map would take twice the memory.
inline constexpr TextureUse normal_map_use(View view) {
    return view == View::normal ? TextureUse::normal : TextureUse::data;
}

inline constexpr std::size_t gpu_texel_bytes(TextureUse use) {
    return use == TextureUse::normal ? 8 : 4;
}

inline constexpr std::size_t kMaxDrawnTriangles = 64u << 20;
inline constexpr std::size_t kMaxRecomputedTriangles = 16u << 20;
/// too_large when `frames` frames of `triangles` are over those bounds.
Status check_triangle_work(std::size_t triangles, std::size_t frames, bool recomputing);

/// The framing margin: a fitted camera leaves this fraction of the frame's width or height free,
/// half on each side, along the axis that limits the fit (docs/scene-document.md, "Framing").
inline constexpr float kFramingMargin = 0.05f;

/// The largest dot(direction, p) over the points a render draws (every vertex of every frame),
/// along the directions a fitted camera needs: its frame's four side planes, then its axis
/// forwards and backwards. Empty (no point added): every extent is the lowest float.
struct FramingSupport {
    std::array<Vec3f, 6> directions{};
    std::array<float, 6> extent{};
    bool empty = true;
    explicit FramingSupport(const std::array<Vec3f, 6> &d);
    /// Adds the positions at the start of every `stride` floats of `points`.
    void add(const std::vector<float> &points, std::size_t stride);
};

/// The frames of a render: poses at the requested times (a rigged scene), one camera for all.
/// `support`, when given, is grown by every drawn position of every frame.
Status build_frames(const Scene &scene, const RenderOptions &options,
                    const PreparedGeometry &geometry, PreparedScene &out, RenderStats *stats,
                    FramingSupport *support = nullptr);

Result<std::shared_ptr<const PreparedGeometry>>
build_geometry(const Scene &scene, const std::vector<Primitive> &primitives, BasisChoice basis,
               bool anisotropic, RenderStats *stats, bool with_deformation,
               const Budget &budget = {});

/// Estimated bytes of the prepared geometry of `primitives` (see check_render_budget): per
/// primitive the interleaved vertices (3 a triangle without NORMAL, else one and a half times the
/// vertex count where bases split at seams), skin and morph data, indices, and a working copy
/// while the bases are computed: what PreparedGeometry::bytes counts once it is built, plus that
/// working copy.
std::size_t estimate_geometry_bytes(const std::vector<Primitive> &primitives,
                                    bool with_deformation);

/// The key light a render without lights gets: travelling right, down and forward in the
/// frame of a camera looking along `forward` with `up` (intensity pi for pbr).
Light key_light(Vec3f forward, Vec3f up, Shading shading);
/// The same for the orbit camera `camera` (its yaw and pitch), as prepare() lights it.
Light orbit_key_light(const Camera &camera, Shading shading);
/// Whether a render of `scene` with `options` is lit by that key light (no lights given, none in
/// the asset, and not pbr in an environment).
bool uses_key_light(const Scene &scene, const RenderOptions &options);

/// Lint finding shown for a triangle by the lint view: 0 none, 1 degenerate, 2 mirrored,
/// 3 stretched, 4 skewed.
std::uint8_t lint_class(const TriangleFacts &facts);

/// The lint view's class of each triangle of a prepared primitive (lint_class of its facts; all 0
/// without normal-map UVs), from the positions, normals and normal-map UVs its vertices hold:
/// the facts the bases would have computed, made only when the lint view asks, so that no other
/// render pays for them.
std::vector<std::uint8_t> lint_classes(const PreparedPrimitive &primitive);

} // namespace dot3::detail
