#include "dot3/render_context.hpp"

#include "gl/context_impl.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

namespace dot3 {

namespace {

// The self-test triangle, attribute-less: corners come from gl_VertexID.
constexpr const char *kPatternVertex = R"(#version 330 core
const vec2 corners[3] = vec2[3](vec2(-0.5, -0.5), vec2(0.5, -0.5), vec2(0.0, 0.5));
void main() { gl_Position = vec4(corners[gl_VertexID], 0.0, 1.0); }
)";
constexpr const char *kPatternFragment = R"(#version 330 core
uniform vec4 color;
out vec4 frag;
void main() { frag = color; }
)";

std::string gl_string(GLenum name) {
    const auto *s = reinterpret_cast<const char *>(glGetString(name));
    return s != nullptr ? s : "";
}

EGLContext create_core_context(const egl::Display &d, int &major, int &minor) {
    EGLConfig config = nullptr;
    if (!d.no_config_context) {
        const EGLint attributes[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE,
                                     EGL_PBUFFER_BIT, EGL_NONE};
        EGLint count = 0;
        if (eglChooseConfig(d.display, attributes, &config, 1, &count) != EGL_TRUE || count < 1) {
            return EGL_NO_CONTEXT;
        }
    }
    // Newest core profile first; 3.3 is the floor the shaders are written for.
    constexpr int kVersions[][2] = {{4, 6}, {4, 5}, {4, 3}, {4, 1}, {4, 0}, {3, 3}};
    for (const auto &v : kVersions) {
        const EGLint attributes[] = {EGL_CONTEXT_MAJOR_VERSION,
                                     v[0],
                                     EGL_CONTEXT_MINOR_VERSION,
                                     v[1],
                                     EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                     EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                     EGL_NONE};
        EGLContext c = eglCreateContext(d.display, config, EGL_NO_CONTEXT, attributes);
        if (c != EGL_NO_CONTEXT) {
            major = v[0];
            minor = v[1];
            return c;
        }
    }
    return EGL_NO_CONTEXT;
}

} // namespace

ContextOptions ContextOptions::from_environment() {
    ContextOptions o;
    if (const char *p = std::getenv("DOT3_EGL_PLATFORM")) {
        if (std::strcmp(p, "device") == 0) {
            o.platform = EglPlatform::device;
        } else if (std::strcmp(p, "surfaceless") == 0) {
            o.platform = EglPlatform::surfaceless;
        }
    }
    if (const char *p = std::getenv("DOT3_EGL_DEVICE"); p != nullptr && *p != '\0') {
        char *end = nullptr;
        const long i = std::strtol(p, &end, 10);
        if (end != p && *end == '\0' && i >= 0 && i < 1024) {
            o.device_index = static_cast<int>(i);
        }
    }
    return o;
}

RenderContext::Impl::~Impl() {
    if (context != EGL_NO_CONTEXT) {
        if (pattern_program != 0) {
            glDeleteProgram(pattern_program);
        }
        if (empty_vao != 0) {
            glDeleteVertexArrays(1, &empty_vao);
        }
        for (auto &[key, program] : programs) {
            glDeleteProgram(program);
        }
        for (auto &[key, texture] : environments) {
            glDeleteTextures(1, &texture);
        }
        if (dfg_texture != 0) {
            glDeleteTextures(1, &dfg_texture);
        }
        for (auto &[key, texture] : specular_slices) {
            glDeleteTextures(1, &texture);
        }
        eglMakeCurrent(display.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        eglDestroyContext(display.display, context);
        eglReleaseThread();
    }
}

RenderContext::RenderContext(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RenderContext::~RenderContext() = default;

const ContextInfo &RenderContext::info() const {
    return impl_->info;
}

Result<std::unique_ptr<RenderContext>> RenderContext::create(const ContextOptions &options) {
    auto display = egl::open_display(options);
    if (!display) {
        return display.error();
    }
    // eglBindAPI is per thread: bind on the thread that will own the context.
    if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE) {
        return Error{ErrorCode::egl_failed, egl::describe_failure("eglBindAPI(EGL_OPENGL_API)")};
    }
    auto impl = std::make_unique<Impl>();
    impl->display = *display;
    int major = 0, minor = 0;
    impl->context = create_core_context(impl->display, major, minor);
    if (impl->context == EGL_NO_CONTEXT) {
        return Error{ErrorCode::egl_failed,
                     egl::describe_failure("eglCreateContext (OpenGL 3.3+ core profile)")};
    }
    if (eglMakeCurrent(impl->display.display, EGL_NO_SURFACE, EGL_NO_SURFACE, impl->context) !=
        EGL_TRUE) {
        Error e{ErrorCode::egl_failed, egl::describe_failure("eglMakeCurrent")};
        eglDestroyContext(impl->display.display, impl->context);
        impl->context = EGL_NO_CONTEXT;
        return e;
    }
    ContextInfo &info = impl->info;
    info.platform = impl->display.platform;
    info.device = impl->display.device;
    info.vendor = gl_string(GL_VENDOR);
    info.renderer = gl_string(GL_RENDERER);
    info.version = gl_string(GL_VERSION);
    glGetIntegerv(GL_MAJOR_VERSION, &info.gl_major);
    glGetIntegerv(GL_MINOR_VERSION, &info.gl_minor);
    glGetIntegerv(GL_MAX_SAMPLES, &info.max_samples);
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &info.max_texture_size);
    // Anisotropic filtering: core in 4.6, else the extension (llvmpipe offers it); asking for
    // the limit without either is an error, so look first.
    bool anisotropic = info.gl_major > 4 || (info.gl_major == 4 && info.gl_minor >= 6);
    GLint extensions = 0;
    glGetIntegerv(GL_NUM_EXTENSIONS, &extensions);
    for (GLint i = 0; i < extensions && !anisotropic; ++i) {
        const auto *name = reinterpret_cast<const char *>(glGetStringi(GL_EXTENSIONS, GLuint(i)));
        anisotropic =
            name != nullptr && (std::string_view(name) == "GL_EXT_texture_filter_anisotropic" ||
                                std::string_view(name) == "GL_ARB_texture_filter_anisotropic");
    }
    if (anisotropic) {
        glGetFloatv(GL_MAX_TEXTURE_MAX_ANISOTROPY, &info.max_anisotropy);
    }
    (void)major;
    (void)minor;
    if (auto s = gl::check("querying the context"); !s) {
        return s.error();
    }
    return std::unique_ptr<RenderContext>(new RenderContext(std::move(impl)));
}

