#pragma once
// Test support: builds glTF JSON and GLB files from test meshes, so tests can also break them.

#include "meshes.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace dot3::test {

// NOLINTNEXTLINE(bugprone-exception-escape): nlohmann::json members, moved only in tests
struct GltfAsset {
    nlohmann::json json;
    std::vector<std::uint8_t> bin;

    /// Appends bytes (padded to 4) as a new bufferView over buffer 0; returns its index.
    int add_view(const void *data, std::size_t bytes, int stride = 0);
    /// Adds an accessor over a new view of `data`; returns its index.
    int add_accessor(const std::vector<float> &data, const char *type, int components);
    int add_indices(const std::vector<std::uint32_t> &indices);
    /// Adds an image (PNG bytes) in a buffer view and a texture using it; returns the texture
    /// index.
    int add_texture(const std::vector<std::uint8_t> &png);
    /// Finishes buffers[0].byteLength; call before writing.
    void finish();
    std::vector<std::uint8_t> glb();
    /// glTF JSON with the buffer as a base64 data: URI.
    std::string gltf_with_data_uri();
};

/// One mesh, one node, one primitive with POSITION, NORMAL, TEXCOORD_0 (and TANGENT if asked).
GltfAsset asset_from_mesh(const TestMesh &mesh, bool tangents = false);

/// A PNG normal map of bumps: stripes across u tilting the normal alternately toward +u and -u
/// (`stripes` of each), so normal mapping shows and the tangent's direction matters.
std::vector<std::uint8_t> striped_normal_png(int size = 64, int stripes = 8);

/// The bending cylinder of the animation tests: cylinder(segments, rings) (radius 1, y from -1 to
/// 1), normal-mapped, skinned to two joints: node 1 "root" at y = -1 and its child node 2 "tip"
/// at y = 0. Vertices below y = -blend/2 follow the root alone, above +blend/2 the tip alone,
/// blended linearly between. Animation 0 "bend" turns the tip about +Z from 0 at t = 0 to
/// `degrees` at t = 1 s (LINEAR). skinned = false: the same mesh and material with no skin and
/// no animation (the static reference); all_on_tip: every vertex follows the tip (a rigid turn).
GltfAsset bending_cylinder(int segments, int rings, float degrees, bool skinned = true,
                           float blend = 0.5f, bool all_on_tip = false);

/// GLB container from JSON text and a BIN chunk.
std::vector<std::uint8_t> make_glb(const std::string &json, const std::vector<std::uint8_t> &bin);

std::string base64(const std::vector<std::uint8_t> &bytes);

/// A PNG of w x h filled with one RGBA colour (or a function of the pixel).
std::vector<std::uint8_t> solid_png(int w, int h, std::uint8_t r, std::uint8_t g, std::uint8_t b,
                                    std::uint8_t a = 255);

} // namespace dot3::test
