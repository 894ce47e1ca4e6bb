#pragma once
// Private: tinygltf behind dot3's validation. Used by the scene loader and the tangents writer.

#include "dot3/scene.hpp"

#include <tiny_gltf.h>

#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace dot3::gltf {

/// The glTF extensions dot3 honours: it reads them (or decodes them before loading), so a file
/// may require them. Any other extension a file uses is ignored with a note, and one it requires
/// refuses the file.
inline constexpr std::string_view kSupportedExtensions[] = {
    "KHR_mesh_quantization",   "KHR_texture_transform",           "KHR_lights_punctual",
    "KHR_materials_unlit",     "KHR_materials_emissive_strength", "KHR_materials_ior",
    "KHR_materials_specular",  "KHR_materials_variants",          "KHR_draco_mesh_compression",
    "EXT_meshopt_compression", "EXT_mesh_gpu_instancing",         "EXT_texture_webp",
    "KHR_texture_basisu",      "KHR_materials_clearcoat",         "KHR_materials_transmission"};

/// Whether `name` is one of kSupportedExtensions.
inline bool supported_extension(std::string_view name) {
    for (std::string_view s : kSupportedExtensions) {
        if (s == name) {
            return true;
        }
    }
    return false;
}

/// A model parsed by tinygltf after dot3's checks, with its images' encoded bytes kept aside
/// (tinygltf never decodes an image).
struct LoadedModel {
    tinygltf::Model model;
    /// Encoded bytes of images given as data: URIs (tinygltf decodes those into a temporary);
    /// images in a bufferView or a supplied file are referenced where they lie, never copied.
    std::map<int, std::vector<unsigned char>> data_uri_images;
    const FileMap *files = nullptr; ///< the files the model was loaded with (outlive the model)
    bool binary = false;
    /// The compression extensions decompress() decoded, e.g. "KHR_draco_mesh_compression"
    /// (comma separated); empty when none.
    std::string decoded;

    /// A GLB's buffer 0 where it lies in the bytes given to load_model, when load_model was
    /// asked to borrow it (and could): model.buffers[0].data is then empty, these are its
    /// bytes, and the bytes given to load_model must outlive the model. Empty when every buffer
    /// is tinygltf's own copy.
    std::span<const unsigned char> bin;

    /// An image's encoded bytes wherever they lie (a bufferView, a supplied file, a data: URI);
    /// empty when it has none. Two images naming the same bytes get the same span.
    std::span<const unsigned char> image_data(int image) const;
};

/// A parsed model and where its buffers' bytes lie, as the accessor readers below take it: from a
/// LoadedModel (whose buffer 0 may be borrowed) or from a bare tinygltf model (every buffer its
/// own copy). Both convert implicitly; the model (and a borrowed buffer) must outlive it.
struct ModelData {
    ModelData(const tinygltf::Model &m) : model(m) {}
    ModelData(const LoadedModel &l) : model(l.model), borrowed_bin(l.bin) {}
    const tinygltf::Model &model;
    std::span<const unsigned char> borrowed_bin; ///< buffer 0's bytes when borrowed

    /// buffers[index]'s bytes (borrowed_bin for a borrowed buffer 0); empty when it does not
    /// exist.
    std::span<const unsigned char> buffer(int index) const;
};

/// Estimates, from declared counts and image headers alone, the bytes a scene of this model
/// will hold once loaded, prepared and uploaded: every node instance of every triangle
/// primitive (attributes, morph targets and indices as floats and 32-bit indices; the prepared
/// interleaved vertices, with flat-normal expansion where NORMAL is absent; the GPU copy) and
/// each distinct image referenced by a texture (RGBA, mips, GPU copy). too_large over
/// limits.budget, naming the largest part.
Status check_model_budget(const LoadedModel &loaded, const LoadLimits &limits);

/// An accessor's declared element count, and its count times its components (0 for an accessor
/// that does not exist: reading it reports that).
std::size_t declared_count(const tinygltf::Model &model, int accessor);
std::size_t declared_floats(const tinygltf::Model &model, int accessor);

