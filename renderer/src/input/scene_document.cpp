// dot3's JSON scene document (CONTRACT.md), parsed strictly, and the request overrides that the
// HTTP query and the CLI flags share.

#include "dot3/render.hpp"

#include <nlohmann/json.hpp>

#include <charconv>
#include <cmath>
#include <initializer_list>
#include <sstream>

namespace dot3 {

namespace {

using nlohmann::json;

Error bad(const std::string &path, const std::string &what) { return Error{ErrorCode::invalid_scene, path + ": " + what}; }

Status only_keys(const json &j, const std::string &path, std::initializer_list<const char *> keys) {
    if (!j.is_object()) {
        return bad(path, "must be an object");
    }
    for (const auto &[k, v] : j.items()) {
        bool known = false;
        for (const char *key : keys) {
            known = known || k == key;
        }
        if (!known) {
            return bad(path + "." + k, "unknown key");
        }
    }
    return Ok{};
}

Result<float> number(const json &j, const std::string &path, double lo, double hi) {
    if (!j.is_number()) {
        return bad(path, "must be a number");
    }
    const double v = j.get<double>();
    if (!std::isfinite(v) || v < lo || v > hi) {
        std::ostringstream s;
        s << "must be from " << lo << " to " << hi;
        return bad(path, s.str());
    }
    return float(v);
}

Result<int> integer(const json &j, const std::string &path, long lo, long hi) {
    if (!j.is_number_integer()) {
        return bad(path, "must be an integer");
    }
    const long v = j.get<long>();
    if (v < lo || v > hi) {
        return bad(path, "must be from " + std::to_string(lo) + " to " + std::to_string(hi));
    }
    return int(v);
}

template <std::size_t N> Result<std::array<float, N>> vec(const json &j, const std::string &path, double lo, double hi) {
    if (!j.is_array() || j.size() != N) {
        return bad(path, "must be an array of " + std::to_string(N) + " numbers");
    }
    std::array<float, N> out{};
    for (std::size_t i = 0; i < N; ++i) {
        auto v = number(j[i], path + "[" + std::to_string(i) + "]", lo, hi);
        if (!v) {
            return v.error();
        }
        out[i] = *v;
    }
    return out;
}

Result<std::vector<float>> floats(const json &j, const std::string &path, std::size_t multiple) {
    if (!j.is_array()) {
        return bad(path, "must be an array of numbers");
    }
    if (j.size() % multiple != 0) {
        return bad(path, "must hold a multiple of " + std::to_string(multiple) + " numbers");
    }
    std::vector<float> out(j.size());
    for (std::size_t i = 0; i < j.size(); ++i) {
        if (!j[i].is_number()) {
            return bad(path + "[" + std::to_string(i) + "]", "must be a number");
        }
        const double v = j[i].get<double>();
        if (!std::isfinite(v) || std::fabs(v) > 3.0e38) {
            return Error{ErrorCode::unusable, "nonfinite: " + path + "[" + std::to_string(i) + "] is not a finite number"};
        }
        out[i] = float(v);
    }
    return out;
}

Result<std::string> string(const json &j, const std::string &path, std::initializer_list<const char *> allowed = {}) {
    if (!j.is_string()) {
        return bad(path, "must be a string");
    }
    std::string s = j.get<std::string>();
    if (allowed.size() > 0) {
        std::string list;
        for (const char *a : allowed) {
            if (s == a) {
                return s;
            }
            list += list.empty() ? std::string("\"") + a + "\"" : std::string(", \"") + a + "\"";
        }
        return bad(path, "must be one of " + list);
    }
    return s;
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

#define DOT3_TRY(var, expr)                                                                                            \
    auto var = (expr);                                                                                                 \
    if (!var) {                                                                                                        \
        return var.error();                                                                                            \
    }

Status parse_lights(const json &j, RenderOptions &o) {
    if (!j.is_array() || j.size() > 8) {
        return bad("$.lights", "must be an array of at most 8 lights");
    }
    o.lights.clear();
    o.lights_given = true;
    for (std::size_t i = 0; i < j.size(); ++i) {
        const std::string p = "$.lights[" + std::to_string(i) + "]";
        if (auto s = only_keys(j[i], p, {"type", "direction", "position", "color", "intensity", "attenuation"}); !s) {
            return s;
        }
        Light l;
        const json &lj = j[i];
        if (lj.contains("type")) {
            DOT3_TRY(t, string(lj["type"], p + ".type", {"directional", "point"}));
            l.type = *t == "point" ? Light::Type::point : Light::Type::directional;
        }
        if (lj.contains("direction")) {
            DOT3_TRY(d, vec<3>(lj["direction"], p + ".direction", -1e6, 1e6));
            const float len = std::sqrt((*d)[0] * (*d)[0] + (*d)[1] * (*d)[1] + (*d)[2] * (*d)[2]);
            if (!(len > 0)) {
                return bad(p + ".direction", "must not be zero");
            }
            l.direction = {(*d)[0] / len, (*d)[1] / len, (*d)[2] / len};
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
        o.lights.push_back(l);
    }
    return Ok{};
}

Status parse_camera(const json &j, RenderOptions &o) {
    if (auto s = only_keys(j, "$.camera", {"yaw", "pitch", "fov", "projection", "position", "target", "up"}); !s) {
        return s;
    }
    Camera &c = o.camera;
    o.camera_given = true;
    if (j.contains("yaw")) {
        DOT3_TRY(v, number(j["yaw"], "$.camera.yaw", -36000, 36000));
        c.yaw = *v;
    }
    if (j.contains("pitch")) {
        DOT3_TRY(v, number(j["pitch"], "$.camera.pitch", -90, 90));
        c.pitch = *v;
    }
    if (j.contains("fov")) {
        DOT3_TRY(v, number(j["fov"], "$.camera.fov", 1, 179));
        c.yfov_degrees = *v;
    }
    if (j.contains("projection")) {
        DOT3_TRY(v, string(j["projection"], "$.camera.projection", {"perspective", "orthographic"}));
        c.orthographic = *v == "orthographic";
    }
    if (j.contains("position")) {
        DOT3_TRY(v, vec<3>(j["position"], "$.camera.position", -1e9, 1e9));
        c.position = *v;
    }
    if (j.contains("target")) {
        if (!j.contains("position")) {
            return bad("$.camera.target", "needs camera.position");
        }
        DOT3_TRY(v, vec<3>(j["target"], "$.camera.target", -1e9, 1e9));
        c.target = *v;
    }
    if (j.contains("up")) {
        DOT3_TRY(v, vec<3>(j["up"], "$.camera.up", -1e9, 1e9));
        c.up = *v;
    }
    return Ok{};
}

Status parse_output(const json &j, RenderOptions &o) {
    if (auto s = only_keys(j, "$.output", {"width", "height", "background", "msaa", "view"}); !s) {
        return s;
    }
    if (j.contains("width")) {
        DOT3_TRY(v, integer(j["width"], "$.output.width", 1, 4096));
        o.width = *v;
    }
    if (j.contains("height")) {
        DOT3_TRY(v, integer(j["height"], "$.output.height", 1, 4096));
        o.height = *v;
    }
    if (j.contains("background")) {
        DOT3_TRY(v, vec<4>(j["background"], "$.output.background", 0, 1));
        o.background = *v;
    }
    if (j.contains("msaa")) {
        DOT3_TRY(v, integer(j["msaa"], "$.output.msaa", 1, 4));
        if (*v == 3) {
            return bad("$.output.msaa", "must be 1, 2 or 4");
        }
        o.msaa = *v;
    }
    if (j.contains("view")) {
        DOT3_TRY(v, string(j["view"], "$.output.view", {"shaded", "normal", "tangent", "bitangent", "handedness", "uv", "lint"}));
        std::map<std::string, std::string, std::less<>> p{{"view", *v}};
        return apply_overrides(o, p);
    }
    return Ok{};
}

Status parse_material(const json &j, Material &m, bool &touched) {
    if (auto s = only_keys(j, "$.material", {"base_color", "specular", "shininess", "normal_scale", "normal_y"}); !s) {
        return s;
    }
    touched = true;
    if (j.contains("base_color")) {
        DOT3_TRY(v, vec<3>(j["base_color"], "$.material.base_color", 0, 1));
        m.base_color = {(*v)[0], (*v)[1], (*v)[2], 1};
    }
    if (j.contains("specular")) {
        DOT3_TRY(v, vec<3>(j["specular"], "$.material.specular", 0, 100));
        m.specular = *v;
    }
    if (j.contains("shininess")) {
        DOT3_TRY(v, number(j["shininess"], "$.material.shininess", 0, 10000));
        m.shininess = *v;
    }
    if (j.contains("normal_scale")) {
        DOT3_TRY(v, number(j["normal_scale"], "$.material.normal_scale", -100, 100));
        m.normal_scale = *v;
    }
    if (j.contains("normal_y")) {
        DOT3_TRY(v, string(j["normal_y"], "$.material.normal_y", {"up", "down"}));
        m.normal_y_down = *v == "down";
    }
    return Ok{};
}

} // namespace

std::string_view to_string(View view) {
    switch (view) {
    case View::shaded: return "shaded";
    case View::normal: return "normal";
    case View::tangent: return "tangent";
    case View::bitangent: return "bitangent";
    case View::handedness: return "handedness";
    case View::uv: return "uv";
    case View::lint: return "lint";
    }
    return "shaded";
}

RenderOptions default_options() { return RenderOptions{}; }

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
        if (ch >= 'A' && ch <= 'Z') v = ch - 'A';
        else if (ch >= 'a' && ch <= 'z') v = ch - 'a' + 26;
        else if (ch >= '0' && ch <= '9') v = ch - '0' + 52;
        else if (ch == '+' || ch == '-') v = 62;
        else if (ch == '/' || ch == '_') v = 63;
        else if (ch == '=' || ch == '\n' || ch == '\r' || ch == ' ') continue;
        else return Error{ErrorCode::malformed, "the data: URI is not valid base64"};
        acc = (acc << 6) | std::uint32_t(v);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out.push_back(std::uint8_t(acc >> bits));
        }
    }
    return out;
}

