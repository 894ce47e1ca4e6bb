#pragma once
// Runs the npm oracles under node: the MikkTSpace reference (tests/tools/mikktspace_oracle.js)
// and the Khronos glTF-Validator (tests/tools/validate_gltf.js).

#include "meshes.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <sys/types.h>
#include <vector>

namespace dot3::test {

/// Per-corner reference tangents (4 floats a corner, in index order) for the mesh, with glTF
/// texture coordinates turned into MikkTSpace's (u, 1 - v). Empty on failure, with `error` set.
/// `millis` receives the reference's own run time.
std::vector<float> reference_mikktspace(const TestMesh &mesh, std::string &error,
                                        double *millis = nullptr);

/// The same reference kept running (`node mikktspace_oracle.js --serve`) for many meshes: one
/// node start instead of one a mesh. Not copyable; one question at a time.
class ReferenceServer {
  public:
    /// Starts node; a failure to start shows as an error from the first tangents().
    ReferenceServer();
    ~ReferenceServer();
    ReferenceServer(const ReferenceServer &) = delete;
    ReferenceServer &operator=(const ReferenceServer &) = delete;

    /// As reference_mikktspace(): 4 floats a corner in index order, or empty with `error` set
    /// (node died, or answered short; the server is then closed and every later call fails).
    std::vector<float> tangents(const TestMesh &mesh, std::string &error);

  private:
    void close_pipes();
    pid_t pid_ = -1;
    int to_node_ = -1, from_node_ = -1;
};

/// The Khronos glTF-Validator's report (npm gltf-validator, tests/tools/validate_gltf.js) on a
/// GLB; a discarded json where node gave none.
nlohmann::json khronos_report(const std::vector<std::uint8_t> &glb);

} // namespace dot3::test
