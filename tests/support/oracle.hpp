#pragma once
// Runs the npm MikkTSpace reference (tests/tools/mikktspace_oracle.js) under node.

#include "meshes.hpp"

#include <string>
#include <vector>

namespace dot3::test {

/// Per-corner reference tangents (4 floats a corner, in index order) for the mesh, with glTF
/// texture coordinates turned into MikkTSpace's (u, 1 - v). Empty on failure, with `error` set.
/// `millis` receives the reference's own run time.
std::vector<float> reference_mikktspace(const TestMesh &mesh, std::string &error,
                                        double *millis = nullptr);

} // namespace dot3::test
