#pragma once
// The deck's authoring rules made machine-checkable ("How to Author for Texture Space": no
// mirroring, no degenerate or stretched projections), plus the checks on the data itself.

#include "dot3/render.hpp"
#include "dot3/scene.hpp"

#include <array>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace dot3 {

/// Thresholds of the mapping checks (documented in the README).
struct LintThresholds {
    float stretch = 2.0f;            ///< uv_stretched when |S|/|T| > stretch or < 1/stretch
    float skew_degrees = 30.0f;      ///< uv_skewed when the S-T angle is more than this from 90
    float tangent_tolerance = 0.01f; ///< tangent_invalid when | |xyz| - 1 | exceeds it
    /// seam_visible when the world-space normals on the two sides of a smooth UV seam differ by
    /// more than this many degrees
    float seam_degrees = 10.0f;
    std::size_t max_listed = 10; ///< triangles listed per finding
};

/// Sets one threshold from its name as a query parameter has it (`max_stretch` 1..1000,
/// `max_skew` 0..90 degrees, `max_seam` 0..180 degrees; the CLI's `--max-stretch`, ...). An
/// unknown name, or a value that is not a number in range, is invalid_argument naming `shown`
/// (the flag or parameter as the user wrote it).
Status set_lint_threshold(LintThresholds &thresholds, std::string_view name, std::string_view value,
                          std::string_view shown);

/// The codes of lint's checks, in the order a JUnit report lists them as test cases (the README's
/// table of lint codes). Every finding's code is one of these, or `invalid`: lint_load_error's
/// for a load failure no check names.
inline constexpr std::array<std::string_view, 16> kLintCodes = {
    "uv_mirrored",        "uv_degenerate",   "geometry_degenerate", "uv_stretched",
    "uv_skewed",          "tangent_missing", "tangent_invalid",     "tangent_w_inconsistent",
    "uv_missing",         "normal_missing",  "normal_invalid",      "nonfinite",
    "index_out_of_range", "gltf_invalid",    "unsupported",         "seam_visible"};

enum class Severity { info, warning, error };
std::string_view to_string(Severity s);

struct LintIssue {
    std::string code; ///< e.g. "uv_mirrored" (docs/scene-document.md's list)
    Severity severity = Severity::warning;
    int mesh = -1, primitive = -1;      ///< -1 when the finding is about the whole asset
    std::size_t count = 0;              ///< triangles (or vertices) affected
    std::vector<std::size_t> triangles; ///< the first few
    std::string message;                ///< for an artist
    std::string
        pointer; ///< a JSON pointer into the glTF ("/materials/0/normalTexture/scale"), or empty
};

struct LintReport {
    std::vector<LintIssue> issues;
    std::size_t errors = 0, warnings = 0, infos = 0;
    bool ok() const { return errors == 0; }
};

/// Lints a loaded scene.
LintReport lint_scene(const Scene &scene, const LintThresholds &thresholds = {});

/// Lints a model or document whose loading failed: the load error becomes one error finding
/// (nonfinite, index_out_of_range, uv_missing, or `invalid` for anything else).
LintReport lint_load_error(const Error &error);

/// Validates a GLB or glTF JSON (told apart by the GLB magic) as glTF 2.0 without loading it:
/// JSON types, required properties and enum values, index references, buffer views inside their
/// buffers, accessors inside their views, accessor min/max against the data, non-finite floats,
/// indices below the vertex count, node loops, and the texture coordinates and tangent space the
/// materials need (renderer/src/input/gltf_validate.cpp lists them). Each finding is a
/// `gltf_invalid` error with `pointer` set. External URIs are looked up in `files`; the JSON is
/// checked against `limits` (depth, string and array sizes) before it is parsed.
std::vector<LintIssue> validate_gltf(std::span<const std::uint8_t> model, const FileMap &files = {},
                                     const LoadLimits &limits = {});

/// validate_gltf on the glTF a job carries: a GLB or glTF body, or a scene document's `gltf` (an
/// inline object, whose pointers then start at /gltf, or a data: URI, whose findings say so). A
/// scene document with a `mesh`, or one that is not JSON, has none to validate.
std::vector<LintIssue> validate_job_gltf(const JobInput &job, const LoadLimits &limits = {});

/// Adds validate_gltf's findings to a report and recounts its summary. `load_failed`: the report
/// is lint_load_error's. When the validation found no error, that load error is a limit of
/// dot3's (an extension it does not honour, a value its parser is stricter on than glTF), not an
/// error in the asset, and becomes `unsupported` (a warning).
void add_gltf_validation(LintReport &report, std::vector<LintIssue> validation, bool load_failed);

/// The report as JSON (docs/http-api.md, the lint report).
std::string lint_json(const LintReport &report);

} // namespace dot3
