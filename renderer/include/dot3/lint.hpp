#pragma once
// The deck's authoring rules made machine-checkable ("How to Author for Texture Space": no
// mirroring, no degenerate or stretched projections), plus the checks on the data itself.

#include "dot3/scene.hpp"

#include <string>
#include <vector>

namespace dot3 {

/// Thresholds of the mapping checks (documented in the README).
struct LintThresholds {
    float stretch = 2.0f;            ///< uv_stretched when |S|/|T| > stretch or < 1/stretch
    float skew_degrees = 30.0f;      ///< uv_skewed when the S-T angle is more than this from 90
    float tangent_tolerance = 0.01f; ///< tangent_invalid when | |xyz| - 1 | exceeds it
    std::size_t max_listed = 10;     ///< triangles listed per finding
};

enum class Severity { info, warning, error };
std::string_view to_string(Severity s);

struct LintIssue {
    std::string code; ///< e.g. "uv_mirrored" (docs/scene-document.md's list)
    Severity severity = Severity::warning;
    int mesh = -1, primitive = -1;      ///< -1 when the finding is about the whole asset
    std::size_t count = 0;              ///< triangles (or vertices) affected
    std::vector<std::size_t> triangles; ///< the first few
    std::string message;                ///< for an artist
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

/// The report as JSON (docs/http-api.md, the lint report).
std::string lint_json(const LintReport &report);

} // namespace dot3
