// libFuzzer target: the JSON scene document parser and the request overrides.

#include "dot3/render.hpp"

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    dot3::LoadLimits limits;
    limits.max_bytes = 1 << 20;
    limits.max_vertices = 1 << 16;
    limits.max_indices = 1 << 18;
    limits.image.max_side = 512;
    limits.image.max_pixels = 1 << 18;
    const std::string_view text(reinterpret_cast<const char *>(data), size);
    auto doc = dot3::parse_scene_document(text, {}, limits);
    if (doc) {
        // Split the input into a key and a value for the overrides too.
        const auto cut = text.find('=');
        if (cut != std::string_view::npos) {
            std::map<std::string, std::string, std::less<>> p{
                {std::string(text.substr(0, std::min<std::size_t>(cut, 16))),
                 std::string(text.substr(cut + 1, 64))}};
            (void)dot3::apply_overrides(doc->options, p);
        }
    }
    return 0;
}
