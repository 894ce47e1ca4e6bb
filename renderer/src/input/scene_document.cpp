// dot3's JSON scene document (docs/scene-document.md), parsed strictly: the model (`mesh` or
// `gltf`), the `textures` and `material` applied to every material of it, the `lights`, and the
// option keys (camera, basis, output, ...) that the request vocabulary reads
// (input/parameters.cpp).

#include "dot3/render.hpp"

#include "input/json_values.hpp"
#include "input/normal_fallback.hpp"
#include "input/parameters_internal.hpp"

#include <nlohmann/json.hpp>

#include <string_view>
#include <vector>

namespace dot3 {

namespace {

using nlohmann::json;

Result<json> parse_json(std::string_view text, const LoadLimits &limits) {
    if (auto s = check_json_shape(text, limits); !s) {
        return s.error();
    }
    json j = json::parse(text, nullptr, false);
    if (j.is_discarded()) {
        return Error{ErrorCode::malformed, "the scene document is not valid JSON"};
    }
    return j;
}

/// Known top-level keys, and the model given once: in the document (`mesh` or `gltf`), or apart.
Status check_top_level(const json &j, bool model_apart) {
    std::vector<std::string_view> keys = {"mesh", "gltf", "textures", "material", "lights"};
    for (std::string_view key : document_keys("")) {
        keys.push_back(key);
    }
    if (auto s = only_keys(j, "$", keys); !s) {
        return s;
    }
    if (model_apart) {
        if (j.contains("mesh") || j.contains("gltf")) {
            return bad(j.contains("mesh") ? "$.mesh" : "$.gltf",
                       "the model came separately: leave it out of the document");
        }
    } else if (j.contains("mesh") == j.contains("gltf")) {
        return bad("$",
                   j.contains("mesh") ? "give mesh or gltf, not both" : "needs a mesh or a gltf");
    }
    return Ok{};
}

/// $.mesh.indices: whole triangles of vertices below n.
Result<std::vector<std::uint32_t>> read_indices(const json &ij, std::size_t n,
                                                const LoadLimits &limits) {
    if (!ij.is_array() || ij.size() % 3 != 0) {
        return bad("$.mesh.indices", "must be an array of 3 integers a triangle");
    }
    if (ij.size() > limits.max_indices) {
        return Error{ErrorCode::too_large,
                     "$.mesh.indices: more than " + std::to_string(limits.max_indices)};
    }
    std::vector<std::uint32_t> indices(ij.size());
    for (std::size_t i = 0; i < ij.size(); ++i) {
        if (!ij[i].is_number_unsigned() &&
            !(ij[i].is_number_integer() && ij[i].get<long long>() >= 0)) {
            return bad("$.mesh.indices[" + std::to_string(i) + "]",
                       "must be a non-negative integer");
        }
        const auto v = ij[i].get<unsigned long long>();
        if (v >= n) {
            return Error{ErrorCode::unusable, "index_out_of_range: $.mesh.indices[" +
                                                  std::to_string(i) + "] = " + std::to_string(v) +
                                                  " but there are " + std::to_string(n) +
                                                  " vertices"};
        }
        indices[i] = std::uint32_t(v);
    }
    return indices;
}

/// $.mesh.normals, uvs or tangents: `width` numbers for each of the n vertices.
Result<std::vector<float>> read_attribute(const json &m, const char *name, std::size_t width,
                                          std::size_t n) {
    const std::string path = std::string("$.mesh.") + name;
    DOT3_TRY(v, floats(m[name], path, width));
    if (v->size() != n * width) {
        return bad(path, "must hold " + std::to_string(width) + " numbers for each of the " +
                             std::to_string(n) + " vertices");
    }
    return v;
}

/// $.mesh: one primitive with the default material.
Result<Scene> read_mesh(const json &m, const LoadLimits &limits) {
    if (auto s = only_keys(m, "$.mesh", {"positions", "normals", "uvs", "tangents", "indices"});
        !s) {
        return s.error();
    }
    if (!m.contains("positions")) {
        return bad("$.mesh.positions", "is required");
    }
    Primitive p;
    DOT3_TRY(pos, floats(m["positions"], "$.mesh.positions", 3));
    p.positions = std::move(pos.value());
    const std::size_t n = p.vertex_count();
    if (n > limits.max_vertices) {
        return Error{ErrorCode::too_large, "$.mesh.positions: more than " +
                                               std::to_string(limits.max_vertices) + " vertices"};
    }
    if (m.contains("normals")) {
        DOT3_TRY(v, read_attribute(m, "normals", 3, n));
        p.normals = std::move(v.value());
    }
    if (m.contains("uvs")) {
        DOT3_TRY(v, read_attribute(m, "uvs", 2, n));
        p.uvs.push_back(std::move(v.value()));
    }
    if (m.contains("tangents") && !p.normals.empty()) {
        DOT3_TRY(v, read_attribute(m, "tangents", 4, n));
        p.tangents = std::move(v.value());
    }
    if (m.contains("indices")) {
        DOT3_TRY(v, read_indices(m["indices"], n, limits));
        p.indices = std::move(v.value());
    } else {
        if (n % 3 != 0) {
            return bad("$.mesh.positions", "without indices, must hold whole triangles");
        }
        for (std::size_t i = 0; i < n; ++i) {
            p.indices.push_back(std::uint32_t(i));
        }
    }
    p.material = 0;
    Scene scene;
    p.invalid_normals = replace_invalid_normals(p.positions, p.indices, p.normals);
    if (!p.invalid_normals.empty()) {
        scene.notes.push_back(invalid_normals_note("$.mesh.normals", p.invalid_normals.size()));
    }
    scene.primitives.push_back(std::move(p));
    scene.materials.push_back(Material{});
    return scene;
}

/// The glTF: the one that came apart (`model`), or $.gltf as a data: URI or an inline object.
/// Every primitive gets a material (the default one where the asset has none).
Result<Scene> read_gltf(const json &j, const std::span<const std::uint8_t> *model,
                        const FileMap &files, const LoadLimits &limits) {
    std::vector<std::uint8_t> bytes;
    if (model != nullptr) {
        bytes.assign(model->begin(), model->end());
    } else if (const json &g = j["gltf"]; g.is_string()) {
        DOT3_TRY(b, decode_data_uri(g.get<std::string>()));
        bytes = std::move(b.value());
    } else if (g.is_object()) {
        const std::string dumped = g.dump();
        bytes.assign(dumped.begin(), dumped.end());
    } else {
        return bad("$.gltf", "must be a data: URI or an inline glTF object");
    }
    DOT3_TRY(loaded, load_gltf(bytes, files, limits));
    Scene scene = std::move(loaded.value());
    if (scene.materials.empty()) {
        scene.materials.push_back(gltf_default_material());
        for (auto &p : scene.primitives) {
            p.material = 0;
        }
    }
    for (auto &p : scene.primitives) {
        if (p.material < 0) {
            p.material = 0;
        }
    }
    return scene;
}

Result<Texture> texture(const json &j, const std::string &path, const LoadLimits &limits) {
    auto uri = string(j, path);
    if (!uri) {
        return uri.error();
    }
    auto bytes = decode_data_uri(*uri);
    if (!bytes) {
        return Error{bytes.error().code, path + ": " + bytes.error().message};
    }
    ImageLimits image_limits = limits.image;
    image_limits.deadline = limits.budget.deadline;
    auto image = decode_image(*bytes, image_limits);
    if (!image) {
        return Error{image.error().code, path + ": " + image.error().message};
    }
    return Texture{std::move(image.value()), path};
}

constexpr const char *kTextureNames[] = {"normal", "base_color", "gloss"};

/// What the images decode to (pixels, mips, the GPU's copies), from their headers, before any
/// is decoded.
Status check_texture_budget(const json &t, const LoadLimits &limits) {
    std::size_t image_bytes = 0;
    for (const char *name : kTextureNames) {
        if (t.contains(name) && t[name].is_string()) {
            auto bytes = decode_data_uri(t[name].get<std::string>());
            auto size =
                bytes ? read_image_size(*bytes, limits.image) : Result<ImageSize>(bytes.error());
            if (!size) {
                return Error{size.error().code,
                             std::string("$.textures.") + name + ": " + size.error().message};
            }
            image_bytes = saturating_mul_add(std::size_t(size->width) * std::size_t(size->height),
                                             4 * 10 / 3, image_bytes);
        }
    }
    return limits.budget.check_bytes(image_bytes, "$.textures");
}

/// $.textures: each image given replaces that map on every material.
Status read_textures(const json &t, const LoadLimits &limits, Scene &scene) {
    if (auto s = only_keys(t, "$.textures", {"normal", "base_color", "gloss"}); !s) {
        return s;
    }
    if (auto s = check_texture_budget(t, limits); !s) {
        return s;
    }
    for (const char *name : kTextureNames) {
        if (!t.contains(name)) {
            continue;
        }
        DOT3_TRY(tex, texture(t[name], std::string("$.textures.") + name, limits));
        const int index = int(scene.textures.size());
        scene.textures.push_back(std::move(tex.value()));
        for (auto &m : scene.materials) {
            TextureRef &ref = std::string(name) == "normal"       ? m.normal_texture
                              : std::string(name) == "base_color" ? m.base_color_texture
                                                                  : m.gloss_texture;
            ref = TextureRef{};
            ref.texture = index;
            if (std::string(name) == "gloss") {
                m.gloss_from_roughness = false;
            }
        }
    }
    return Ok{};
}

/// $.material: each key given replaces that property on every material.
Status read_material(const json &mj, Scene &scene) {
    if (auto s = only_keys(mj, "$.material",
                           {"base_color", "specular", "shininess", "normal_scale", "normal_y",
                            "metallic", "roughness", "emissive"});
        !s) {
        return s;
    }
    Material given;
    if (mj.contains("base_color")) {
        DOT3_TRY(v, vec<3>(mj["base_color"], "$.material.base_color", 0, 1));
        given.base_color = {(*v)[0], (*v)[1], (*v)[2], 1};
    }
    if (mj.contains("specular")) {
        DOT3_TRY(v, vec<3>(mj["specular"], "$.material.specular", 0, 100));
        given.specular = *v;
    }
    if (mj.contains("shininess")) {
        DOT3_TRY(v, number(mj["shininess"], "$.material.shininess", 0, 10000));
        given.shininess = *v;
    }
    if (mj.contains("normal_scale")) {
        DOT3_TRY(v, number(mj["normal_scale"], "$.material.normal_scale", -100, 100));
        given.normal_scale = *v;
    }
    if (mj.contains("normal_y")) {
        DOT3_TRY(v, read_normal_y_down(mj["normal_y"], "$.material.normal_y"));
        given.normal_y_down = *v;
    }
    // Shading pbr's metallic-roughness fields.
    if (mj.contains("metallic")) {
        DOT3_TRY(v, number(mj["metallic"], "$.material.metallic", 0, 1));
        given.metallic = *v;
    }
    if (mj.contains("roughness")) {
        DOT3_TRY(v, number(mj["roughness"], "$.material.roughness", 0, 1));
        given.roughness = *v;
    }
    if (mj.contains("emissive")) {
        DOT3_TRY(v, vec<3>(mj["emissive"], "$.material.emissive", 0, 1e4));
        given.emissive = *v;
    }
    for (auto &m : scene.materials) {
        if (mj.contains("base_color"))
            m.base_color = given.base_color;
        if (mj.contains("specular"))
            m.specular = given.specular;
        if (mj.contains("shininess"))
            m.shininess = given.shininess;
        if (mj.contains("normal_scale"))
            m.normal_scale = given.normal_scale;
        if (mj.contains("normal_y"))
            m.normal_y_down = given.normal_y_down;
        if (mj.contains("metallic"))
            m.metallic = given.metallic;
        if (mj.contains("roughness"))
            m.roughness = given.roughness;
        if (mj.contains("emissive"))
            m.emissive = given.emissive;
    }
    return Ok{};
}

constexpr std::string_view kLightTypes[] = {"directional", "point"};

Result<Light> read_light(const json &lj, const std::string &p) {
    if (auto s = only_keys(lj, p,
                           {"type", "direction", "position", "color", "intensity", "attenuation"});
        !s) {
        return s.error();
    }
    Light l;
    if (lj.contains("type")) {
        DOT3_TRY(t, string(lj["type"], p + ".type", kLightTypes));
        l.type = *t == "point" ? Light::Type::point : Light::Type::directional;
    }
    if (lj.contains("direction")) {
        DOT3_TRY(d, read_direction(lj["direction"], p + ".direction", -1e6, 1e6));
        l.direction = *d;
    }
    if (lj.contains("position")) {
        DOT3_TRY(v, vec<3>(lj["position"], p + ".position", -1e9, 1e9));
        l.position = *v;
    } else if (l.type == Light::Type::point) {
        return bad(p + ".position", "a point light needs a position");
    }
    if (lj.contains("color")) {
        DOT3_TRY(v, vec<3>(lj["color"], p + ".color", 0, 1e6));
        l.color = *v;
    }
    if (lj.contains("intensity")) {
        DOT3_TRY(v, number(lj["intensity"], p + ".intensity", 0, 1e9));
        l.intensity = *v;
    }
    if (lj.contains("attenuation")) {
        DOT3_TRY(v, vec<3>(lj["attenuation"], p + ".attenuation", 0, 1e9));
        if ((*v)[0] + (*v)[1] + (*v)[2] <= 0) {
            return bad(p + ".attenuation", "must not be all zero");
        }
        l.attenuation = *v;
    }
    return l;
}

/// $.lights: they replace the asset's.
Status read_lights(const json &j, RenderOptions &o) {
    if (!j.is_array() || j.size() > 8) {
        return bad("$.lights", "must be an array of at most 8 lights");
    }
    o.lights.clear();
    o.lights_given = true;
    for (std::size_t i = 0; i < j.size(); ++i) {
        DOT3_TRY(l, read_light(j[i], "$.lights[" + std::to_string(i) + "]"));
        o.lights.push_back(*l);
    }
    return Ok{};
}

/// The document, step by step, in the order its errors are reported.
Result<SceneDocument> parse_document(std::string_view text, const FileMap &files,
                                     const LoadLimits &limits,
                                     const std::span<const std::uint8_t> *model) {
    DOT3_TRY(parsed, parse_json(text, limits));
    json &j = *parsed;
    if (auto s = check_top_level(j, model != nullptr); !s) {
        return s.error();
    }
    SceneDocument doc;
    DOT3_TRY(scene, model == nullptr && j.contains("mesh") ? read_mesh(j["mesh"], limits)
                                                           : read_gltf(j, model, files, limits));
    doc.scene = std::move(scene.value());
    if (j.contains("textures")) {
        if (auto s = read_textures(j["textures"], limits, doc.scene); !s) {
            return s.error();
        }
    }
    if (j.contains("material")) {
        if (auto s = read_material(j["material"], doc.scene); !s) {
            return s.error();
        }
    }
    if (j.contains("lights")) {
        if (auto s = read_lights(j["lights"], doc.options); !s) {
            return s.error();
        }
    }
    if (const auto camera = j.find("camera"); camera != j.end() && camera->is_string()) {
        // "camera": "asset" or "asset:N", as the query's camera=asset: the asset's own camera.
        const auto index = read_word_index("asset", camera->get<std::string>());
        if (!index) {
            return bad("$.camera", "must be an object, \"asset\" or \"asset:N\" (N from 0)");
        }
        doc.options.asset_camera = *index;
        j.erase(camera);
    }
    if (const auto environment = j.find("environment");
        environment != j.end() && environment->is_string() &&
        environment->get_ref<const std::string &>().starts_with("data:")) {
        // "environment": "data:...": a user environment (an .hdr), decoded with the request's
        // limits; the names (neutral, none) are the parameter table's.
        DOT3_TRY(bytes, decode_data_uri(environment->get_ref<const std::string &>()));
        auto image = decode_environment(*bytes, limits);
        if (!image) {
            return Error{image.error().code, "$.environment: " + image.error().message};
        }
        doc.options.environment_image = std::make_shared<const EnvironmentImage>(std::move(*image));
        j.erase(environment);
    }
    if (auto s = read_document_options(j, doc.options); !s) {
        return s.error();
    }
    return doc;
}

} // namespace

std::string_view to_string(View view) {
    const auto i = std::size_t(view);
    return i < std::size(kViewNames) ? kViewNames[i] : kViewNames[0];
}

RenderOptions default_options() {
    RenderOptions options;
    options.shading = Shading::pbr; // glTF input looks as glTF viewers show it (docs/shading.md)
    return options;
}

Result<std::vector<std::uint8_t>> decode_data_uri(std::string_view uri) {
    if (uri.substr(0, 5) != "data:") {
        return Error{ErrorCode::malformed, "expected a data: URI"};
    }
    const auto comma = uri.find(',');
    if (comma == std::string_view::npos) {
        return Error{ErrorCode::malformed, "the data: URI has no comma"};
    }
    const std::string_view header = uri.substr(5, comma - 5), payload = uri.substr(comma + 1);
    std::vector<std::uint8_t> out;
    if (header.size() < 7 || header.substr(header.size() - 7) != ";base64") {
        out.assign(payload.begin(), payload.end());
        return out;
    }
    out.reserve(payload.size() / 4 * 3);
    std::uint32_t acc = 0;
    int bits = 0;
    for (char ch : payload) {
        int v;
        if (ch >= 'A' && ch <= 'Z')
            v = ch - 'A';
        else if (ch >= 'a' && ch <= 'z')
            v = ch - 'a' + 26;
        else if (ch >= '0' && ch <= '9')
            v = ch - '0' + 52;
        else if (ch == '+' || ch == '-')
            v = 62;
        else if (ch == '/' || ch == '_')
            v = 63;
        else if (ch == '=' || ch == '\n' || ch == '\r' || ch == ' ')
            continue;
        else
            return Error{ErrorCode::malformed, "the data: URI is not valid base64"};
        acc = (acc << 6) | std::uint32_t(v);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out.push_back(std::uint8_t(acc >> bits));
        }
    }
    return out;
}

