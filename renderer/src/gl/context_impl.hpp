#pragma once
// RenderContext's private state, shared by the sources in renderer/src/gl.

#include "dot3/render_context.hpp"
#include "gl/egl.hpp"
#include "gl/gl.hpp"

#include <map>
#include <string>

namespace dot3 {

struct RenderContext::Impl {
    egl::Display display;
    EGLContext context = EGL_NO_CONTEXT;
    ContextInfo info;

    GLuint pattern_program = 0; ///< the self-test triangle's program, made on first use
    GLuint empty_vao = 0;       ///< core profile needs a bound VAO even for attribute-less draws
    std::map<std::string, GLuint> programs; ///< scene programs by their #define set
    /// Prefiltered environments' textures by environment_key (prepare/environment.hpp), at most
    /// a few, and the DFG table's: made on first use by shading pbr.
    std::map<std::uint64_t, GLuint> environments;
    GLuint dfg_texture = 0;

    ~Impl();
};

} // namespace dot3
