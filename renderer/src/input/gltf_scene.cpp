// glTF model -> dot3::Scene: nodes walked without recursion (the graph must be a forest),
// transforms baked into world space, materials mapped onto the DOT3 shading model, referenced
// images decoded by dot3 with limits.

#include "dot3/lint.hpp"
#include "dot3/scene.hpp"

#include "input/gltf_model.hpp"
#include "input/normal_fallback.hpp"
#include "math.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>

namespace dot3 {

namespace {

using Mat4 = Mat4d;

using detail::det3;
using detail::multiply;
using detail::normal_matrix;
Mat4 identity() {
    return detail::identity4d();
}

Mat4 local_matrix(const tinygltf::Node &n) {
    if (n.matrix.size() == 16) {
        Mat4 m;
        for (int i = 0; i < 16; ++i) {
            m[std::size_t(i)] = n.matrix[std::size_t(i)];
        }
        return m;
    }
    std::array<double, 3> t{0, 0, 0}, s{1, 1, 1};
    std::array<double, 4> q{0, 0, 0, 1};
    if (n.translation.size() == 3)
        std::copy(n.translation.begin(), n.translation.end(), t.begin());
    if (n.rotation.size() == 4)
        std::copy(n.rotation.begin(), n.rotation.end(), q.begin());
    if (n.scale.size() == 3)
        std::copy(n.scale.begin(), n.scale.end(), s.begin());
    return detail::trs(t, q, s);
}

// A sampler's wrap mode as dot3 keeps it: one of glTF's three, else REPEAT (the validator's
// findings name a bad one).
int wrap_mode(int mode) {
    return mode == 33071 || mode == 33648 ? mode : 10497;
}

// A sampler's filter as dot3 keeps it: glTF's values (NEAREST, LINEAR and, for the min filter, the
// four mipmapped ones), else 0 (none given; the validator's findings name a bad one).
int filter_mode(int mode, bool min) {
    const bool mipmapped = mode >= 9984 && mode <= 9987;
    return mode == 9728 || mode == 9729 || (min && mipmapped) ? mode : 0;
}

// An extension's integer property, or `otherwise` when it is absent or not an integer: tinygltf's
// GetNumberAsInt() converts a real with int(), undefined past int's range ("light": 1e10).
int int_or(const tinygltf::Value &object, const char *key, int otherwise) {
    return object.Has(key) && object.Get(key).IsInt() ? object.Get(key).GetNumberAsInt()
                                                      : otherwise;
}

TextureRef texture_ref(const tinygltf::Model &model, int index, int texcoord,
                       const tinygltf::ExtensionMap &ext) {
    TextureRef r;
    if (index < 0 || std::size_t(index) >= model.textures.size()) {
        return r;
    }
    r.texture = index;
    r.texcoord = texcoord;
    if (const int sampler = model.textures[std::size_t(index)].sampler;
        sampler >= 0 && std::size_t(sampler) < model.samplers.size()) {
        r.wrap_s = wrap_mode(model.samplers[std::size_t(sampler)].wrapS);
        r.wrap_t = wrap_mode(model.samplers[std::size_t(sampler)].wrapT);
        r.min_filter = filter_mode(model.samplers[std::size_t(sampler)].minFilter, true);
        r.mag_filter = filter_mode(model.samplers[std::size_t(sampler)].magFilter, false);
    }
    if (auto it = ext.find("KHR_texture_transform"); it != ext.end() && it->second.IsObject()) {
        const auto &t = it->second;
        if (t.Has("offset") && t.Get("offset").ArrayLen() == 2) {
            r.offset = {float(t.Get("offset").Get(0).GetNumberAsDouble()),
                        float(t.Get("offset").Get(1).GetNumberAsDouble())};
        }
        if (t.Has("rotation")) {
            r.rotation = float(t.Get("rotation").GetNumberAsDouble());
        }
        if (t.Has("scale") && t.Get("scale").ArrayLen() == 2) {
            r.scale = {float(t.Get("scale").Get(0).GetNumberAsDouble()),
                       float(t.Get("scale").Get(1).GetNumberAsDouble())};
        }
        r.texcoord = int_or(t, "texCoord", r.texcoord);
    }
    return r;
}

// A number of an extension object, clamped to [lo, hi]; `fallback` where it is absent or not a
// number (the validator's findings already say so).
float extension_number(const tinygltf::Value &e, const char *key, float fallback, float lo,
                       float hi) {
    if (!e.IsObject() || !e.Has(key) || !e.Get(key).IsNumber()) {
        return fallback;
    }
    const double v = e.Get(key).GetNumberAsDouble();
    return std::isfinite(v) ? std::clamp(float(v), lo, hi) : fallback;
}

// A textureInfo inside a material extension (tinygltf keeps those as JSON values): its index,
// texCoord and own KHR_texture_transform, as texture_ref reads a core one. `scale`, when given,
// receives a normalTextureInfo's scale.
TextureRef extension_texture(const tinygltf::Model &model, const tinygltf::Value &e,
                             const char *key, float *scale = nullptr) {
    if (!e.IsObject() || !e.Has(key) || !e.Get(key).IsObject()) {
        return {};
    }
    const tinygltf::Value &info = e.Get(key);
    if (!info.Has("index") || !info.Get("index").IsInt()) {
        return {};
    }
    const int texcoord = int_or(info, "texCoord", 0);
    tinygltf::ExtensionMap extensions;
    if (info.Has("extensions") && info.Get("extensions").IsObject()) {
        const tinygltf::Value &x = info.Get("extensions");
        for (const std::string &name : x.Keys()) {
            extensions.emplace(name, x.Get(name));
        }
    }
    if (scale != nullptr && info.Has("scale") && info.Get("scale").IsNumber() &&
        std::isfinite(info.Get("scale").GetNumberAsDouble())) {
        *scale = float(info.Get("scale").GetNumberAsDouble());
    }
    return texture_ref(model, int_or(info, "index", -1), texcoord, extensions);
}

// The material extensions shading pbr reads: KHR_materials_unlit, KHR_materials_ior,
// KHR_materials_specular, KHR_materials_clearcoat and KHR_materials_transmission.
void read_material_extensions(const tinygltf::Model &model, const tinygltf::Material &m,
                              Material &out) {
    out.unlit = m.extensions.count("KHR_materials_unlit") != 0;
    if (auto e = m.extensions.find("KHR_materials_ior"); e != m.extensions.end()) {
        // ior 0 is the extension's own value for "as large as it goes": a mirror-like F0 of 1.
        const float ior = extension_number(e->second, "ior", 1.5f, 0.0f, 1e4f);
        out.ior = ior == 0 ? 1e4f : std::max(ior, 1.0f);
    }
    if (auto e = m.extensions.find("KHR_materials_specular"); e != m.extensions.end()) {
        out.specular_factor = extension_number(e->second, "specularFactor", 1, 0, 1);
        if (e->second.Has("specularColorFactor") &&
            e->second.Get("specularColorFactor").ArrayLen() == 3) {
            for (int i = 0; i < 3; ++i) {
                const auto &c = e->second.Get("specularColorFactor").Get(i);
                out.specular_color_factor[std::size_t(i)] =
                    c.IsNumber() ? std::clamp(float(c.GetNumberAsDouble()), 0.0f, 1e4f) : 1.0f;
            }
        }
        out.specular_texture = extension_texture(model, e->second, "specularTexture");
        out.specular_color_texture = extension_texture(model, e->second, "specularColorTexture");
    }
    if (auto e = m.extensions.find("KHR_materials_clearcoat"); e != m.extensions.end()) {
        out.has_clearcoat = true;
        out.clearcoat = extension_number(e->second, "clearcoatFactor", 0, 0, 1);
        out.clearcoat_texture = extension_texture(model, e->second, "clearcoatTexture");
        out.clearcoat_roughness = extension_number(e->second, "clearcoatRoughnessFactor", 0, 0, 1);
        out.clearcoat_roughness_texture =
            extension_texture(model, e->second, "clearcoatRoughnessTexture");
        out.clearcoat_normal_texture = extension_texture(model, e->second, "clearcoatNormalTexture",
                                                         &out.clearcoat_normal_scale);
    }
    if (auto e = m.extensions.find("KHR_materials_transmission"); e != m.extensions.end()) {
        out.transmission = extension_number(e->second, "transmissionFactor", 0, 0, 1);
        out.transmission_texture = extension_texture(model, e->second, "transmissionTexture");
    }
}

Material convert_material(const tinygltf::Model &model, const tinygltf::Material &m) {
    Material out;
    const auto &pbr = m.pbrMetallicRoughness;
    for (int i = 0; i < 4 && std::size_t(i) < pbr.baseColorFactor.size(); ++i) {
        out.base_color[std::size_t(i)] = float(pbr.baseColorFactor[std::size_t(i)]);
    }
    out.base_color_texture =
        texture_ref(model, pbr.baseColorTexture.index, pbr.baseColorTexture.texCoord,
                    pbr.baseColorTexture.extensions);
    out.normal_texture = texture_ref(model, m.normalTexture.index, m.normalTexture.texCoord,
                                     m.normalTexture.extensions);
    out.normal_scale = float(m.normalTexture.scale);
    // Metallic-roughness onto Blinn-Phong: specular colour = mix(0.04, base colour, metallic);
    // shininess from roughness (alpha = roughness^2, n = 2 / alpha^2 - 2, Walter et al. 2007);
    // the metallicRoughness texture's green channel gives a per-pixel gloss of 1 - roughness.
    const float metallic = float(pbr.metallicFactor),
                roughness = std::clamp(float(pbr.roughnessFactor), 0.03f, 1.0f);
    for (int i = 0; i < 3; ++i) {
        out.specular[std::size_t(i)] =
            0.04f * (1 - metallic) + out.base_color[std::size_t(i)] * metallic;
    }
    const float alpha = roughness * roughness;
    out.shininess = std::clamp(2.0f / (alpha * alpha) - 2.0f, 1.0f, 2048.0f);
    out.gloss_texture =
        texture_ref(model, pbr.metallicRoughnessTexture.index,
                    pbr.metallicRoughnessTexture.texCoord, pbr.metallicRoughnessTexture.extensions);
    out.gloss_from_roughness = out.gloss_texture.texture >= 0;
    // The same factors as they are, for shading pbr.
    out.metallic = std::clamp(metallic, 0.0f, 1.0f);
    out.roughness = std::clamp(float(pbr.roughnessFactor), 0.0f, 1.0f);
    out.occlusion_texture = texture_ref(model, m.occlusionTexture.index,
                                        m.occlusionTexture.texCoord, m.occlusionTexture.extensions);
    out.occlusion_strength = std::clamp(float(m.occlusionTexture.strength), 0.0f, 1.0f);
    out.emissive_texture = texture_ref(model, m.emissiveTexture.index, m.emissiveTexture.texCoord,
                                       m.emissiveTexture.extensions);
    float emissive_strength = 1;
    if (auto e = m.extensions.find("KHR_materials_emissive_strength");
        e != m.extensions.end() && e->second.Has("emissiveStrength") &&
        e->second.Get("emissiveStrength").IsNumber()) {
        emissive_strength =
            std::clamp(float(e->second.Get("emissiveStrength").GetNumberAsDouble()), 0.0f, 1e6f);
    }
    for (int i = 0; i < 3 && std::size_t(i) < m.emissiveFactor.size(); ++i) {
        out.emissive[std::size_t(i)] =
            std::clamp(float(m.emissiveFactor[std::size_t(i)]), 0.0f, 1.0f) * emissive_strength;
    }
    out.double_sided = m.doubleSided;
    out.alpha_mode = m.alphaMode == "MASK"    ? AlphaMode::mask
                     : m.alphaMode == "BLEND" ? AlphaMode::blend
                                              : AlphaMode::opaque;
    out.alpha_cutoff = float(m.alphaCutoff);
    return out;
}

// How a direction goes through a node's matrix: a normal by its cofactor (normal_matrix), any
// other direction by its linear part.
enum class Direction { normal, vector };

// Directions (the first 3 of every `stride` floats) through a matrix. Renormalized when `unit`
// (one that comes out zero is kept as it was); otherwise lengths change with the matrix, as a
// delta's must.
void transform_directions(const Mat4 &m, Direction kind, std::vector<float> &v, std::size_t stride,
                          bool unit) {
    const auto c = normal_matrix(m);
    for (std::size_t i = 0; i + stride <= v.size(); i += stride) {
        const double x = v[i], y = v[i + 1], z = v[i + 2];
        const std::array<double, 3> r = kind == Direction::normal
                                            ? detail::transform_vector(c, x, y, z)
                                            : detail::transform_vector(m, x, y, z);
        const double l = unit ? std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]) : 1;
        for (std::size_t k = 0; k < 3; ++k) {
            if (!unit) {
                v[i + k] = float(r[k]);
            } else if (l > 0) {
                v[i + k] = float(r[k] / l);
            }
        }
    }
}

