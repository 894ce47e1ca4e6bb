#include "dot3/result.hpp"

namespace dot3 {

std::string_view to_string(ErrorCode code) noexcept {
    switch (code) {
    case ErrorCode::egl_unavailable: return "egl_unavailable";
    case ErrorCode::egl_failed: return "egl_failed";
    case ErrorCode::gl_failed: return "gl_failed";
    case ErrorCode::self_test_failed: return "self_test_failed";
    case ErrorCode::invalid_argument: return "invalid_argument";
    case ErrorCode::malformed: return "malformed";
    case ErrorCode::invalid_scene: return "invalid_scene";
    case ErrorCode::too_large: return "too_large";
    case ErrorCode::unusable: return "unusable";
    case ErrorCode::forbidden_uri: return "forbidden_uri";
    case ErrorCode::missing_file: return "missing_file";
    case ErrorCode::unsupported_format: return "unsupported_format";
    case ErrorCode::io_failed: return "io_failed";
    case ErrorCode::render_deadline: return "render_deadline";
    case ErrorCode::internal: return "internal";
    }
    return "internal";
}

} // namespace dot3
