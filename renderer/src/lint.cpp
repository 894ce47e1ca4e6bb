#include "dot3/lint.hpp"

#include "dot3/basis.hpp"
#include "lint_seams.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <tuple>

namespace dot3 {

std::string_view to_string(Severity s) {
    switch (s) {
    case Severity::info: return "info";
    case Severity::warning: return "warning";
    case Severity::error: return "error";
    }
    return "info";
}

namespace {

struct Finding {
    const char *code;
    Severity severity;
    const char *message;
};

constexpr Finding kMirrored{
    "uv_mirrored", Severity::warning,
    "the texture is mirrored on these triangles (applied backwards): their tangent w is -1"};
constexpr Finding kUvDegenerate{
    "uv_degenerate", Severity::warning,
    "these triangles have zero UV area: the normal map cannot orient them"};
constexpr Finding kGeometryDegenerate{"geometry_degenerate", Severity::warning,
                                      "these triangles have zero area"};
constexpr Finding kStretched{"uv_stretched", Severity::warning,
                             "the texture is stretched much more along one axis than the other"};
constexpr Finding kSkewed{"uv_skewed", Severity::warning,
                          "the texture's u and v axes are far from perpendicular"};

void add(LintReport &r, const Finding &f, int mesh, int primitive,
         const std::vector<std::size_t> &tris, std::size_t max_listed,
         const std::string &detail = "") {
    if (tris.empty()) {
        return;
    }
    LintIssue i;
    i.code = f.code;
    i.severity = f.severity;
    i.mesh = mesh;
    i.primitive = primitive;
    i.count = tris.size();
    i.triangles.assign(tris.begin(),
                       tris.begin() + std::ptrdiff_t(std::min(tris.size(), max_listed)));
    i.message = std::string(f.message) + detail;
    r.issues.push_back(std::move(i));
}

void add_simple(LintReport &r, const char *code, Severity s, int mesh, int primitive,
                std::size_t count, std::string message) {
    LintIssue i;
    i.code = code;
    i.severity = s;
    i.mesh = mesh;
    i.primitive = primitive;
    i.count = count;
    i.message = std::move(message);
    r.issues.push_back(std::move(i));
}

// normal_invalid: NORMALs of zero length or not finite (the loader replaced them; see
// input/normal_fallback.hpp). Counted, as the mapping codes are, in triangles (those with such a
// corner), the first listed; the message gives the NORMALs.
void lint_invalid_normals(const Primitive &p, const LintThresholds &th, LintReport &r) {
    std::vector<bool> invalid(p.vertex_count(), false);
    for (const std::uint32_t v : p.invalid_normals) {
        invalid[v] = true;
    }
    std::vector<std::size_t> tris;
    for (std::size_t t = 0; t + 2 < p.indices.size(); t += 3) {
        if (invalid[p.indices[t]] || invalid[p.indices[t + 1]] || invalid[p.indices[t + 2]]) {
            tris.push_back(t / 3);
        }
    }
    const std::size_t n = p.invalid_normals.size();
    LintIssue i;
    i.code = "normal_invalid";
    i.severity = Severity::warning;
    i.mesh = p.mesh;
    i.primitive = p.primitive;
    i.count = tris.size();
    i.triangles.assign(tris.begin(),
                       tris.begin() + std::ptrdiff_t(std::min(tris.size(), th.max_listed)));
    i.message = std::to_string(n) + (n == 1 ? " NORMAL is" : " NORMALs are") +
                " of zero length or not finite: each takes the area-weighted normal of its "
                "triangles";
    r.issues.push_back(std::move(i));
}

void tally(LintReport &r) {
    r.errors = r.warnings = r.infos = 0;
    for (const auto &i : r.issues) {
        // A new check's code belongs in kLintCodes (the CLI's JUnit cases come from there).
        assert(i.code == "invalid" ||
               std::find(kLintCodes.begin(), kLintCodes.end(), i.code) != kLintCodes.end());
        (i.severity == Severity::error     ? r.errors
         : i.severity == Severity::warning ? r.warnings
                                           : r.infos)++;
    }
}

} // namespace

LintReport lint_scene(const Scene &scene, const LintThresholds &th) {
    LintReport r;
    static const Material kDefault;
    for (const auto &p : scene.primitives) {
        const Material &m = p.material >= 0 && std::size_t(p.material) < scene.materials.size()
                                ? scene.materials[std::size_t(p.material)]
                                : kDefault;
        const int set = m.normal_texture.texture >= 0 ? m.normal_texture.texcoord : 0;
        const bool has_uvs = std::size_t(set) < p.uvs.size();
        if (m.normal_texture.texture >= 0 && !has_uvs) {
            add_simple(r, "uv_missing", Severity::error, p.mesh, p.primitive, p.indices.size() / 3,
                       "the material has a normal map but the primitive has no TEXCOORD_" +
                           std::to_string(set));
        }
        if (p.normals.empty()) {
            add_simple(
                r, "normal_missing", Severity::warning, p.mesh, p.primitive, p.vertex_count(),
                "no NORMAL: flat normals are used (and any TANGENT is ignored, as glTF requires)");
        }
        if (!p.invalid_normals.empty()) {
            lint_invalid_normals(p, th, r);
        }
        if (has_uvs && m.normal_texture.texture >= 0 && p.tangents.empty() && !p.normals.empty()) {
            add_simple(r, "tangent_missing", Severity::info, p.mesh, p.primitive, p.vertex_count(),
                       "no TANGENT: dot3 computes MikkTSpace tangents, as glTF specifies");
        }
        if (!p.tangents.empty()) {
            std::size_t bad = 0;
            for (std::size_t v = 0; v < p.tangents.size() / 4; ++v) {
                const float *t = &p.tangents[v * 4];
                const float len = std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
                if (!std::isfinite(len) || std::fabs(len - 1) > th.tangent_tolerance ||
                    (t[3] != 1 && t[3] != -1)) {
                    ++bad;
                }
            }
            if (bad > 0) {
                add_simple(r, "tangent_invalid", Severity::error, p.mesh, p.primitive, bad,
                           std::to_string(bad) +
                               " TANGENT values are not unit length with w = +1 or -1");
            }
            std::vector<std::size_t> mixed;
            for (std::size_t t = 0; t + 2 < p.indices.size(); t += 3) {
                const float w0 = p.tangents[p.indices[t] * 4 + 3],
                            w1 = p.tangents[p.indices[t + 1] * 4 + 3],
                            w2 = p.tangents[p.indices[t + 2] * 4 + 3];
                if ((w0 < 0) != (w1 < 0) || (w0 < 0) != (w2 < 0)) {
                    mixed.push_back(t / 3);
                }
            }
            add(r,
                {"tangent_w_inconsistent", Severity::warning,
                 "these triangles mix tangent w = +1 and -1 at their corners, so their bitangent "
                 "flips inside them"},
                p.mesh, p.primitive, mixed, th.max_listed);
        }
        if (!has_uvs) {
            continue;
        }
        std::vector<std::size_t> mirrored, uv_degenerate, geometry_degenerate, stretched, skewed;
        const auto &uv = p.uvs[std::size_t(set)];
        for (std::size_t t = 0; t + 2 < p.indices.size(); t += 3) {
            const std::uint32_t a = p.indices[t], b = p.indices[t + 1], c = p.indices[t + 2];
            float reference[3] = {0, 0, 0};
            if (!p.normals.empty()) {
                for (int k = 0; k < 3; ++k) {
                    reference[k] = p.normals[a * 3 + std::size_t(k)] +
                                   p.normals[b * 3 + std::size_t(k)] +
                                   p.normals[c * 3 + std::size_t(k)];
                }
            }
            const TriangleFacts f = triangle_facts(
                &p.positions[a * 3], &p.positions[b * 3], &p.positions[c * 3], &uv[a * 2],
                &uv[b * 2], &uv[c * 2], p.normals.empty() ? nullptr : reference);
            const std::size_t tri = t / 3;
            if (f.geometry_degenerate) {
                geometry_degenerate.push_back(tri);
                continue;
            }
            if (f.uv_degenerate) {
                uv_degenerate.push_back(tri);
                continue;
            }
            if (f.handedness < 0) {
                mirrored.push_back(tri);
            }
            if (f.stretch > th.stretch || f.stretch < 1 / th.stretch) {
                stretched.push_back(tri);
            }
            if (std::fabs(f.skew_degrees - 90) > th.skew_degrees) {
                skewed.push_back(tri);
            }
        }
        add(r, kMirrored, p.mesh, p.primitive, mirrored, th.max_listed);
        add(r, kUvDegenerate, p.mesh, p.primitive, uv_degenerate, th.max_listed);
        add(r, kGeometryDegenerate, p.mesh, p.primitive, geometry_degenerate, th.max_listed);
        char detail[96];
        std::snprintf(detail, sizeof detail, " (|S|/|T| beyond %.3g)", double(th.stretch));
        add(r, kStretched, p.mesh, p.primitive, stretched, th.max_listed, detail);
        std::snprintf(detail, sizeof detail, " (more than %.3g degrees from perpendicular)",
                      double(th.skew_degrees));
        add(r, kSkewed, p.mesh, p.primitive, skewed, th.max_listed, detail);
        if (m.normal_texture.texture >= 0 &&
            std::size_t(m.normal_texture.texture) < scene.textures.size()) {
            lint_seams(p, m, scene.textures[std::size_t(m.normal_texture.texture)].image, th, r);
        }
    }
    tally(r);
    return r;
}

LintReport lint_load_error(const Error &e) {
    LintReport r;
    std::string code = "invalid";
    for (const char *known : {"nonfinite", "index_out_of_range", "uv_missing"}) {
        if (e.message.find(std::string(known) + ":") != std::string::npos) {
            code = known;
        }
    }
    add_simple(r, code == "invalid" ? "invalid" : code.c_str(), Severity::error, -1, -1, 1,
               e.message);
    r.issues.back().code = code;
    tally(r);
    return r;
}

Status set_lint_threshold(LintThresholds &thresholds, std::string_view name, std::string_view value,
                          std::string_view shown) {
    for (const auto &[key, field, lo, hi] :
         {std::tuple{"max_stretch", &thresholds.stretch, 1.0f, 1000.0f},
          std::tuple{"max_skew", &thresholds.skew_degrees, 0.0f, 90.0f},
          std::tuple{"max_seam", &thresholds.seam_degrees, 0.0f, 180.0f}}) {
        if (name != key) {
            continue;
        }
        const std::string text(value);
        char *end = nullptr;
        const float v = std::strtof(text.c_str(), &end);
        if (end == text.c_str() || *end != '\0' || !(v >= lo && v <= hi)) {
            return Error{ErrorCode::invalid_argument,
                         std::string(shown) + " must be a number from " + std::to_string(int(lo)) +
                             " to " + std::to_string(int(hi))};
        }
        *field = v;
        return Ok{};
    }
    return Error{ErrorCode::invalid_argument,
                 std::string(shown) +
                     " is not a lint parameter (max_stretch, max_skew and max_seam are)"};
}

std::vector<LintIssue> validate_job_gltf(const JobInput &job, const LoadLimits &limits) {
    if (job.kind != JobInput::Kind::scene_document) {
        return validate_gltf(job.body, job.files, limits);
    }
    // Untrusted JSON: its shape is checked before a tree is built (as the loader does); the glTF
    // in it is checked again by validate_gltf.
    const std::string_view text(reinterpret_cast<const char *>(job.body.data()), job.body.size());
    if (!check_json_shape(text, limits)) {
        return {};
    }
    const auto doc = nlohmann::json::parse(text, nullptr, false);
    if (!doc.is_object() || !doc.contains("gltf")) {
        return {};
    }
    const auto &g = doc["gltf"];
    std::vector<LintIssue> found;
    if (g.is_object()) {
        const std::string gltf = g.dump();
        found = validate_gltf(
            std::span(reinterpret_cast<const std::uint8_t *>(gltf.data()), gltf.size()), job.files,
            limits);
        for (auto &f : found) {
            f.pointer = "/gltf" + (f.pointer == "/" ? std::string() : f.pointer);
        }
    } else if (g.is_string()) {
        const auto bytes = decode_data_uri(g.get<std::string>());
        if (!bytes) {
            return {};
        }
        found = validate_gltf(*bytes, job.files, limits);
        for (auto &f : found) {
            f.message = "in the glTF of $.gltf's data: URI: " + f.message;
        }
    }
    return found;
}

void add_gltf_validation(LintReport &report, std::vector<LintIssue> validation, bool load_failed) {
    const bool valid = std::none_of(validation.begin(), validation.end(), [](const LintIssue &i) {
        return i.severity == Severity::error;
    });
    if (load_failed && valid) {
        for (auto &i : report.issues) {
            i.message = "dot3 cannot load this valid glTF: " + i.message;
            i.code = "unsupported";
            i.severity = Severity::warning;
        }
    }
    for (auto &i : validation) {
        report.issues.push_back(std::move(i));
    }
    tally(report);
}

std::string lint_json(const LintReport &r) {
    nlohmann::json issues = nlohmann::json::array();
    for (const auto &i : r.issues) {
        nlohmann::json issue = {{"code", i.code},      {"severity", to_string(i.severity)},
                                {"mesh", i.mesh},      {"primitive", i.primitive},
                                {"count", i.count},    {"triangles", i.triangles},
                                {"message", i.message}};
        if (!i.pointer.empty()) {
            issue["pointer"] = i.pointer;
        }
        issues.push_back(std::move(issue));
    }
    nlohmann::json j = {
        {"ok", r.ok()},
        {"summary", {{"errors", r.errors}, {"warnings", r.warnings}, {"infos", r.infos}}},
        {"issues", issues}};
    return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

} // namespace dot3
