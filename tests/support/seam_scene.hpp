#pragma once
// A test scene with a smooth UV seam and a normal map baked on each side (lint and render tests).

#include "dot3/scene.hpp"

#include <array>

namespace dot3::test {

/// Two quads side by side sharing the edge x = 0 (two vertices each there), flat, normals +Z,
/// TANGENT (1, 0, 0, 1) unless `provided_tangents` is false: a smooth UV seam. The left quad maps
/// to u 0..0.4, the right to 0.6..1 of a 32x32 normal map whose left half holds the tangent-space
/// normal `left` and right half `right`; material 0 uses it.
dot3::Scene seam_scene(std::array<float, 3> left, std::array<float, 3> right,
                       bool provided_tangents = true);
inline constexpr std::array<float, 3> kTilted{0.3f, 0.3f, 0.906f};
inline constexpr std::array<float, 3> kTiltedGreenFlipped{0.3f, -0.3f, 0.906f};

} // namespace dot3::test
