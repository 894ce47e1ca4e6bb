#pragma once
// Turns the CLI's INPUT (a .glb, a .gltf with its files beside it, or a scene .json) into the
// same JobInput the server builds from a request.

#include "dot3/render.hpp"

#include <string>

namespace dot3::client {

/// Reads INPUT and, for a .gltf, the files its URIs name from its folder (only relative names
/// inside that folder; the loader checks every URI again). `scene_file` is --scene's document.
Result<JobInput> read_input(const std::string &path, const std::string &scene_file);

/// Reads a whole file (io_failed naming it).
Result<std::vector<std::uint8_t>> read_file(const std::string &path);

/// Writes a whole file (io_failed naming it).
Status write_file(const std::string &path, const std::vector<std::uint8_t> &bytes);

} // namespace dot3::client
