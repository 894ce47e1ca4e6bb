#pragma once
// Private: tinygltf behind dot3's validation. Used by the scene loader and the tangents writer.

#include "dot3/scene.hpp"

#include <tiny_gltf.h>

#include <map>
#include <vector>

namespace dot3::gltf {

/// A model parsed by tinygltf after dot3's checks, with its images' encoded bytes kept aside
/// (tinygltf never decodes an image).
struct LoadedModel {
    tinygltf::Model model;
    std::map<int, std::vector<unsigned char>> image_bytes; ///< by image index
    bool binary = false;
};

/// Validates and parses. See load_gltf for the rules.
Status load_model(std::span<const std::uint8_t> bytes, const FileMap &files, const LoadLimits &limits,
                  LoadedModel &out);

/// Reads an accessor as floats (normalized integers converted as glTF says), `components` per
/// element; checks every range in 64-bit arithmetic and that floats are finite.
Result<std::vector<float>> read_floats(const tinygltf::Model &model, int accessor, int components,
                                       const LoadLimits &limits, const std::string &what);

/// Reads an index accessor; every index must be below vertex_count.
Result<std::vector<std::uint32_t>> read_indices(const tinygltf::Model &model, int accessor, std::size_t vertex_count,
                                                const LoadLimits &limits);

/// Turns a primitive's index list (or implicit 0..n-1) in `mode` into a triangle list. Returns
/// false for points and lines.
bool to_triangles(int mode, std::vector<std::uint32_t> &indices);

} // namespace dot3::gltf