// JOINTS_n/WEIGHTS_n of a skinned primitive: the four largest of up to eight influences a vertex,
// weights summing to one, every joint in the skin.
Status read_influences(const tinygltf::Model &model, const tinygltf::Primitive &p,
                       const std::string &where, const LoadLimits &limits, std::size_t joint_count,
                       Primitive &out) {
    const std::size_t n = out.vertex_count();
    std::vector<float> joints[2], weights[2];
    for (int set = 0; set < 2; ++set) {
        const std::string js = "JOINTS_" + std::to_string(set),
                          ws = "WEIGHTS_" + std::to_string(set);
        if (!p.attributes.count(js) || !p.attributes.count(ws)) {
            break;
        }
        const int ja = p.attributes.at(js), wa = p.attributes.at(ws);
        if (ja >= 0 && std::size_t(ja) < model.accessors.size() &&
            (model.accessors[std::size_t(ja)].componentType == TINYGLTF_COMPONENT_TYPE_FLOAT ||
             model.accessors[std::size_t(ja)].normalized)) {
            return Error{ErrorCode::unusable,
                         where + ": " + js + " must be unsigned bytes or shorts"};
        }
        auto j = gltf::read_floats(model, ja, 4, limits, where + " " + js);
        if (!j)
            return j.error();
        auto w = gltf::read_floats(model, wa, 4, limits, where + " " + ws);
        if (!w)
            return w.error();
        if (j->size() != n * 4 || w->size() != n * 4) {
            return Error{ErrorCode::unusable,
                         where + ": " + js + " or " + ws + " has a different count from POSITION"};
        }
        joints[set] = std::move(j.value());
        weights[set] = std::move(w.value());
    }
    out.joints.resize(n * 4);
    out.weights.resize(n * 4);
    for (std::size_t v = 0; v < n; ++v) {
        std::array<std::pair<float, float>, 8> influences{}; // weight, joint
        int count = 0;
        for (int set = 0; set < 2; ++set) {
            for (int k = 0; k < 4 && !joints[set].empty(); ++k) {
                const float j = joints[set][v * 4 + std::size_t(k)],
                            w = weights[set][v * 4 + std::size_t(k)];
                if (w > 0 && std::size_t(j) >= joint_count) {
                    return Error{ErrorCode::unusable, "index_out_of_range: " + where + ": JOINTS_" +
                                                          std::to_string(set) + " names joint " +
                                                          std::to_string(std::size_t(j)) +
                                                          " of a skin with " +
                                                          std::to_string(joint_count)};
                }
                influences[std::size_t(count++)] = {std::max(w, 0.0f),
                                                    std::size_t(j) < joint_count ? j : 0.0f};
            }
        }
        std::partial_sort(influences.begin(), influences.begin() + 4, influences.begin() + count,
                          [](auto a, auto b) { return a.first > b.first; });
        float sum = 0;
        for (int k = 0; k < 4; ++k)
            sum += influences[std::size_t(k)].first;
        for (int k = 0; k < 4; ++k) {
            out.joints[v * 4 + std::size_t(k)] = influences[std::size_t(k)].second;
            out.weights[v * 4 + std::size_t(k)] =
                sum > 0 ? influences[std::size_t(k)].first / sum : (k == 0 ? 1.0f : 0.0f);
        }
    }
    return Ok{};
}

