#pragma once
// The only way renderer sources reach OpenGL: core-profile prototypes, exported by GLVND's
// libOpenGL, plus small helpers. Nothing outside renderer/src/gl includes this.

#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

#include "dot3/image.hpp"
#include "dot3/result.hpp"

#include <string>

namespace dot3::gl {

/// Returns gl_failed naming `what` and the GL error if glGetError reports one (draining it).
Status check(const char *what);

/// Reads the bound read framebuffer's w x h RGBA8 pixels into an Image, rows top to bottom
/// (GL's run bottom to top).
Image read_pixels(int width, int height);

/// The same from a 16-bit (GL_RGBA16) read framebuffer: Image::rgba16 as read, and rgba from it
/// rounded to 8 bits.
Image read_pixels16(int width, int height);

/// Compiles and links a program from GLSL sources; gl_failed carries the info log.
Result<GLuint> make_program(const std::string &vertex_source, const std::string &fragment_source);

} // namespace dot3::gl