namespace {
Result<SceneDocument> parse_document(std::string_view text, const FileMap &files, const LoadLimits &limits,
                                     const std::span<const std::uint8_t> *model);
} // namespace

Result<SceneDocument> parse_scene_document(std::string_view text, const FileMap &files, const LoadLimits &limits) {
    return parse_document(text, files, limits, nullptr);
}

Result<SceneDocument> parse_scene_document_for_model(std::string_view text, std::span<const std::uint8_t> model,
                                                     const FileMap &files, const LoadLimits &limits) {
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
    doc->options.budget = limits.budget; // the render keeps to the budget the load did
    return doc;
}

Result<SceneDocument> load_job_scene(const JobInput &input, const LoadLimits &limits) {
    Result<SceneDocument> doc = Error{ErrorCode::internal, ""};
    if (input.kind == JobInput::Kind::scene_document) {
        if (input.scene) {
            return Error{ErrorCode::invalid_argument, "a scene document cannot come with another scene document"};
        }
        doc = parse_scene_document(std::string_view(reinterpret_cast<const char *>(input.body.data()), input.body.size()),
                                   input.files, limits);
    } else if (input.scene) {
        doc = parse_scene_document_for_model(*input.scene, input.body, input.files, limits);
    } else {
        doc = parse_scene_document_for_model("{}", input.body, input.files, limits);
    }
    return doc;
}