// Skin influences (see read_influences), morph targets and their default weights.
Status read_deformation(const tinygltf::Model &model, const tinygltf::Node &node, int node_index,
                        const tinygltf::Primitive &p, const std::string &where,
                        const LoadLimits &limits, const std::vector<Skin> &skins, Primitive &out) {
    const std::size_t n = out.vertex_count();
    out.node = node_index;
    if (node.skin >= 0 && p.attributes.count("JOINTS_0") && p.attributes.count("WEIGHTS_0")) {
        if (auto s = read_influences(model, p, where, limits,
                                     skins[std::size_t(node.skin)].joints.size(), out);
            !s) {
            return s;
        }
        out.skin = node.skin;
    }
    if (p.targets.size() > 64) {
        return Error{ErrorCode::too_large, where + ": more than 64 morph targets"};
    }
    if (p.targets.size() * n > limits.max_total_vertices) {
        return Error{ErrorCode::too_large, where + ": morph targets hold more than " +
                                               std::to_string(limits.max_total_vertices) +
                                               " vertices"};
    }
    for (std::size_t ti = 0; ti < p.targets.size(); ++ti) {
        MorphTarget target;
        const std::string tw = where + ".targets[" + std::to_string(ti) + "]";
        const std::pair<const char *, std::vector<float> *> attrs[3] = {
            {"POSITION", &target.positions},
            {"NORMAL", &target.normals},
            {"TANGENT", &target.tangents}};
        for (const auto &[name, dst] : attrs) {
            auto it = p.targets[ti].find(name);
            if (it == p.targets[ti].end()) {
                continue;
            }
            auto r = gltf::read_floats(model, it->second, 3, limits, tw + " " + name);
            if (!r)
                return r.error();
            if (r->size() != n * 3) {
                return Error{ErrorCode::unusable,
                             tw + ": " + name + " has a different count from POSITION"};
            }
            *dst = std::move(r.value());
        }
        out.targets.push_back(std::move(target));
    }
    const auto &mesh = model.meshes[std::size_t(node.mesh)];
    const auto &defaults = !node.weights.empty() ? node.weights : mesh.weights;
    out.morph_weights.assign(out.targets.size(), 0.0f);
    for (std::size_t i = 0; i < out.targets.size() && i < defaults.size(); ++i) {
        out.morph_weights[i] = float(defaults[i]);
    }
    return Ok{};
}

bool has_rig(const tinygltf::Model &model) {
    if (!model.skins.empty() || !model.animations.empty()) {
        return true;
    }
    for (const auto &mesh : model.meshes) {
        for (const auto &p : mesh.primitives) {
            if (!p.targets.empty()) {
                return true;
            }
        }
    }
    return false;
}

// Morph targets a node's mesh has (the most over its primitives; glTF requires them equal).
std::size_t target_count(const tinygltf::Model &model, int node) {
    const int mesh = model.nodes[std::size_t(node)].mesh;
    std::size_t n = 0;
    if (mesh >= 0 && std::size_t(mesh) < model.meshes.size()) {
        for (const auto &p : model.meshes[std::size_t(mesh)].primitives) {
            n = std::max(n, p.targets.size());
        }
    }
    return n;
}

// The nodes' names and local transforms (a matrix, or TRS), and each one's parent, validated: every
// child in range, no node with two parents, every parent chain ending (no cycles).
Status read_nodes(const tinygltf::Model &model, Rig &rig) {
    rig.nodes.resize(model.nodes.size());
    for (std::size_t i = 0; i < model.nodes.size(); ++i) {
        const auto &n = model.nodes[i];
        Node &out = rig.nodes[i];
        out.name = n.name;
        if (n.matrix.size() == 16) {
            Mat4d m;
            std::copy(n.matrix.begin(), n.matrix.end(), m.begin());
            out.matrix = m;
        }
        if (n.translation.size() == 3)
            std::copy(n.translation.begin(), n.translation.end(), out.translation.begin());
        if (n.rotation.size() == 4)
            std::copy(n.rotation.begin(), n.rotation.end(), out.rotation.begin());
        if (n.scale.size() == 3)
            std::copy(n.scale.begin(), n.scale.end(), out.scale.begin());
    }
    for (std::size_t i = 0; i < model.nodes.size(); ++i) {
        for (int c : model.nodes[i].children) {
            if (c < 0 || std::size_t(c) >= model.nodes.size()) {
                return Error{ErrorCode::unusable,
                             "nodes[" + std::to_string(i) +
                                 "].children names a node that does not exist"};
            }
            if (rig.nodes[std::size_t(c)].parent >= 0 || std::size_t(c) == i) {
                return Error{ErrorCode::unusable,
                             "nodes[" + std::to_string(c) + "] has two parents"};
            }
            rig.nodes[std::size_t(c)].parent = int(i);
        }
    }
    // Parent chains must end (no cycles): walk each with a step bound.
    for (std::size_t i = 0; i < rig.nodes.size(); ++i) {
        std::size_t steps = 0;
        for (int p = rig.nodes[i].parent; p >= 0; p = rig.nodes[std::size_t(p)].parent) {
            if (++steps > rig.nodes.size()) {
                return Error{ErrorCode::unusable,
                             "nodes[" + std::to_string(i) + "]: the node graph has a cycle"};
            }
        }
    }
    return Ok{};
}

