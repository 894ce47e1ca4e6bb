#include "gltf_builder.hpp"

#include "dot3/image.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace dot3::test {

int GltfAsset::add_view(const void *data, std::size_t bytes, int stride) {
    while (bin.size() % 4 != 0) {
        bin.push_back(0);
    }
    const std::size_t offset = bin.size();
    bin.resize(offset + bytes);
    std::memcpy(bin.data() + offset, data, bytes);
    nlohmann::json view = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bytes}};
    if (stride > 0) {
        view["byteStride"] = stride;
    }
    json["bufferViews"].push_back(view);
    return int(json["bufferViews"].size()) - 1;
}

int GltfAsset::add_accessor(const std::vector<float> &data, const char *type, int components) {
    const int view = add_view(data.data(), data.size() * 4);
    nlohmann::json a = {{"bufferView", view},
                        {"componentType", 5126},
                        {"count", data.size() / std::size_t(components)},
                        {"type", type}};
    if (std::string(type) == "VEC3" && json["accessors"].empty()) {
        // POSITION needs min and max.
        std::vector<float> mn(3, 1e30f), mx(3, -1e30f);
        for (std::size_t i = 0; i < data.size(); ++i) {
            mn[i % 3] = std::min(mn[i % 3], data[i]);
            mx[i % 3] = std::max(mx[i % 3], data[i]);
        }
        a["min"] = mn;
        a["max"] = mx;
    }
    json["accessors"].push_back(a);
    return int(json["accessors"].size()) - 1;
}

int GltfAsset::add_indices(const std::vector<std::uint32_t> &indices) {
    const int view = add_view(indices.data(), indices.size() * 4);
    json["accessors"].push_back({{"bufferView", view},
                                 {"componentType", 5125},
                                 {"count", indices.size()},
                                 {"type", "SCALAR"}});
    return int(json["accessors"].size()) - 1;
}

int GltfAsset::add_texture(const std::vector<std::uint8_t> &png) {
    const int view = add_view(png.data(), png.size());
    json["images"].push_back({{"bufferView", view}, {"mimeType", "image/png"}});
    json["textures"].push_back({{"source", int(json["images"].size()) - 1}});
    return int(json["textures"].size()) - 1;
}

void GltfAsset::finish() {
    while (bin.size() % 4 != 0) {
        bin.push_back(0);
    }
    json["buffers"] = nlohmann::json::array({{{"byteLength", bin.size()}}});
}

std::vector<std::uint8_t> GltfAsset::glb() {
    finish();
    return make_glb(json.dump(), bin);
}