namespace {

Result<SceneDocument> parse_document(std::string_view text, const FileMap &files, const LoadLimits &limits,
                                     const std::span<const std::uint8_t> *model) {
    if (auto s = check_json_shape(text, limits); !s) {
        return s.error();
    }
    json j = json::parse(text, nullptr, false);
    if (j.is_discarded()) {
        return Error{ErrorCode::malformed, "the scene document is not valid JSON"};
    }
    if (auto s = only_keys(j, "$", {"mesh", "gltf", "textures", "material", "lights", "ambient", "camera", "basis", "output",
                                  "animation", "time", "frames", "columns"});
        !s) {
        return s.error();
    }
    SceneDocument doc;
    Scene &scene = doc.scene;
    RenderOptions &o = doc.options;
    if (model != nullptr) {
        if (j.contains("mesh") || j.contains("gltf")) {
            return bad(j.contains("mesh") ? "$.mesh" : "$.gltf", "the model came separately: leave it out of the document");
        }
    } else if (j.contains("mesh") == j.contains("gltf")) {
        return bad("$", j.contains("mesh") ? "give mesh or gltf, not both" : "needs a mesh or a gltf");
    }
    if (model == nullptr && j.contains("mesh")) {
        const json &m = j["mesh"];
        if (auto s = only_keys(m, "$.mesh", {"positions", "normals", "uvs", "tangents", "indices"}); !s) {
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
            return Error{ErrorCode::too_large, "$.mesh.positions: more than " + std::to_string(limits.max_vertices) + " vertices"};
        }
        if (m.contains("normals")) {
            DOT3_TRY(v, floats(m["normals"], "$.mesh.normals", 3));
            if (v->size() != n * 3) {
                return bad("$.mesh.normals", "must hold 3 numbers for each of the " + std::to_string(n) + " vertices");
            }
            p.normals = std::move(v.value());
        }
        if (m.contains("uvs")) {
            DOT3_TRY(v, floats(m["uvs"], "$.mesh.uvs", 2));
            if (v->size() != n * 2) {
                return bad("$.mesh.uvs", "must hold 2 numbers for each of the " + std::to_string(n) + " vertices");
            }
            p.uvs.push_back(std::move(v.value()));
        }
        if (m.contains("tangents") && !p.normals.empty()) {
            DOT3_TRY(v, floats(m["tangents"], "$.mesh.tangents", 4));
            if (v->size() != n * 4) {
                return bad("$.mesh.tangents", "must hold 4 numbers for each of the " + std::to_string(n) + " vertices");
            }
            p.tangents = std::move(v.value());
        }
        if (m.contains("indices")) {
            const json &ij = m["indices"];
            if (!ij.is_array() || ij.size() % 3 != 0) {
                return bad("$.mesh.indices", "must be an array of 3 integers a triangle");
            }
            if (ij.size() > limits.max_indices) {
                return Error{ErrorCode::too_large, "$.mesh.indices: more than " + std::to_string(limits.max_indices)};
            }
            p.indices.resize(ij.size());
            for (std::size_t i = 0; i < ij.size(); ++i) {
                if (!ij[i].is_number_unsigned() && !(ij[i].is_number_integer() && ij[i].get<long long>() >= 0)) {
                    return bad("$.mesh.indices[" + std::to_string(i) + "]", "must be a non-negative integer");
                }
                const auto v = ij[i].get<unsigned long long>();
                if (v >= n) {
                    return Error{ErrorCode::unusable, "index_out_of_range: $.mesh.indices[" + std::to_string(i) + "] = " +
                                                          std::to_string(v) + " but there are " + std::to_string(n) +
                                                          " vertices"};
                }
                p.indices[i] = std::uint32_t(v);
            }
        } else {
            if (n % 3 != 0) {
                return bad("$.mesh.positions", "without indices, must hold whole triangles");
            }
            for (std::size_t i = 0; i < n; ++i) {
                p.indices.push_back(std::uint32_t(i));
            }
        }
        p.material = 0;
        scene.primitives.push_back(std::move(p));
        scene.materials.push_back(Material{});
    } else {
        std::vector<std::uint8_t> bytes;
        const json g = model != nullptr ? json() : j["gltf"];
        if (model != nullptr) {
            bytes.assign(model->begin(), model->end());
        } else if (g.is_string()) {
            DOT3_TRY(b, decode_data_uri(g.get<std::string>()));
            bytes = std::move(b.value());
        } else if (g.is_object()) {
            const std::string dumped = g.dump();
            bytes.assign(dumped.begin(), dumped.end());
        } else {
            return bad("$.gltf", "must be a data: URI or an inline glTF object");
        }
        DOT3_TRY(loaded, load_gltf(bytes, files, limits));
        scene = std::move(loaded.value());
        if (scene.materials.empty()) {
            scene.materials.push_back(Material{});
            for (auto &p : scene.primitives) {
                p.material = 0;
            }
        }
        for (auto &p : scene.primitives) {
            if (p.material < 0) {
                p.material = 0;
            }
        }
    }

    // `textures` and `material` apply to every material of the scene.
    if (j.contains("textures")) {
        const json &t = j["textures"];
        if (auto s = only_keys(t, "$.textures", {"normal", "base_color", "gloss"}); !s) {
            return s.error();
        }
        // What the images decode to (pixels, mips, the GPU's copies), from their headers,
        // before any is decoded.
        std::size_t image_bytes = 0;
        for (const char *name : {"normal", "base_color", "gloss"}) {
            if (t.contains(name) && t[name].is_string()) {
                auto bytes = decode_data_uri(t[name].get<std::string>());
                auto size = bytes ? read_image_size(*bytes, limits.image) : Result<ImageSize>(bytes.error());
                if (!size) {
                    return Error{size.error().code, std::string("$.textures.") + name + ": " + size.error().message};
                }
                image_bytes = saturating_mul_add(std::size_t(size->width) * std::size_t(size->height), 4 * 10 / 3,
                                                 image_bytes);
            }
        }
        if (auto s = limits.budget.check_bytes(image_bytes, "$.textures"); !s) {
            return s.error();
        }
        for (const char *name : {"normal", "base_color", "gloss"}) {
            if (!t.contains(name)) {
                continue;
            }
            DOT3_TRY(tex, texture(t[name], std::string("$.textures.") + name, limits));
            const int index = int(scene.textures.size());
            scene.textures.push_back(std::move(tex.value()));
            for (auto &m : scene.materials) {
                TextureRef &ref = std::string(name) == "normal" ? m.normal_texture
                                  : std::string(name) == "base_color" ? m.base_color_texture
                                                                      : m.gloss_texture;
                ref = TextureRef{};
                ref.texture = index;
                if (std::string(name) == "gloss") {
                    m.gloss_from_roughness = false;
                }
            }
        }
    }
    if (j.contains("material")) {
        Material overrides;
        bool touched = false;
        if (auto s = parse_material(j["material"], overrides, touched); !s) {
            return s.error();
        }
        const json &mj = j["material"];
        for (auto &m : scene.materials) {
            if (mj.contains("base_color")) m.base_color = overrides.base_color;
            if (mj.contains("specular")) m.specular = overrides.specular;
            if (mj.contains("shininess")) m.shininess = overrides.shininess;
            if (mj.contains("normal_scale")) m.normal_scale = overrides.normal_scale;
            if (mj.contains("normal_y")) m.normal_y_down = overrides.normal_y_down;
        }
    }
    if (j.contains("lights")) {
        if (auto s = parse_lights(j["lights"], o); !s) {
            return s.error();
        }
    }
    if (j.contains("ambient")) {
        DOT3_TRY(v, vec<3>(j["ambient"], "$.ambient", 0, 1e6));
        o.ambient = *v;
    }
    if (j.contains("camera")) {
        if (auto s = parse_camera(j["camera"], o); !s) {
            return s.error();
        }
    }
    if (j.contains("basis")) {
        const json &b = j["basis"];
        if (auto s = only_keys(b, "$.basis", {"method", "anisotropic", "animate"}); !s) {
            return s.error();
        }
        if (b.contains("method")) {
            DOT3_TRY(v, string(b["method"], "$.basis.method", {"auto", "provided", "mikktspace", "seed"}));
            std::map<std::string, std::string, std::less<>> p{{"basis", *v}};
            if (auto s = apply_overrides(o, p); !s) {
                return s.error();
            }
        }
        if (b.contains("anisotropic")) {
            if (!b["anisotropic"].is_boolean()) {
                return bad("$.basis.anisotropic", "must be true or false");
            }
            o.anisotropic = b["anisotropic"].get<bool>();
        }
        if (b.contains("animate")) {
            DOT3_TRY(v, string(b["animate"], "$.basis.animate", {"skin", "recompute"}));
            o.animate = *v == "skin" ? RenderOptions::Animate::skin : RenderOptions::Animate::recompute;
        }
    }
    if (j.contains("animation")) {
        const json &a = j["animation"];
        if (a.is_number_unsigned()) {
            o.animation = std::to_string(a.get<std::uint64_t>());
        } else if (a.is_string() && !a.get<std::string>().empty()) {
            o.animation = a.get<std::string>();
        } else {
            return bad("$.animation", "must be an animation's index or name");
        }
    }
    if (j.contains("time")) {
        DOT3_TRY(v, number(j["time"], "$.time", -1e6, 1e6));
        o.time = float(*v);
    }
    if (j.contains("frames")) {
        DOT3_TRY(v, integer(j["frames"], "$.frames", 1, 256));
        o.frames = int(*v);
    }
    if (j.contains("columns")) {
        DOT3_TRY(v, integer(j["columns"], "$.columns", 1, 256));
        o.columns = int(*v);
    }
    if (j.contains("output")) {
        if (auto s = parse_output(j["output"], o); !s) {
            return s.error();
        }
    }
    return doc;
}

Result<std::vector<float>> parse_list(std::string_view text, std::size_t count, const std::string &name) {
    std::vector<float> out;
    std::size_t start = 0;
    while (start <= text.size()) {
        std::size_t end = text.find(',', start);
        if (end == std::string_view::npos) {
            end = text.size();
        }
        const std::string_view item = text.substr(start, end - start);
        float v = 0;
        const auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), v);
        if (ec != std::errc() || ptr != item.data() + item.size() || !std::isfinite(v)) {
            return Error{ErrorCode::invalid_argument, name + " must be " + std::to_string(count) +
                                                          " comma-separated numbers, not '" + std::string(text) + "'"};
        }
        out.push_back(v);
        start = end + 1;
    }
    if (out.size() != count) {
        return Error{ErrorCode::invalid_argument, name + " must be " + std::to_string(count) + " comma-separated numbers"};
    }
    return out;
}