Result<Image> RenderContext::render_test_pattern(int width, int height) {
    if (width <= 0 || height <= 0 || width > 4096 || height > 4096) {
        return Error{ErrorCode::invalid_argument, "test pattern size must be 1..4096 per side"};
    }
    Impl &s = *impl_;
    if (s.pattern_program == 0) {
        auto program = gl::make_program(kPatternVertex, kPatternFragment);
        if (!program) {
            return program.error();
        }
        s.pattern_program = *program;
    }
    if (s.empty_vao == 0) {
        glGenVertexArrays(1, &s.empty_vao); // shared with the specular slices' pass
    }
    GLuint fbo = 0, color = 0;
    glGenFramebuffers(1, &fbo);
    glGenRenderbuffers(1, &color);
    glBindRenderbuffer(GL_RENDERBUFFER, color);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color);
    Result<Image> out = Error{ErrorCode::internal, ""};
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
        out = Error{ErrorCode::gl_failed, "test-pattern framebuffer is incomplete"};
    } else {
        glViewport(0, 0, width, height);
        glDisable(GL_DEPTH_TEST);
        glDisable(GL_FRAMEBUFFER_SRGB);
        const auto *bg = kTestPatternBackground;
        glClearColor(bg[0] / 255.0f, bg[1] / 255.0f, bg[2] / 255.0f, bg[3] / 255.0f);
        glClear(GL_COLOR_BUFFER_BIT);
        glUseProgram(s.pattern_program);
        const auto *c = kTestPatternColor;
        glUniform4f(glGetUniformLocation(s.pattern_program, "color"), c[0] / 255.0f, c[1] / 255.0f,
                    c[2] / 255.0f, c[3] / 255.0f);
        glBindVertexArray(s.empty_vao);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        Image image = gl::read_pixels(width, height);
        if (auto st = gl::check("drawing the test pattern"); !st) {
            out = st.error();
        } else {
            out = std::move(image);
        }
    }
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glDeleteFramebuffers(1, &fbo);
    glDeleteRenderbuffers(1, &color);
    return out;
}

Status RenderContext::self_test() {
    constexpr int kSize = 32;
    auto image = render_test_pattern(kSize, kSize);
    if (!image) {
        return image.error();
    }
    // The centre lies inside the triangle, the corners outside it.
    const auto same = [](const std::uint8_t *p, const std::uint8_t *want) {
        for (int i = 0; i < 4; ++i) {
            if (std::abs(int(p[i]) - int(want[i])) > 1) {
                return false;
            }
        }
        return true;
    };
    if (!same(image->at(kSize / 2, kSize / 2), kTestPatternColor) ||
        !same(image->at(0, 0), kTestPatternBackground) ||
        !same(image->at(kSize - 1, kSize - 1), kTestPatternBackground)) {
        return Error{ErrorCode::self_test_failed,
                     "the test pattern read back wrong pixels (renderer " + impl_->info.renderer +
                         ")"};
    }
    return Ok{};
}

} // namespace dot3
