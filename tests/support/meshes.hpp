#pragma once
// Procedural test meshes (glTF conventions: +Y up, UV origin top-left, CCW front faces).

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

} // namespace dot3::test