// skins[si]: its joints (in range, at most 65536) and inverse bind matrices (identity where the
// skin gives none).
Result<Skin> read_skin(const tinygltf::Model &model, std::size_t si, const LoadLimits &limits) {
    const auto &sk = model.skins[si];
    const std::string where = "skins[" + std::to_string(si) + "]";
    Skin out;
    if (sk.joints.empty()) {
        return Error{ErrorCode::unusable, where + " has no joints"};
    }
    if (sk.joints.size() > 65536) {
        return Error{ErrorCode::too_large, where + " has more than 65536 joints"};
    }
    for (int j : sk.joints) {
        if (j < 0 || std::size_t(j) >= model.nodes.size()) {
            return Error{ErrorCode::unusable, where + ".joints names a node that does not exist"};
        }
        out.joints.push_back(j);
    }
    out.inverse_bind_matrices.assign(sk.joints.size(), identity());
    if (sk.inverseBindMatrices >= 0) {
        auto m = gltf::read_floats(model, sk.inverseBindMatrices, 16, limits,
                                   where + " inverseBindMatrices");
        if (!m) {
            return m.error();
        }
        if (m->size() < sk.joints.size() * 16) {
            return Error{ErrorCode::unusable, where + ": fewer inverseBindMatrices than joints"};
        }
        for (std::size_t j = 0; j < sk.joints.size(); ++j) {
            std::copy_n(m->begin() + std::ptrdiff_t(j * 16), 16,
                        out.inverse_bind_matrices[j].begin());
        }
    }
    return out;
}

// Per sampler of an animation, what its channels read: floats a value (0: no channel dot3 plays
// uses it) and components of its output accessor.
struct SamplerWidths {
    std::vector<int> value, element;
};

// An animation's channels that dot3 plays (a node's translation, rotation, scale or morph
// weights), each node and sampler in range and every sampler read at one width.
Status read_channels(const tinygltf::Model &model, const tinygltf::Animation &an,
                     const std::string &where, Animation &out, SamplerWidths &widths) {
    widths.value.assign(an.samplers.size(), 0);
    widths.element.assign(an.samplers.size(), 0);
    for (std::size_t ci = 0; ci < an.channels.size(); ++ci) {
        const auto &ch = an.channels[ci];
        const std::string cw = where + ".channels[" + std::to_string(ci) + "]";
        if (ch.target_node < 0) {
            continue; // glTF allows channels without a node (extensions may target others)
        }
        if (std::size_t(ch.target_node) >= model.nodes.size()) {
            return Error{ErrorCode::unusable, cw + ": target node does not exist"};
        }
        if (ch.sampler < 0 || std::size_t(ch.sampler) >= an.samplers.size()) {
            return Error{ErrorCode::unusable, cw + ": sampler does not exist"};
        }
        AnimationChannel c;
        c.sampler = ch.sampler;
        c.node = ch.target_node;
        int width = 0;
        if (ch.target_path == "translation") {
            c.path = AnimationChannel::Path::translation, width = 3;
        } else if (ch.target_path == "rotation") {
            c.path = AnimationChannel::Path::rotation, width = 4;
        } else if (ch.target_path == "scale") {
            c.path = AnimationChannel::Path::scale, width = 3;
        } else if (ch.target_path == "weights") {
            c.path = AnimationChannel::Path::weights,
            width = int(target_count(model, ch.target_node));
            if (width == 0) {
                return Error{ErrorCode::unusable,
                             cw + ": animates weights of a node without morph targets"};
            }
        } else {
            continue; // "pointer" and other extension paths: not animated here
        }
        int &sampler_width = widths.value[std::size_t(c.sampler)];
        if (sampler_width != 0 && sampler_width != width) {
            return Error{ErrorCode::unusable,
                         cw + ": its sampler is shared by channels of different widths"};
        }
        sampler_width = width;
        widths.element[std::size_t(c.sampler)] =
            c.path == AnimationChannel::Path::weights ? 1 : width;
        out.channels.push_back(c);
    }
    return Ok{};
}

// An animation's samplers: keyframe times finite and increasing, value counts matching the times;
// the animation's start and end from the samplers its channels use.
Status read_samplers(const tinygltf::Model &model, const tinygltf::Animation &an,
                     const std::string &where, const LoadLimits &limits,
                     const SamplerWidths &widths, Animation &out) {
    for (std::size_t si = 0; si < an.samplers.size(); ++si) {
        const auto &sm = an.samplers[si];
        const std::string sw = where + ".samplers[" + std::to_string(si) + "]";
        const int width = widths.value[si];
        AnimationSampler s;
        s.interpolation = sm.interpolation == "STEP" ? AnimationSampler::Interpolation::step
                          : sm.interpolation == "CUBICSPLINE"
                              ? AnimationSampler::Interpolation::cubic_spline
                              : AnimationSampler::Interpolation::linear;
        s.width = std::max(width, 1);
        if (width == 0) {
            out.samplers.push_back(std::move(s)); // used by no channel dot3 plays
            continue;
        }
        auto times = gltf::read_floats(model, sm.input, 1, limits, sw + " input");
        if (!times) {
            return times.error();
        }
        s.times = std::move(times.value());
        if (s.times.empty()) {
            return Error{ErrorCode::unusable, sw + ": no keyframes"};
        }
        for (std::size_t k = 1; k < s.times.size(); ++k) {
            if (!(s.times[k] > s.times[k - 1])) {
                return Error{ErrorCode::unusable, sw + ": keyframe times are not increasing"};
            }
        }
        const int accessor_width = widths.element[si] == 0 ? 1 : widths.element[si];
        auto values = gltf::read_floats(model, sm.output, accessor_width, limits, sw + " output");
        if (!values) {
            return values.error();
        }
        s.values = std::move(values.value());
        const std::size_t per_key =
            std::size_t(s.width) *
            (s.interpolation == AnimationSampler::Interpolation::cubic_spline ? 3 : 1);
        if (s.values.size() != s.times.size() * per_key) {
            return Error{ErrorCode::unusable,
                         sw + ": output has " + std::to_string(s.values.size()) + " values, " +
                             std::to_string(s.times.size() * per_key) + " expected"};
        }
        out.start = std::min(out.start, s.times.front());
        out.end = std::max(out.end, s.times.back());
        out.samplers.push_back(std::move(s));
    }
    return Ok{};
}

