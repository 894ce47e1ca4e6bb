// `dot3 tangents` and POST /v1/tangents for a scene document: its `gltf` as it is, or its `mesh`
// written as a one-primitive glTF, each given TANGENT by add_tangents.

#include "dot3/render.hpp"
#include "dot3/tangents.hpp"
#include "input/json_values.hpp"
#include "input/parameters_internal.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstring>

namespace dot3 {

namespace {

using json = nlohmann::json;

/// A glTF under construction: one buffer, its views and accessors.
class GlbBuilder {
  public:
    json gltf = {{"asset", {{"version", "2.0"}, {"generator", "dot3 tangents (scene document)"}}}};

    /// A tightly packed view of `bytes`, 4-byte aligned in the buffer; its index.
    int view(std::span<const std::uint8_t> bytes, std::optional<int> target = std::nullopt) {
        const std::size_t offset = bin_.size();
        bin_.insert(bin_.end(), bytes.begin(), bytes.end());
        bin_.resize((bin_.size() + 3) & ~std::size_t(3), 0);
        json v = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bytes.size()}};
        if (target) {
            v["target"] = *target;
        }
        gltf["bufferViews"].push_back(std::move(v));
        return int(gltf["bufferViews"].size()) - 1;
    }

    /// A float accessor of `width` components (VEC2..VEC4) over `values`; its index.
    int floats(const std::vector<float> &values, int width, bool bounds = false) {
        const char *types[] = {"", "SCALAR", "VEC2", "VEC3", "VEC4"};
        const int v = view(bytes_of(values), 34962);
        json a = {{"bufferView", v},
                  {"componentType", 5126},
                  {"count", values.size() / std::size_t(width)},
                  {"type", types[width]}};
        if (bounds) {
            // glTF requires POSITION's min and max.
            std::vector<float> lo(std::size_t(width), 0), hi(std::size_t(width), 0);
            for (std::size_t i = 0; i < values.size(); ++i) {
                const std::size_t c = i % std::size_t(width);
                lo[c] = i < std::size_t(width) ? values[i] : std::min(lo[c], values[i]);
                hi[c] = i < std::size_t(width) ? values[i] : std::max(hi[c], values[i]);
            }
            a["min"] = lo;
            a["max"] = hi;
        }
        gltf["accessors"].push_back(std::move(a));
        return int(gltf["accessors"].size()) - 1;
    }

    int indices(const std::vector<std::uint32_t> &values) {
        const int v = view(bytes_of(values), 34963);
        gltf["accessors"].push_back({{"bufferView", v},
                                     {"componentType", 5125},
                                     {"count", values.size()},
                                     {"type", "SCALAR"}});
        return int(gltf["accessors"].size()) - 1;
    }

    /// An embedded image and the texture that samples it (glTF's default sampler); the
    /// texture's index.
    int texture(std::span<const std::uint8_t> bytes, const char *mime) {
        gltf["images"].push_back({{"bufferView", view(bytes)}, {"mimeType", mime}});
        gltf["textures"].push_back({{"source", gltf["images"].size() - 1}});
        return int(gltf["textures"].size()) - 1;
    }

    /// The GLB: header, JSON chunk (space padded), BIN chunk.
    std::vector<std::uint8_t> glb() {
        gltf["buffers"] = json::array({{{"byteLength", bin_.size()}}});
        std::string text = gltf.dump();
        text.resize((text.size() + 3) & ~std::size_t(3), ' ');
        std::vector<std::uint8_t> out;
        const auto u32 = [&out](std::uint32_t v) {
            for (int i = 0; i < 4; ++i) {
                out.push_back(std::uint8_t(v >> (8 * i)));
            }
        };
        u32(0x46546C67); // "glTF"
        u32(2);
        u32(std::uint32_t(12 + 8 + text.size() + 8 + bin_.size()));
        u32(std::uint32_t(text.size()));
        u32(0x4E4F534A); // "JSON"
        out.insert(out.end(), text.begin(), text.end());
        u32(std::uint32_t(bin_.size()));
        u32(0x004E4942); // "BIN\0"
        out.insert(out.end(), bin_.begin(), bin_.end());
        return out;
    }

  private:
    template <typename T> static std::span<const std::uint8_t> bytes_of(const std::vector<T> &v) {
        return {reinterpret_cast<const std::uint8_t *>(v.data()), v.size() * sizeof(T)};
    }
    std::vector<std::uint8_t> bin_;
};

/// glTF's name for an image's format, from its first bytes; nullptr for one glTF has no name for.
const char *mime_of(std::span<const std::uint8_t> bytes) {
    static constexpr std::uint8_t kPng[] = {0x89, 'P', 'N', 'G'};
    static constexpr std::uint8_t kJpeg[] = {0xFF, 0xD8, 0xFF};
    if (bytes.size() >= 4 && std::memcmp(bytes.data(), kPng, 4) == 0) {
        return "image/png";
    }
    if (bytes.size() >= 3 && std::memcmp(bytes.data(), kJpeg, 3) == 0) {
        return "image/jpeg";
    }
    return nullptr;
}