/// Bytes of one decoded RGBA image of w x h held while rendering: pixels, the mip chain and the
/// GPU copy with its mips.
std::size_t texture_bytes(std::size_t width, std::size_t height);

/// Validates and parses. See load_gltf for the rules. With `borrow_bin`, a GLB's BIN chunk is
/// not copied: tinygltf parses a GLB whose BIN chunk is cut off, LoadedModel::bin is the real
/// chunk's buffer 0 in `bytes` (every range checked against it, as for a copy), and `bytes` must
/// then outlive `out`. A model with compressed data (decompress reads and writes buffers) gets its
/// copy after all, and LoadedModel::bin stays empty.
Status load_model(std::span<const std::uint8_t> bytes, const FileMap &files,
                  const LoadLimits &limits, LoadedModel &out, bool borrow_bin = false);

/// Decodes a parsed model's compressed data in place (load_model calls it): each
/// EXT_meshopt_compression buffer view into the bytes the view names (libmeshoptimizer, with its
/// filters), each KHR_draco_mesh_compression primitive into a new buffer that its accessors then
/// point at (libdraco). The decoded counts must be the declared ones (unusable, naming the view or
/// primitive, otherwise); both extensions are then removed, so that what reads or writes the model
/// afterwards sees plain glTF. A KHR_texture_basisu texture without a fallback source is unusable.
/// `decoded`, when given, receives the names of the extensions decoded.
Status decompress(tinygltf::Model &model, const LoadLimits &limits, std::string *decoded = nullptr);

/// The image a texture shows: EXT_texture_webp's source when it has one, else its source (the
/// fallback of KHR_texture_basisu and EXT_texture_webp); -1 when none.
int texture_image(const tinygltf::Texture &texture);

/// What read_floats does with a NaN or infinite float: fail with `nonfinite`, or keep it (NORMAL,
/// whose non-finite values the loader replaces).
enum class Nonfinite { error, keep };

/// Reads an accessor as floats (normalized integers converted as glTF says), `components` per
/// element; checks every range in 64-bit arithmetic and, unless `nonfinite` keeps them, that
/// floats are finite.
Result<std::vector<float>> read_floats(const ModelData &model, int accessor, int components,
                                       const LoadLimits &limits, const std::string &what,
                                       Nonfinite nonfinite = Nonfinite::error);

/// An accessor's floats where they lie, when read_floats would give exactly them: FLOAT
/// components, not normalized, not sparse, `components` an element, tightly packed (no stride
/// gap), 4-byte aligned, inside its view and buffer, within limits.max_vertices and all finite.
/// Empty otherwise (then read_floats reads or reports it). The span lives as long as the model's
/// buffers.
std::span<const float> packed_floats(const ModelData &model, int accessor, int components,
                                     const LoadLimits &limits);

/// A primitive's triangle list where it lies, when read_triangles would give exactly it: mode
/// TRIANGLES, an UNSIGNED_INT index accessor, tightly packed, aligned, not sparse, within
/// limits.max_indices and every index below vertex_count (a trailing partial triangle is left
/// out, as to_triangles does). Empty otherwise (then read_triangles reads or reports it).
std::span<const std::uint32_t> packed_triangles(const ModelData &model,
                                                const tinygltf::Primitive &p,
                                                std::size_t vertex_count, const LoadLimits &limits);

/// Reads an index accessor; every index must be below vertex_count.
Result<std::vector<std::uint32_t>> read_indices(const ModelData &model, int accessor,
                                                std::size_t vertex_count, const LoadLimits &limits);

/// Turns a primitive's index list (or implicit 0..n-1) in `mode` into a triangle list. Returns
/// false for points and lines.
bool to_triangles(int mode, std::vector<std::uint32_t> &indices);

/// A primitive's triangle list: its index accessor (every index below vertex_count) or the
/// implicit 0..vertex_count-1, through to_triangles in its mode.
Result<std::vector<std::uint32_t>> read_triangles(const ModelData &model,
                                                  const tinygltf::Primitive &p,
                                                  std::size_t vertex_count,
                                                  const LoadLimits &limits);

} // namespace dot3::gltf
