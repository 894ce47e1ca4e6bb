#pragma once
// The one boundary at the GPU: a headless OpenGL context obtained through EGL, current on the
// thread that created it. Everything that touches EGL or GL lives behind this class.

#include "dot3/image.hpp"
#include "dot3/result.hpp"

#include <memory>
#include <optional>
#include <string>

namespace dot3 {

struct Scene;
struct RenderOptions;
struct RenderStats;
struct PreparedGeometry;

/// Which EGL platform to open.
enum class EglPlatform {
    /// EGL_EXT_platform_device with a hardware device if there is one, else Mesa surfaceless,
    /// else a software EGL device.
    automatic,
    /// EGL_EXT_platform_device only (a GPU; DOT3_EGL_DEVICE or device_index picks one).
    device,
    /// EGL_MESA_platform_surfaceless only (Mesa, llvmpipe when no GPU driver is loaded).
    surfaceless,
};

/// How to create a context.
struct ContextOptions {
    EglPlatform platform = EglPlatform::automatic;
    /// Index into eglQueryDevicesEXT's list; only hardware devices are considered unless
    /// platform is `device`. Unset: the first hardware device.
    std::optional<int> device_index;

    /// Options from the environment: DOT3_EGL_PLATFORM (auto|device|surfaceless) and
    /// DOT3_EGL_DEVICE (an index).
    static ContextOptions from_environment();
};

/// What the driver reports about a context.
struct ContextInfo {
    std::string platform; ///< "device" or "surfaceless"
    std::string device;   ///< the EGL device's DRM name or extension string, if any
    std::string vendor;   ///< GL_VENDOR
    std::string renderer; ///< GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
    std::string version;  ///< GL_VERSION
    int gl_major = 0;
    int gl_minor = 0;
    int max_samples = 1;      ///< GL_MAX_SAMPLES
    int max_texture_size = 0; ///< GL_MAX_TEXTURE_SIZE
    /// GL_MAX_TEXTURE_MAX_ANISOTROPY (GL_EXT_texture_filter_anisotropic or GL 4.6); 1 without.
    float max_anisotropy = 1;
};

/// A headless OpenGL core context (4.x where available, 3.3 at least) with no surface: it
/// renders into framebuffer objects. It is made current on the creating thread and must be used
/// only there; destroy it on that thread too. Not copyable or movable.
class RenderContext {
  public:
    /// Opens the display (once per process, shared by all contexts) and creates a context.
    /// Failures name the EGL call and its error code.
    static Result<std::unique_ptr<RenderContext>> create(const ContextOptions &options = {});

    ~RenderContext();
    RenderContext(const RenderContext &) = delete;
    RenderContext &operator=(const RenderContext &) = delete;

    const ContextInfo &info() const;

    /// Draws the self-test pattern (described at kTestPattern*) into a width x height
    /// framebuffer and reads it back. Used by /readyz and the context tests.
    Result<Image> render_test_pattern(int width, int height);

    /// Draws the pattern and checks the pixels read back; self_test_failed if they differ.
    Status self_test();

    struct Impl;

  private:
    friend Result<Image> render(RenderContext &, const Scene &, const RenderOptions &,
                                RenderStats *, const PreparedGeometry *);
    explicit RenderContext(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

/// The self-test pattern: an opaque background of kTestPatternBackground with one triangle of
/// kTestPatternColor whose corners, in normalized device coordinates, are (-0.5, -0.5),
/// (0.5, -0.5) and (0, 0.5). Colours are RGBA8, written without sRGB encoding.
inline constexpr std::uint8_t kTestPatternBackground[4] = {32, 64, 96, 255};
inline constexpr std::uint8_t kTestPatternColor[4] = {255, 128, 0, 255};

} // namespace dot3