// animations[ai]: its channels, then its samplers.
Result<Animation> read_animation(const tinygltf::Model &model, std::size_t ai,
                                 const LoadLimits &limits) {
    const auto &an = model.animations[ai];
    const std::string where = "animations[" + std::to_string(ai) + "]";
    Animation out;
    out.name = an.name;
    out.start = std::numeric_limits<float>::max();
    out.end = -out.start;
    SamplerWidths widths;
    if (auto s = read_channels(model, an, where, out, widths); !s) {
        return s.error();
    }
    if (auto s = read_samplers(model, an, where, limits, widths, out); !s) {
        return s.error();
    }
    if (out.start > out.end) {
        out.start = out.end = 0;
    }
    return out;
}

// Nodes, skins and animations, validated: every index in range, keyframe times finite and
// increasing, value counts matching the times.
Status load_rig(const tinygltf::Model &model, const LoadLimits &limits, Rig &rig) {
    if (auto s = read_nodes(model, rig); !s) {
        return s;
    }
    for (std::size_t si = 0; si < model.skins.size(); ++si) {
        auto skin = read_skin(model, si, limits);
        if (!skin) {
            return skin.error();
        }
        rig.skins.push_back(std::move(skin.value()));
    }
    for (std::size_t ai = 0; ai < model.animations.size(); ++ai) {
        auto animation = read_animation(model, ai, limits);
        if (!animation) {
            return animation.error();
        }
        rig.animations.push_back(std::move(animation.value()));
    }
    return Ok{};
}

// Decodes each distinct image that a texture uses once, however many textures name it (the
// scene then holds one texture per image and the materials point at it), bounded from the
// headers first. A texture without image data keeps a reference to one empty texture, which
// renders untextured as before.
Status load_textures(const gltf::LoadedModel &loaded, const LoadLimits &limits, Scene &scene) {
    const tinygltf::Model &model = loaded.model;
    std::vector<int> slot(model.textures.size(), -1);
    std::vector<std::pair<const unsigned char *, int>> sources; // first byte, its scene texture
    int empty_slot = -1;
    std::size_t decoded_bytes = 0;
    for (std::size_t t = 0; t < model.textures.size(); ++t) {
        const int source = gltf::texture_image(model.textures[t]);
        if (source < 0 || std::size_t(source) >= model.images.size()) {
            if (empty_slot < 0) {
                empty_slot = int(scene.textures.size());
                scene.textures.emplace_back();
            }
            slot[t] = empty_slot;
            continue;
        }
        const auto bytes = loaded.image_data(source);
        if (bytes.empty()) {
            return Error{ErrorCode::missing_file,
                         "images[" + std::to_string(source) + "] has no data"};
        }
        auto same = std::find_if(sources.begin(), sources.end(),
                                 [&](const auto &s) { return s.first == bytes.data(); });
        if (same != sources.end()) {
            slot[t] = same->second;
            continue;
        }
        auto size = read_image_size(bytes, limits.image);
        if (!size) {
            return Error{size.error().code,
                         "images[" + std::to_string(source) + "]: " + size.error().message};
        }
        decoded_bytes = saturating_mul_add(std::size_t(size->width) * std::size_t(size->height), 4,
                                           decoded_bytes);
        if (decoded_bytes > limits.max_decoded_image_bytes) {
            return Error{ErrorCode::too_large, "the model's images decode to more than " +
                                                   std::to_string(limits.max_decoded_image_bytes) +
                                                   " bytes"};
        }
        slot[t] = int(scene.textures.size());
        sources.emplace_back(bytes.data(), slot[t]);
        Texture texture;
        texture.name = model.images[std::size_t(source)].name;
        scene.textures.push_back(std::move(texture));
    }
    // Decode only now that the sum of what they decode to is known to fit.
    for (const auto &[first, index] : sources) {
        if (auto s = limits.budget.check_deadline("decoding images"); !s) {
            return s;
        }
        int source = -1;
        for (std::size_t t = 0; t < slot.size() && source < 0; ++t) {
            if (slot[t] == index) {
                source = gltf::texture_image(model.textures[t]);
            }
        }
        ImageLimits image_limits = limits.image;
        image_limits.deadline = limits.budget.deadline;
        auto image = decode_image(loaded.image_data(source), image_limits);
        if (!image) {
            return Error{image.error().code,
                         "images[" + std::to_string(source) + "]: " + image.error().message};
        }
        scene.textures[std::size_t(index)].image = std::move(image.value());
    }
    const auto remap = [&](TextureRef &ref) {
        if (ref.texture >= 0 && std::size_t(ref.texture) < slot.size()) {
            ref.texture = slot[std::size_t(ref.texture)];
        } else {
            ref.texture = -1;
        }
    };
    for (Material &m : scene.materials) {
        remap(m.base_color_texture);
        remap(m.normal_texture);
        remap(m.gloss_texture);
        remap(m.occlusion_texture);
        remap(m.emissive_texture);
        remap(m.specular_texture);
        remap(m.specular_color_texture);
        remap(m.clearcoat_texture);
        remap(m.clearcoat_roughness_texture);
        remap(m.clearcoat_normal_texture);
        remap(m.transmission_texture);
    }
    return Ok{};
}

// A node's KHR_lights_punctual light, placed by its world matrix.
void add_node_light(const tinygltf::Model &model, const tinygltf::Node &node, int node_index,
                    const Mat4 &world, Scene &scene) {
    if (auto e = node.extensions.find("KHR_lights_punctual");
        e != node.extensions.end() && e->second.IsObject()) {
        const int li = int_or(e->second, "light", -1);
        if (li >= 0 && std::size_t(li) < model.lights.size()) {
            const auto &l = model.lights[std::size_t(li)];
            Light light;
            light.type = l.type == "directional" ? Light::Type::directional : Light::Type::point;
            if (l.type == "spot") {
                scene.notes.push_back("nodes[" + std::to_string(node_index) +
                                      "]: spot light rendered as a point light");
            }
            for (int i = 0; i < 3 && std::size_t(i) < l.color.size(); ++i) {
                light.color[std::size_t(i)] = float(l.color[std::size_t(i)]);
            }
            light.intensity = float(l.intensity);
            const double dx = -world[8], dy = -world[9], dz = -world[10];
            const double dl = std::sqrt(dx * dx + dy * dy + dz * dz);
            if (dl > 0) {
                light.direction = {float(dx / dl), float(dy / dl), float(dz / dl)};
            }
            light.position = {float(world[12]), float(world[13]), float(world[14])};
            light.attenuation = {0, 0, 1}; // glTF punctual lights fall off with the inverse square
            scene.lights.push_back(light);
        }
    }
}

