#include "gl/gl.hpp"

#include <algorithm>
#include <string>
#include <vector>

namespace dot3::gl {

namespace {

std::string error_name(GLenum e) {
    switch (e) {
    case GL_INVALID_ENUM: return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE: return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION: return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION: return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY: return "GL_OUT_OF_MEMORY";
    default: return "GL error " + std::to_string(e);
    }
}

Result<GLuint> compile(GLenum stage, const std::string &source) {
    GLuint shader = glCreateShader(stage);
    const char *text = source.c_str();
    glShaderSource(shader, 1, &text, nullptr);
    glCompileShader(shader);
    GLint ok = GL_FALSE;
    glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    if (ok != GL_TRUE) {
        GLint length = 0;
        glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
        std::vector<char> log(std::size_t(length > 0 ? length : 1));
        glGetShaderInfoLog(shader, GLsizei(log.size()), nullptr, log.data());
        glDeleteShader(shader);
        return Error{ErrorCode::gl_failed,
                     std::string(stage == GL_VERTEX_SHADER ? "vertex" : "fragment") +
                         " shader did not compile: " + log.data()};
    }
    return shader;
}

} // namespace

Image read_pixels(int width, int height) {
    Image image;
    image.width = width;
    image.height = height;
    image.rgba.resize(std::size_t(width) * height * 4);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, image.rgba.data());
    const std::size_t row = std::size_t(width) * 4;
    for (int y = 0; y < height / 2; ++y) {
        std::swap_ranges(image.rgba.begin() + std::ptrdiff_t(y * row),
                         image.rgba.begin() + std::ptrdiff_t((y + 1) * row),
                         image.rgba.begin() + std::ptrdiff_t((height - 1 - y) * row));
    }
    return image;
}

Image read_pixels16(int width, int height) {
    Image image;
    image.width = width;
    image.height = height;
    const std::size_t row = std::size_t(width) * 4;
    image.rgba16.resize(row * std::size_t(height));
    glPixelStorei(GL_PACK_ALIGNMENT, 2);
    glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_SHORT, image.rgba16.data());
    for (int y = 0; y < height / 2; ++y) {
        std::swap_ranges(image.rgba16.begin() + std::ptrdiff_t(y * row),
                         image.rgba16.begin() + std::ptrdiff_t((y + 1) * row),
                         image.rgba16.begin() + std::ptrdiff_t((height - 1 - y) * row));
    }
    image.rgba.resize(image.rgba16.size());
    std::transform(
        image.rgba16.begin(), image.rgba16.end(), image.rgba.begin(),
        [](std::uint16_t v) { return std::uint8_t((unsigned(v) * 255u + 32767u) / 65535u); });
    return image;
}

Status check(const char *what) {
    GLenum first = glGetError();
    if (first == GL_NO_ERROR) {
        return Ok{};
    }
    while (glGetError() != GL_NO_ERROR) {
    }
    return Error{ErrorCode::gl_failed, std::string(what) + " failed: " + error_name(first)};
}

Result<GLuint> make_program(const std::string &vertex_source, const std::string &fragment_source) {
    auto vs = compile(GL_VERTEX_SHADER, vertex_source);
    if (!vs) {
        return vs.error();
    }
    auto fs = compile(GL_FRAGMENT_SHADER, fragment_source);
    if (!fs) {
        glDeleteShader(*vs);
        return fs.error();
    }
    GLuint program = glCreateProgram();
    glAttachShader(program, *vs);
    glAttachShader(program, *fs);
    glLinkProgram(program);
    glDeleteShader(*vs);
    glDeleteShader(*fs);
    GLint ok = GL_FALSE;
    glGetProgramiv(program, GL_LINK_STATUS, &ok);
    if (ok != GL_TRUE) {
        GLint length = 0;
        glGetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
        std::vector<char> log(std::size_t(length > 0 ? length : 1));
        glGetProgramInfoLog(program, GLsizei(log.size()), nullptr, log.data());
        glDeleteProgram(program);
        return Error{ErrorCode::gl_failed, std::string("program did not link: ") + log.data()};
    }
    return program;
}

} // namespace dot3::gl