std::string GltfAsset::gltf_with_data_uri() {
    finish();
    nlohmann::json j = json;
    j["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64(bin);
    return j.dump();
}

GltfAsset asset_from_mesh(const TestMesh &m, bool tangents) {
    GltfAsset a;
    a.json = {{"asset", {{"version", "2.0"}}},        {"scene", 0},
              {"scenes", {{{"nodes", {0}}}}},         {"nodes", {{{"mesh", 0}}}},
              {"accessors", nlohmann::json::array()}, {"bufferViews", nlohmann::json::array()}};
    nlohmann::json attributes;
    attributes["POSITION"] = a.add_accessor(m.positions, "VEC3", 3);
    if (!m.normals.empty()) {
        attributes["NORMAL"] = a.add_accessor(m.normals, "VEC3", 3);
    }
    if (!m.uvs.empty()) {
        attributes["TEXCOORD_0"] = a.add_accessor(m.uvs, "VEC2", 2);
    }
    if (tangents) {
        std::vector<float> t;
        for (std::size_t v = 0; v < m.vertex_count(); ++v) {
            t.insert(t.end(), {1, 0, 0, 1});
        }
        attributes["TANGENT"] = a.add_accessor(t, "VEC4", 4);
    }
    const int indices = a.add_indices(m.indices);
    a.json["meshes"] = {{{"primitives", {{{"attributes", attributes}, {"indices", indices}}}}}};
    return a;
}

std::vector<std::uint8_t> make_glb(const std::string &json_text,
                                   const std::vector<std::uint8_t> &bin) {
    std::string json = json_text;
    while (json.size() % 4 != 0) {
        json += ' ';
    }
    std::vector<std::uint8_t> out;
    const auto put32 = [&](std::uint32_t v) {
        for (int i = 0; i < 4; ++i) {
            out.push_back(std::uint8_t(v >> (8 * i)));
        }
    };
    const std::size_t total = 12 + 8 + json.size() + (bin.empty() ? 0 : 8 + bin.size());
    put32(0x46546C67);
    put32(2);
    put32(std::uint32_t(total));
    put32(std::uint32_t(json.size()));
    put32(0x4E4F534A);
    out.insert(out.end(), json.begin(), json.end());
    if (!bin.empty()) {
        put32(std::uint32_t(bin.size()));
        put32(0x004E4942);
        out.insert(out.end(), bin.begin(), bin.end());
    }
    return out;
}

std::string base64(const std::vector<std::uint8_t> &b) {
    static const char *t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    std::size_t i = 0;
    for (; i + 2 < b.size(); i += 3) {
        const std::uint32_t v = std::uint32_t(b[i]) << 16 | std::uint32_t(b[i + 1]) << 8 | b[i + 2];
        out += {t[v >> 18], t[(v >> 12) & 63], t[(v >> 6) & 63], t[v & 63]};
    }
    if (i + 1 == b.size()) {
        const std::uint32_t v = std::uint32_t(b[i]) << 16;
        out += {t[v >> 18], t[(v >> 12) & 63], '=', '='};
    } else if (i + 2 == b.size()) {
        const std::uint32_t v = std::uint32_t(b[i]) << 16 | std::uint32_t(b[i + 1]) << 8;
        out += {t[v >> 18], t[(v >> 12) & 63], t[(v >> 6) & 63], '='};
    }
    return out;
}

std::vector<std::uint8_t> solid_png(int w, int h, std::uint8_t r, std::uint8_t g, std::uint8_t b,
                                    std::uint8_t a) {
    dot3::Image image;
    image.width = w;
    image.height = h;
    for (int i = 0; i < w * h; ++i) {
        image.rgba.insert(image.rgba.end(), {r, g, b, a});
    }
    return dot3::encode_png(image).value();
}

std::vector<std::uint8_t> striped_normal_png(int size, int stripes) {
    dot3::Image image;
    image.width = image.height = size;
    for (int y = 0; y < size; ++y) {
        for (int x = 0; x < size; ++x) {
            const bool left = (x * stripes * 2 / size) % 2 == 0;
            // n = (+-0.5, 0, 0.866) encoded as n * 0.5 + 0.5.
            image.rgba.insert(image.rgba.end(), {std::uint8_t(left ? 191 : 64), 128, 238, 255});
        }
    }
    return dot3::encode_png(image).value();
}

GltfAsset bending_cylinder(int segments, int rings, float degrees, bool skinned, float blend,
                           bool all_on_tip) {
    const TestMesh m = cylinder(segments, rings);
    GltfAsset a = asset_from_mesh(m);
    const int normal = a.add_texture(striped_normal_png());
    a.json["materials"] = {{{"normalTexture", {{"index", normal}}},
                            {"pbrMetallicRoughness",
                             {{"baseColorFactor", {0.8, 0.8, 0.8, 1}}, {"metallicFactor", 0}}}}};
    a.json["meshes"][0]["primitives"][0]["material"] = 0;
    if (!skinned) {
        return a;
    }
    std::vector<std::uint16_t> joints;
    std::vector<float> weights;
    for (std::size_t v = 0; v < m.vertex_count(); ++v) {
        const float y = m.positions[v * 3 + 1];
        const float tip = all_on_tip ? 1.0f : std::clamp((y + blend / 2) / blend, 0.0f, 1.0f);
        joints.insert(joints.end(), {0, 1, 0, 0});
        weights.insert(weights.end(), {1 - tip, tip, 0, 0});
    }
    const int jview = a.add_view(joints.data(), joints.size() * 2);
    a.json["accessors"].push_back({{"bufferView", jview},
                                   {"componentType", 5123},
                                   {"count", m.vertex_count()},
                                   {"type", "VEC4"}});
    a.json["meshes"][0]["primitives"][0]["attributes"]["JOINTS_0"] =
        int(a.json["accessors"].size()) - 1;
    a.json["meshes"][0]["primitives"][0]["attributes"]["WEIGHTS_0"] =
        a.add_accessor(weights, "VEC4", 4);
    // Inverse bind matrices: the joints' bind-pose world transforms are translations.
    const std::vector<float> ibm = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 1, 0, 1,
                                    1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    const int ibm_accessor = a.add_accessor(ibm, "MAT4", 16);
    a.json["skins"] = {
        {{"joints", {1, 2}}, {"inverseBindMatrices", ibm_accessor}, {"skeleton", 1}}};
    a.json["nodes"][0]["skin"] = 0;
    a.json["nodes"].push_back({{"name", "root"}, {"translation", {0, -1, 0}}, {"children", {2}}});
    a.json["nodes"].push_back({{"name", "tip"}, {"translation", {0, 1, 0}}});
    a.json["scenes"][0]["nodes"] = {0, 1};
    const float half = degrees * 3.14159265358979f / 360.0f;
    const int input = a.add_accessor({0.0f, 1.0f}, "SCALAR", 1);
    a.json["accessors"][std::size_t(input)]["min"] = {0.0};
    a.json["accessors"][std::size_t(input)]["max"] = {1.0};
    const int output =
        a.add_accessor({0, 0, 0, 1, 0, 0, std::sin(half), std::cos(half)}, "VEC4", 4);
    a.json["animations"] = {
        {{"name", "bend"},
         {"samplers", {{{"input", input}, {"output", output}, {"interpolation", "LINEAR"}}}},
         {"channels", {{{"sampler", 0}, {"target", {{"node", 2}, {"path", "rotation"}}}}}}}};
    return a;
}

} // namespace dot3::test