// A camera node, placed by its world matrix, in the walk's order.
void add_node_camera(const tinygltf::Model &model, const tinygltf::Node &node, const Mat4 &world,
                     Scene &scene) {
    if (node.camera >= 0 && std::size_t(node.camera) < model.cameras.size()) {
        const auto &c = model.cameras[std::size_t(node.camera)];
        Camera cam;
        cam.orthographic = c.type == "orthographic";
        cam.yfov_degrees = float(c.perspective.yfov * 180.0 / M_PI);
        cam.xmag = float(c.orthographic.xmag);
        cam.ymag = float(c.orthographic.ymag);
        cam.position = Vec3f{float(world[12]), float(world[13]), float(world[14])};
        cam.target = Vec3f{float(world[12] - world[8]), float(world[13] - world[9]),
                           float(world[14] - world[10])};
        cam.up = {float(world[4]), float(world[5]), float(world[6])};
        scene.cameras.push_back(cam);
    }
}

// KHR_materials_variants: the variants' names from the file's extension.
void read_variants(const tinygltf::Model &model, Scene &scene) {
    auto e = model.extensions.find("KHR_materials_variants");
    if (e == model.extensions.end() || !e->second.Has("variants") ||
        !e->second.Get("variants").IsArray()) {
        return;
    }
    const auto &variants = e->second.Get("variants");
    for (std::size_t i = 0; i < variants.ArrayLen(); ++i) {
        const auto &v = variants.Get(int(i));
        scene.variants.push_back(v.Has("name") && v.Get("name").IsString()
                                     ? v.Get("name").Get<std::string>()
                                     : std::to_string(i));
    }
}

// A primitive's KHR_materials_variants mappings: a mapping naming a material or a variant that
// does not exist is dropped with a note.
void read_variant_mappings(const tinygltf::Primitive &p, const std::string &where, Scene &scene,
                           Primitive &out) {
    auto e = p.extensions.find("KHR_materials_variants");
    if (e == p.extensions.end() || !e->second.Has("mappings") ||
        !e->second.Get("mappings").IsArray()) {
        return;
    }
    const auto &mappings = e->second.Get("mappings");
    for (std::size_t i = 0; i < mappings.ArrayLen(); ++i) {
        const auto &m = mappings.Get(int(i));
        const int material = m.Has("material") && m.Get("material").IsInt()
                                 ? m.Get("material").GetNumberAsInt()
                                 : -1;
        if (material < 0 || std::size_t(material) >= scene.materials.size() || !m.Has("variants") ||
            !m.Get("variants").IsArray()) {
            scene.notes.push_back(where + ": KHR_materials_variants mappings[" + std::to_string(i) +
                                  "] names no material, dropped");
            continue;
        }
        const auto &variants = m.Get("variants");
        for (std::size_t k = 0; k < variants.ArrayLen(); ++k) {
            const int v = variants.Get(int(k)).IsInt() ? variants.Get(int(k)).GetNumberAsInt() : -1;
            if (v < 0 || std::size_t(v) >= scene.variants.size()) {
                scene.notes.push_back(where + ": KHR_materials_variants mappings[" +
                                      std::to_string(i) + "] names variant " + std::to_string(v) +
                                      ", which does not exist; dropped");
                continue;
            }
            out.variant_materials.emplace_back(v, material);
        }
    }
}

// One triangle primitive's attributes, indices and deformation, in its mesh's own space.
Status read_primitive(const tinygltf::Model &model, const tinygltf::Node &node, int node_index,
                      const tinygltf::Primitive &p, std::size_t pi, const std::string &where,
                      const LoadLimits &limits, std::size_t &total_vertices, Scene &scene,
                      Primitive &out) {
    const auto &mesh = model.meshes[std::size_t(node.mesh)];
    auto pos_it = p.attributes.find("POSITION");
    out.mesh = node.mesh;
    out.primitive = int(pi);
    out.name = mesh.name;
    out.material =
        p.material >= 0 && std::size_t(p.material) < scene.materials.size() ? p.material : -1;
    read_variant_mappings(p, where, scene, out);
    auto positions = gltf::read_floats(model, pos_it->second, 3, limits, where + " POSITION");
    if (!positions) {
        return positions.error();
    }
    out.positions = std::move(positions.value());
    const std::size_t n = out.vertex_count();
    total_vertices += n;
    if (total_vertices > limits.max_total_vertices) {
        return Error{ErrorCode::too_large, "the model has more than " +
                                               std::to_string(limits.max_total_vertices) +
                                               " vertices"};
    }
    const auto read_attribute = [&](const char *name, int components, std::vector<float> &dst,
                                    gltf::Nonfinite nonfinite = gltf::Nonfinite::error) -> Status {
        auto it = p.attributes.find(name);
        if (it == p.attributes.end()) {
            return Ok{};
        }
        auto r =
            gltf::read_floats(model, it->second, components, limits, where + " " + name, nonfinite);
        if (!r) {
            return r.error();
        }
        if (r->size() != n * std::size_t(components)) {
            return Error{ErrorCode::unusable,
                         where + ": " + name + " has a different count from POSITION"};
        }
        dst = std::move(r.value());
        return Ok{};
    };
    // A NaN or infinite NORMAL is replaced below, as a zero-length one is.
    if (auto s = read_attribute("NORMAL", 3, out.normals, gltf::Nonfinite::keep); !s) {
        return s.error();
    }
    if (!out.normals.empty()) {
        if (auto s = read_attribute("TANGENT", 4, out.tangents); !s) {
            return s.error();
        }
    } // glTF: without NORMAL, TANGENT is ignored (flat normals are made)
    for (int set = 0; set < 4; ++set) {
        std::vector<float> uv;
        const std::string name = "TEXCOORD_" + std::to_string(set);
        if (p.attributes.find(name) == p.attributes.end()) {
            break;
        }
        if (auto s = read_attribute(name.c_str(), 2, uv); !s) {
            return s.error();
        }
        out.uvs.push_back(std::move(uv));
    }
    if (auto it = p.attributes.find("COLOR_0"); it != p.attributes.end()) {
        const bool rgb = it->second >= 0 && std::size_t(it->second) < model.accessors.size() &&
                         model.accessors[std::size_t(it->second)].type == TINYGLTF_TYPE_VEC3;
        std::vector<float> colors;
        if (auto s = read_attribute("COLOR_0", rgb ? 3 : 4, colors); !s) {
            return s.error();
        }
        out.colors.assign(n * 4, 1.0f);
        for (std::size_t v = 0; v < n; ++v) {
            std::copy_n(&colors[v * (rgb ? 3 : 4)], rgb ? 3 : 4, &out.colors[v * 4]);
        }
    }
    auto indices = gltf::read_triangles(model, p, n, limits);
    if (!indices) {
        return indices.error();
    }
    out.indices = std::move(indices.value());
    out.invalid_normals = replace_invalid_normals(out.positions, out.indices, out.normals);
    if (!out.invalid_normals.empty()) {
        scene.notes.push_back(invalid_normals_note(where, out.invalid_normals.size()));
    }
    if (scene.rig) {
        if (auto st =
                read_deformation(model, node, node_index, p, where, limits, scene.rig->skins, out);
            !st) {
            return st.error();
        }
    }
    return Ok{};
}

