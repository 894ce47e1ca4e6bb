// libFuzzer target: the glTF/GLB loader (with its Draco, meshopt, WebP, instancing and variant
// paths: corpus/gltf has a seed for each), lint's glTF validation and checks, and the tangents
// writer on arbitrary bytes. Any crash,
// hang, sanitizer report or leak is a bug; errors are expected.

#include "dot3/lint.hpp"
#include "dot3/scene.hpp"
#include "dot3/tangents.hpp"

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    dot3::LoadLimits limits;
    limits.max_bytes = 1 << 20;
    limits.max_vertices = 1 << 16;
    limits.max_indices = 1 << 18;
    limits.image.max_side = 512;
    limits.image.max_pixels = 1 << 18;
    std::span<const std::uint8_t> bytes(data, size);
    dot3::FileMap files{
        {"a.bin", std::vector<std::uint8_t>(data, data + std::min<std::size_t>(size, 256))}};
    (void)dot3::validate_gltf(bytes, files, limits);
    auto scene = dot3::load_gltf(bytes, files, limits);
    if (scene) {
        (void)dot3::lint_scene(*scene);
    }
    if (scene && !scene->variants.empty()) {
        (void)dot3::select_variant(*scene, scene->variants.back());
    }
    if (scene && !scene->primitives.empty()) {
        (void)dot3::add_tangents(bytes, files, dot3::BasisMethod::mikktspace, limits);
    }
    return 0;
}