/// The document's `$.textures.<name>` for the GLB: the image's bytes as given, or, for a
/// DirectX-style normal map (`normal_y: "down"`), the decoded map with its green flipped and
/// encoded as PNG, since glTF reads normal maps green-up. -1 where there is none.
Result<int> document_texture(GlbBuilder &out, const json &doc, const char *name, const Scene &scene,
                             const TextureRef &ref, bool flip_green) {
    const json *t = doc.contains("textures") ? &doc["textures"] : nullptr;
    if (t == nullptr || !t->contains(name) || ref.texture < 0) {
        return -1;
    }
    if (flip_green) {
        Image image = scene.textures[std::size_t(ref.texture)].image;
        for (std::size_t i = 1; i < image.rgba.size(); i += 4) {
            image.rgba[i] = std::uint8_t(255 - image.rgba[i]);
        }
        DOT3_TRY(png, encode_png(image));
        return out.texture(*png, "image/png");
    }
    DOT3_TRY(bytes, decode_data_uri((*t)[name].get<std::string>()));
    const char *mime = mime_of(*bytes);
    if (mime == nullptr) {
        // Decoded above as an image dot3 reads; glTF names only PNG and JPEG: written as PNG.
        DOT3_TRY(png, encode_png(scene.textures[std::size_t(ref.texture)].image));
        return out.texture(*png, "image/png");
    }
    return out.texture(*bytes, mime);
}

/// The document's mesh and material as a one-primitive GLB (without TANGENT yet).
Result<std::vector<std::uint8_t>> mesh_glb(const json &doc, const Scene &scene,
                                           std::vector<std::string> *notes) {
    const Primitive &p = scene.primitives.at(0);
    const Material &m = scene.materials.at(0);
    GlbBuilder out;
    json attributes = {{"POSITION", out.floats(p.positions, 3, true)}};
    if (!p.normals.empty()) {
        attributes["NORMAL"] = out.floats(p.normals, 3);
    }
    if (!p.uvs.empty()) {
        attributes["TEXCOORD_0"] = out.floats(p.uvs[0], 2);
    }
    json primitive = {
        {"attributes", attributes}, {"indices", out.indices(p.indices)}, {"material", 0}};

    json pbr = {{"baseColorFactor", m.base_color},
                {"metallicFactor", m.metallic},
                {"roughnessFactor", m.roughness}};
    json material = {{"pbrMetallicRoughness", pbr}};
    DOT3_TRY(base, document_texture(out, doc, "base_color", scene, m.base_color_texture, false));
    if (*base >= 0) {
        material["pbrMetallicRoughness"]["baseColorTexture"] = {{"index", *base}};
    }
    DOT3_TRY(normal,
             document_texture(out, doc, "normal", scene, m.normal_texture, m.normal_y_down));
    if (*normal >= 0) {
        material["normalTexture"] = {{"index", *normal}, {"scale", m.normal_scale}};
    }
    const float emission = std::max({m.emissive[0], m.emissive[1], m.emissive[2]});
    if (emission > 0) {
        // glTF's emissiveFactor is at most 1; KHR_materials_emissive_strength carries the rest.
        const float strength = std::max(emission, 1.0f);
        material["emissiveFactor"] = {m.emissive[0] / strength, m.emissive[1] / strength,
                                      m.emissive[2] / strength};
        if (strength > 1) {
            material["extensions"]["KHR_materials_emissive_strength"] = {
                {"emissiveStrength", strength}};
            out.gltf["extensionsUsed"] = {"KHR_materials_emissive_strength"};
        }
    }
    out.gltf["materials"] = json::array({material});
    out.gltf["meshes"] = json::array({{{"primitives", json::array({primitive})}}});
    out.gltf["nodes"] = json::array({{{"mesh", 0}}});
    out.gltf["scenes"] = json::array({{{"nodes", {0}}}});
    out.gltf["scene"] = 0;

    if (notes != nullptr) {
        std::vector<std::string> dropped;
        if (doc.contains("textures") && doc["textures"].contains("gloss")) {
            dropped.push_back("$.textures.gloss");
        }
        if (doc.contains("material")) {
            for (const char *k : {"specular", "shininess"}) {
                if (doc["material"].contains(k)) {
                    dropped.push_back(std::string("$.material.") + k);
                }
            }
        }
        if (!dropped.empty()) {
            std::string list;
            for (const auto &d : dropped) {
                list += (list.empty() ? "" : ", ") + d;
            }
            notes->push_back(list + ": glTF has no such material field; not written to the GLB");
        }
        if (m.normal_y_down && *normal >= 0) {
            notes->push_back("$.textures.normal: written with its green flipped, since glTF reads "
                             "normal maps green-up (normal_y \"down\" in the document)");
        }
    }
    return out.glb();
}

} // namespace

Result<std::vector<std::uint8_t>> add_tangents_to_document(std::string_view document,
                                                           const FileMap &files, BasisMethod method,
                                                           const LoadLimits &limits, int threads,
                                                           std::vector<std::string> *notes) {
    // The whole document is checked as a render checks it, so its errors are the same.
    DOT3_TRY(parsed, parse_scene_document(document, files, limits));
    const json doc = json::parse(document);
    if (notes != nullptr) {
        std::string rest;
        std::vector<std::string_view> keys = document_keys("");
        keys.push_back("lights");
        for (std::string_view k : keys) {
            if (doc.contains(k)) {
                rest += (rest.empty() ? "$." : ", $.") + std::string(k);
            }
        }
        if (!rest.empty()) {
            notes->push_back(rest + ": how to render, not part of the asset; not written");
        }
    }
    if (doc.contains("gltf")) {
        if (notes != nullptr && (doc.contains("textures") || doc.contains("material"))) {
            notes->push_back("$.gltf is written as it is: the document's textures and material, "
                             "which a render applies over it, are not");
        }
        const json &g = doc["gltf"];
        std::vector<std::uint8_t> bytes;
        if (g.is_string()) {
            DOT3_TRY(b, decode_data_uri(g.get<std::string>()));
            bytes = std::move(b.value());
        } else {
            const std::string dumped = g.dump();
            bytes.assign(dumped.begin(), dumped.end());
        }
        return add_tangents(bytes, files, method, limits, threads, notes);
    }
    DOT3_TRY(glb, mesh_glb(doc, parsed->scene, notes));
    return add_tangents(*glb, {}, method, limits, threads, notes);
}

} // namespace dot3