// Into world space with the node's matrix (`bake`; identity for a skinned mesh): positions by it,
// normals by its cofactor, tangents by its linear part; a mirroring matrix reverses the winding.
Status bake_to_world(const Mat4 &bake, const std::string &where, int node_index, Primitive &out) {
    const std::size_t n = out.vertex_count();
    const bool mirror = det3(bake) < 0;
    for (std::size_t v = 0; v < n; ++v) {
        float *q = &out.positions[v * 3];
        const auto r = detail::transform_point(bake, q[0], q[1], q[2]);
        for (std::size_t k = 0; k < 3; ++k) {
            q[k] = float(r[k]);
        }
        if (!std::isfinite(q[0]) || !std::isfinite(q[1]) || !std::isfinite(q[2])) {
            return Error{ErrorCode::unusable, "nonfinite: " + where + " POSITION element " +
                                                  std::to_string(v) + " is not finite once nodes[" +
                                                  std::to_string(node_index) +
                                                  "]'s transform places it"};
        }
    }
    transform_directions(bake, Direction::normal, out.normals, 3, true);
    transform_directions(bake, Direction::vector, out.tangents, 4, true);
    if (mirror) {
        // A mirroring transform flips the bitangent's side: B' = cross(N', T') * w' must stay the
        // transformed B.
        for (std::size_t v = 0; v < out.tangents.size() / 4; ++v) {
            out.tangents[v * 4 + 3] = -out.tangents[v * 4 + 3];
        }
        for (std::size_t t = 0; t + 2 < out.indices.size(); t += 3) {
            std::swap(out.indices[t + 1], out.indices[t + 2]);
        }
    }
    return Ok{};
}

// A node's mesh: each triangle primitive read, then baked into world space by the node's world
// matrix (or, skinned, left for its joints to place).
Status add_node_mesh(const tinygltf::Model &model, const tinygltf::Node &node, int node_index,
                     const Mat4 &world, const LoadLimits &limits, std::size_t &total_vertices,
                     Scene &scene) {
    if (std::size_t(node.mesh) >= model.meshes.size()) {
        return Error{ErrorCode::unusable,
                     "nodes[" + std::to_string(node_index) + "].mesh does not exist"};
    }
    const auto &mesh = model.meshes[std::size_t(node.mesh)];
    // A skinned mesh ignores its node's transform: its joints place it (glTF 2.0, 3.7.3).
    const bool skinned = scene.rig && node.skin >= 0;
    if (skinned && std::size_t(node.skin) >= scene.rig->skins.size()) {
        return Error{ErrorCode::unusable,
                     "nodes[" + std::to_string(node_index) + "].skin does not exist"};
    }
    const Mat4d bake = skinned ? identity() : world;
    for (std::size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
        const auto &p = mesh.primitives[pi];
        const std::string where =
            "meshes[" + std::to_string(node.mesh) + "].primitives[" + std::to_string(pi) + "]";
        if (p.mode != -1 && p.mode != TINYGLTF_MODE_TRIANGLES &&
            p.mode != TINYGLTF_MODE_TRIANGLE_STRIP && p.mode != TINYGLTF_MODE_TRIANGLE_FAN) {
            scene.notes.push_back(where + ": points and lines are skipped");
            continue;
        }
        if (auto s = limits.budget.check_deadline("reading " + where); !s) {
            return s;
        }
        if (p.attributes.find("POSITION") == p.attributes.end()) {
            scene.notes.push_back(where + ": no POSITION, skipped");
            continue;
        }
        Primitive out;
        if (auto s = read_primitive(model, node, node_index, p, pi, where, limits, total_vertices,
                                    scene, out);
            !s) {
            return s;
        }
        if (scene.rig) {
            // Morph deltas into the same space as the attributes.
            for (auto &target : out.targets) {
                transform_directions(bake, Direction::vector, target.positions, 3, false);
                transform_directions(bake, Direction::normal, target.normals, 3, false);
                transform_directions(bake, Direction::vector, target.tangents, 3, false);
            }
        }
        if (auto s = bake_to_world(bake, where, node_index, out); !s) {
            return s;
        }
        scene.primitives.push_back(std::move(out));
    }
    return Ok{};
}

// EXT_mesh_gpu_instancing: each instance's matrix (TRANSLATION, ROTATION, SCALE, each optional,
// all of one count), or nullopt for a node without the extension.
Result<std::optional<std::vector<Mat4>>> read_instances(const tinygltf::Model &model,
                                                        const tinygltf::Node &node, int node_index,
                                                        const LoadLimits &limits) {
    std::vector<Mat4> out;
    auto e = node.extensions.find("EXT_mesh_gpu_instancing");
    if (e == node.extensions.end() || !e->second.Has("attributes") ||
        !e->second.Get("attributes").IsObject()) {
        return std::optional<std::vector<Mat4>>();
    }
    const std::string where = "nodes[" + std::to_string(node_index) + "] EXT_mesh_gpu_instancing";
    const auto &attributes = e->second.Get("attributes");
    std::vector<float> trs[3];
    const char *names[3] = {"TRANSLATION", "ROTATION", "SCALE"};
    const int widths[3] = {3, 4, 3};
    std::size_t count = 0;
    bool any = false;
    for (int k = 0; k < 3; ++k) {
        if (!attributes.Has(names[k])) {
            continue;
        }
        const auto &a = attributes.Get(names[k]);
        auto r = gltf::read_floats(model, a.IsInt() ? a.GetNumberAsInt() : -1, widths[k], limits,
                                   where + " " + names[k]);
        if (!r) {
            return r.error();
        }
        const std::size_t n = r->size() / std::size_t(widths[k]);
        if (any && n != count) {
            return Error{ErrorCode::unusable,
                         where + ": TRANSLATION, ROTATION and SCALE have different counts"};
        }
        count = n;
        any = true;
        trs[k] = std::move(r.value());
    }
    out.reserve(count);
    for (std::size_t i = 0; i < count; ++i) {
        std::array<double, 3> t{0, 0, 0}, sc{1, 1, 1};
        std::array<double, 4> q{0, 0, 0, 1};
        for (std::size_t c = 0; c < 3; ++c) {
            if (!trs[0].empty())
                t[c] = trs[0][i * 3 + c];
            if (!trs[2].empty())
                sc[c] = trs[2][i * 3 + c];
        }
        for (std::size_t c = 0; c < 4 && !trs[1].empty(); ++c) {
            q[c] = trs[1][i * 4 + c];
        }
        out.push_back(detail::trs(t, q, sc));
    }
    if (!any) {
        out.push_back(identity()); // an extension with no attributes: one instance, unmoved
    }
    return std::optional(std::move(out));
}