Result<SceneDocument> parse_scene_document(std::string_view text, const FileMap &files,
                                           const LoadLimits &limits) {
    return parse_document(text, files, limits, nullptr);
}

Result<SceneDocument> parse_scene_document_for_model(std::string_view text,
                                                     std::span<const std::uint8_t> model,
                                                     const FileMap &files,
                                                     const LoadLimits &limits) {
    return parse_document(text, files, limits, &model);
}

Result<SceneDocument> load_job(const JobInput &input, const LoadLimits &limits) {
    auto doc = load_job_scene(input, limits);
    if (!doc) {
        return doc;
    }
    if (auto s = apply_overrides(doc->options, input.params); !s) {
        return s.error();
    }
    if (auto s = apply_job_environment(doc->options, input, limits); !s) {
        return s.error();
    }
    doc->options.budget = limits.budget; // the render keeps to the budget the load did
    return doc;
}

Result<SceneDocument> load_job_scene(const JobInput &input, const LoadLimits &limits) {
    Result<SceneDocument> doc = Error{ErrorCode::internal, ""};
    if (input.kind == JobInput::Kind::scene_document) {
        if (input.scene) {
            return Error{ErrorCode::invalid_argument,
                         "a scene document cannot come with another scene document"};
        }
        doc = parse_scene_document(
            std::string_view(reinterpret_cast<const char *>(input.body.data()), input.body.size()),
            input.files, limits);
    } else if (input.scene) {
        doc = parse_scene_document_for_model(*input.scene, input.body, input.files, limits);
    } else {
        // A bare model: its defaults are default_options()'s (pbr shading). A model that comes
        // with a scene document (above) keeps the document's defaults, so a document renders the
        // same whether its glTF is inline ($.gltf) or a part of its own.
        doc = parse_scene_document_for_model("{}", input.body, input.files, limits);
        if (doc) {
            doc->options.shading = default_options().shading;
        }
    }
    // The variant changes the scene itself (each primitive's material), so it is chosen here,
    // before a server caches the scene (its cache key holds the variant parameter).
    if (doc) {
        auto variant = input.params.find("variant");
        if (variant != input.params.end()) {
            RenderOptions checked; // the parameter table's own check first (invalid_argument)
            if (auto s = apply_overrides(checked, {{variant->first, variant->second}}); !s) {
                return s.error();
            }
        }
        const std::optional<std::string> name =
            variant != input.params.end() ? std::optional(variant->second) : doc->options.variant;
        if (name) {
            if (auto s = select_variant(doc->scene, *name); !s) {
                return s.error();
            }
        }
    }
    return doc;
}

} // namespace dot3
