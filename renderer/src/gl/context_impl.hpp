#pragma once
// RenderContext's private state, shared by the sources in renderer/src/gl.

#include "dot3/render_context.hpp"
#include "gl/egl.hpp"
#include "gl/gl.hpp"

#include <cstdint>
#include <map>
#include <string>
#include <utility>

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
    /// Specular slices (pbr_shaders.hpp's kSpecularSlice) by environment_key and chain level, a
    /// bounded number, made on first use by a draw whose roughness is one value.
    std::map<std::pair<std::uint64_t, float>, GLuint> specular_slices;

    ~Impl();
};

} // namespace dot3