// Render is lenient where glTF viewers are: what the validator finds in a file that still loads
// (a bad optional field, a broken reference in an unused part) was dropped or read as viewers
// read it. The answer says so in its notes, the first few findings by pointer, and `dot3 lint`
// reports each as an error so CI catches it.
void add_validation_notes(const std::vector<LintIssue> &findings, Scene &scene) {
    constexpr std::size_t kShown = 8;
    std::size_t errors = 0, warnings = 0;
    for (const auto &f : findings) {
        errors += f.severity == Severity::error ? 1 : 0;
        warnings += f.severity == Severity::warning ? 1 : 0;
    }
    if (errors + warnings == 0) {
        return;
    }
    const auto counted = [](std::size_t n, const char *what) {
        return std::to_string(n) + " " + what + (n == 1 ? "" : "s");
    };
    scene.notes.push_back("the file is not valid glTF 2.0 (" + counted(errors, "error") + ", " +
                          counted(warnings, "warning") +
                          "): rendered leniently, as viewers do, ignoring what the findings "
                          "below name; dot3 lint reports them");
    std::size_t shown = 0;
    for (const auto &f : findings) {
        if (f.severity == Severity::info) {
            continue;
        }
        if (shown++ == kShown) {
            scene.notes.push_back("... and " + std::to_string(errors + warnings - kShown) +
                                  " more findings");
            break;
        }
        scene.notes.push_back(std::string(f.severity == Severity::error ? "error " : "warning ") +
                              (f.pointer.empty() ? "/" : f.pointer) + ": " + f.message);
    }
}

// Every extension the file uses that dot3 does not honour is said to be ignored, once, in the
// answer's notes.
void note_unread_extensions(const tinygltf::Model &model, std::vector<std::string> &notes) {
    for (const std::string &name : model.extensionsUsed) {
        if (!gltf::supported_extension(name)) {
            notes.push_back(name + " is not supported: rendered without it" +
                            (name == "KHR_materials_volume" ? " (surfaces are drawn opaque)" : ""));
        } else if (name == "KHR_materials_transmission") {
            // docs/shading.md: the approximation, said in every answer that uses it.
            notes.push_back("KHR_materials_transmission approximated: environment only (seen "
                            "straight through, no refraction, no other objects; drawn opaque)");
        }
    }
}

} // namespace

Result<Scene> load_gltf(std::span<const std::uint8_t> bytes, const FileMap &files,
                        const LoadLimits &limits) {
    gltf::LoadedModel loaded;
    if (auto s = gltf::load_model(bytes, files, limits, loaded); !s) {
        return s.error();
    }
    const tinygltf::Model &model = loaded.model;
    // Everything this model will expand to, from its declared counts and image headers, before
    // any accessor is read or image decoded.
    if (auto s = gltf::check_model_budget(loaded, limits); !s) {
        return s.error();
    }
    Scene scene;
    for (const auto &m : model.materials) {
        scene.materials.push_back(convert_material(model, m));
        read_material_extensions(model, m, scene.materials.back());
    }
    note_unread_extensions(model, scene.notes);
    read_variants(model, scene);
    if (auto s = load_textures(loaded, limits, scene); !s) {
        return s.error();
    }

    if (has_rig(model)) {
        scene.rig.emplace();
        if (auto s = load_rig(model, limits, *scene.rig); !s) {
            return s.error();
        }
    }

    // Walk the scene's node forest without recursion; a node reached twice is a cycle or a node
    // with two parents, both invalid glTF.
    const int scene_index = model.defaultScene >= 0 ? model.defaultScene : 0;
    std::vector<int> roots;
    if (std::size_t(scene_index) < model.scenes.size()) {
        roots = model.scenes[std::size_t(scene_index)].nodes;
    } else {
        for (std::size_t i = 0; i < model.nodes.size(); ++i) {
            roots.push_back(int(i)); // no scene: every node as a root (only meshes matter)
        }
    }
    std::vector<std::uint8_t> seen(model.nodes.size(), 0);
    std::vector<std::pair<int, Mat4>> stack;
    for (auto it = roots.rbegin(); it != roots.rend(); ++it) {
        stack.emplace_back(*it, identity());
    }
    std::size_t total_vertices = 0;
    while (!stack.empty()) {
        auto [node_index, parent] = stack.back();
        stack.pop_back();
        if (node_index < 0 || std::size_t(node_index) >= model.nodes.size()) {
            return Error{ErrorCode::unusable,
                         "nodes[" + std::to_string(node_index) + "] does not exist"};
        }
        if (seen[std::size_t(node_index)]) {
            if (!model.scenes.empty()) {
                return Error{ErrorCode::unusable, "nodes[" + std::to_string(node_index) +
                                                      "] is reached twice: the node graph has a "
                                                      "cycle or a node with two parents"};
            }
            continue;
        }
        seen[std::size_t(node_index)] = 1;
        const tinygltf::Node &node = model.nodes[std::size_t(node_index)];
        const Mat4 world = multiply(parent, local_matrix(node));
        for (auto c = node.children.rbegin(); c != node.children.rend(); ++c) {
            stack.emplace_back(*c, world);
        }
        add_node_light(model, node, node_index, world, scene);
        add_node_camera(model, node, world, scene);
        if (node.mesh < 0) {
            continue;
        }
        // EXT_mesh_gpu_instancing: drawn expanded, one baked copy of the mesh an instance (the
        // scene is baked to world space throughout; a skinned mesh ignores it, as glTF says).
        auto instances = read_instances(model, node, node_index, limits);
        if (!instances) {
            return instances.error();
        }
        if (!instances->has_value() || (scene.rig && node.skin >= 0)) {
            if (auto s =
                    add_node_mesh(model, node, node_index, world, limits, total_vertices, scene);
                !s) {
                return s.error();
            }
            continue;
        }
        for (const Mat4 &instance : **instances) {
            if (auto s = add_node_mesh(model, node, node_index, multiply(world, instance), limits,
                                       total_vertices, scene);
                !s) {
                return s.error();
            }
        }
    }
    add_validation_notes(validate_gltf(bytes, files, limits), scene);
    return scene;
}

Status select_variant(Scene &scene, std::string_view name) {
    int chosen = -1;
    for (std::size_t i = 0; i < scene.variants.size() && chosen < 0; ++i) {
        if (scene.variants[i] == name) {
            chosen = int(i);
        }
    }
    if (chosen < 0 && !name.empty() &&
        std::all_of(name.begin(), name.end(), [](char c) { return c >= '0' && c <= '9'; }) &&
        name.size() < 10 && std::size_t(std::stoi(std::string(name))) < scene.variants.size()) {
        chosen = std::stoi(std::string(name));
    }
    if (chosen < 0) {
        std::string available;
        for (const auto &v : scene.variants) {
            available += (available.empty() ? "'" : ", '") + v + "'";
        }
        return Error{ErrorCode::unusable,
                     "variant: '" + std::string(name) + "' is not one of the asset's " +
                         (scene.variants.empty()
                              ? std::string("KHR_materials_variants (it has none)")
                              : "variants: " + available)};
    }
    for (auto &p : scene.primitives) {
        for (const auto &[variant, material] : p.variant_materials) {
            if (variant == chosen) {
                p.material = material;
            }
        }
    }
    scene.notes.push_back("variant '" + scene.variants[std::size_t(chosen)] + "'");
    return Ok{};
}

} // namespace dot3
