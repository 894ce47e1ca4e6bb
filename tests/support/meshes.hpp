#pragma once
// Procedural test meshes (glTF conventions: +Y up, UV origin top-left, CCW front faces).

#include "dot3/scene.hpp"

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

namespace dot3::test {

struct TestMesh {
    std::vector<float> positions, normals, uvs;
    std::vector<std::uint32_t> indices;
    std::size_t vertex_count() const { return positions.size() / 3; }
    std::size_t triangle_count() const { return indices.size() / 3; }
};

/// A grid in the XY plane, z = 0, facing +Z, over [-1,1]^2 with n x n quads. uv(x, y) gives each
/// vertex's UV (default: the standard glTF mapping u = (x+1)/2, v = (1-y)/2).
TestMesh plane(int n = 4, const std::function<void(float x, float y, float &u, float &v)> &uv = {});

/// An open cylinder of radius 1 around +Y, height 2, u around (increasing counter-clockwise seen
/// from +Y... i.e. toward +X x +Z turning), v down the height; a seam of duplicated vertices.
TestMesh cylinder(int segments = 32, int rings = 4);

/// A UV sphere of radius r.
TestMesh sphere(int segments = 32, int rings = 16, float radius = 1);

/// A torus with radii R, r.
TestMesh torus(int segments = 32, int sides = 16, float major = 1, float minor = 0.35f);

/// Applies a rotation (axis, angle in radians) and a non-uniform scale to positions and normals.
void transform(TestMesh &mesh, float ax, float ay, float az, float angle, float sx, float sy,
               float sz);

/// Two quads side by side sharing the edge x = 0 (two vertices each there), flat, normals +Z,
/// TANGENT (1, 0, 0, 1) unless `provided_tangents` is false: a smooth UV seam. The left quad maps
/// to u 0..0.4, the right to 0.6..1 of a 32x32 normal map whose left half holds the tangent-space
/// normal `left` and right half `right`; material 0 uses it.
dot3::Scene seam_scene(std::array<float, 3> left, std::array<float, 3> right,
                       bool provided_tangents = true);
inline constexpr std::array<float, 3> kTilted{0.3f, 0.3f, 0.906f};
inline constexpr std::array<float, 3> kTiltedGreenFlipped{0.3f, -0.3f, 0.906f};

} // namespace dot3::test
