#pragma once
// Private: lint's seam_visible check (lint_seams.cpp), called by lint_scene.

#include "dot3/lint.hpp"

namespace dot3 {

/// Reports seam_visible on one primitive: for every smooth UV seam edge (two triangles sharing
/// both positions and the vertex normals there, with different UVs), the normal map sampled on
/// each side along the edge and brought to world space with that side's basis (TANGENT as
/// given, else MikkTSpace); a finding where they differ by more than
/// thresholds.seam_degrees. `normal_map` is the material's decoded normal texture. Adds nothing
/// to `report` when the primitive has no seam or its mesh cannot be read.
void lint_seams(const Primitive &primitive, const Material &material, const Image &normal_map,
                const LintThresholds &thresholds, LintReport &report);

/// The triangles (indices into the primitive's triangle list, ascending) on both sides of the
/// seam edges lint_seams reports past `max_degrees`, for the lint view.
std::vector<std::size_t> visible_seam_triangles(const Primitive &primitive,
                                                const Material &material, const Image &normal_map,
                                                float max_degrees);

} // namespace dot3