Result<float> parse_number(std::string_view text, float lo, float hi, const std::string &name) {
    auto v = parse_list(text, 1, name);
    if (!v) {
        return v.error();
    }
    if ((*v)[0] < lo || (*v)[0] > hi) {
        std::ostringstream s;
        s << name << " must be from " << lo << " to " << hi;
        return Error{ErrorCode::invalid_argument, s.str()};
    }
    return (*v)[0];
}

float srgb_to_linear(float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); }

} // namespace

Status apply_overrides(RenderOptions &o, const std::map<std::string, std::string, std::less<>> &params) {
    for (const auto &[key, value] : params) {
        if (key == "width" || key == "height" || key == "size") {
            auto v = parse_number(value, 1, 4096, key);
            if (!v || *v != std::floor(*v)) {
                return Error{ErrorCode::invalid_argument, key + " must be an integer from 1 to 4096"};
            }
            if (key != "height") o.width = int(*v);
            if (key != "width") o.height = int(*v);
        } else if (key == "yaw" || key == "pitch" || key == "fov") {
            auto v = key == "yaw" ? parse_number(value, -36000, 36000, key)
                   : key == "pitch" ? parse_number(value, -90, 90, key)
                                    : parse_number(value, 1, 179, key);
            if (!v) return v.error();
            (key == "yaw" ? o.camera.yaw : key == "pitch" ? o.camera.pitch : o.camera.yfov_degrees) = *v;
            o.camera_given = true;
        } else if (key == "light") {
            auto v = parse_list(value, 3, "light");
            if (!v) return v.error();
            const float len = std::sqrt((*v)[0] * (*v)[0] + (*v)[1] * (*v)[1] + (*v)[2] * (*v)[2]);
            if (!(len > 0)) return Error{ErrorCode::invalid_argument, "light must not be zero"};
            Light l;
            l.direction = {(*v)[0] / len, (*v)[1] / len, (*v)[2] / len};
            if (o.lights_given && o.lights.size() == 1 && o.lights[0].type == Light::Type::directional) {
                l.color = o.lights[0].color;
                l.intensity = o.lights[0].intensity;
            }
            o.lights = {l};
            o.lights_given = true;
        } else if (key == "view") {
            static const std::pair<const char *, View> views[] = {
                {"shaded", View::shaded}, {"normal", View::normal}, {"tangent", View::tangent},
                {"bitangent", View::bitangent}, {"handedness", View::handedness}, {"uv", View::uv}, {"lint", View::lint}};
            bool found = false;
            for (const auto &[name, v] : views) {
                if (value == name) {
                    o.view = v;
                    found = true;
                }
            }
            if (!found) return Error{ErrorCode::invalid_argument, "view must be shaded, normal, tangent, bitangent, handedness, uv or lint"};
        } else if (key == "basis") {
            if (value == "auto") o.basis = BasisChoice::automatic;
            else if (value == "provided") o.basis = BasisChoice::provided;
            else if (value == "mikktspace") o.basis = BasisChoice::mikktspace;
            else if (value == "seed") o.basis = BasisChoice::seed;
            else return Error{ErrorCode::invalid_argument, "basis must be auto, provided, mikktspace or seed"};
        } else if (key == "background") {
            std::string hex = value;
            if (!hex.empty() && hex[0] == '#') hex = hex.substr(1);
            if ((hex.size() != 6 && hex.size() != 8) || hex.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos) {
                return Error{ErrorCode::invalid_argument, "background must be hex RRGGBB or RRGGBBAA"};
            }
            float c[4] = {0, 0, 0, 1};
            for (std::size_t i = 0; i < hex.size() / 2; ++i) {
                c[i] = float(std::stoi(hex.substr(i * 2, 2), nullptr, 16)) / 255.0f;
            }
            // Hex colours are sRGB, as on the web; the document's background is linear.
            o.background = {srgb_to_linear(c[0]), srgb_to_linear(c[1]), srgb_to_linear(c[2]), c[3]};
        } else if (key == "msaa") {
            if (value != "1" && value != "2" && value != "4") return Error{ErrorCode::invalid_argument, "msaa must be 1, 2 or 4"};
            o.msaa = value[0] - '0';
        } else if (key == "camera") {
            auto v = parse_list(value, 6, "camera");
            if (!v) return v.error();
            o.camera.position = Vec3f{(*v)[0], (*v)[1], (*v)[2]};
            o.camera.target = Vec3f{(*v)[3], (*v)[4], (*v)[5]};
            o.camera_given = true;
        } else if (key == "animation") {
            if (value.empty()) return Error{ErrorCode::invalid_argument, "animation must be an index or a name"};
            o.animation = value;
        } else if (key == "time") {
            auto v = parse_number(value, -1e6f, 1e6f, "time");
            if (!v) return v.error();
            o.time = *v;
        } else if (key == "frames" || key == "columns") {
            auto v = parse_number(value, 1, 256, key);
            if (!v || *v != std::floor(*v)) {
                return Error{ErrorCode::invalid_argument, key + " must be an integer from 1 to 256"};
            }
            (key == "frames" ? o.frames : o.columns) = int(*v);
        } else if (key == "light_color") {
            std::string hex = value;
            if (!hex.empty() && hex[0] == '#') hex = hex.substr(1);
            if (hex.size() != 6 || hex.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos) {
                return Error{ErrorCode::invalid_argument, "light_color must be hex RRGGBB"};
            }
            Vec3f c;
            for (std::size_t i = 0; i < 3; ++i) {
                c[i] = srgb_to_linear(float(std::stoi(hex.substr(i * 2, 2), nullptr, 16)) / 255.0f);
            }
            o.light_color = c;
        } else if (key == "intensity") {
            auto v = parse_number(value, 0, 1e4f, "intensity");
            if (!v) return v.error();
            o.light_intensity = *v;
        } else if (key == "normal_y") {
            if (value != "up" && value != "down") return Error{ErrorCode::invalid_argument, "normal_y must be up or down"};
            o.normal_y_down = value == "down";
        } else if (key == "animate") {
            if (value == "skin") o.animate = RenderOptions::Animate::skin;
            else if (value == "recompute") o.animate = RenderOptions::Animate::recompute;
            else return Error{ErrorCode::invalid_argument, "animate must be skin or recompute"};
        } else {
            return Error{ErrorCode::invalid_argument, "unknown parameter '" + key + "'"};
        }
    }
    return Ok{};
}

} // namespace dot3
