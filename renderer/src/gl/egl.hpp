#pragma once
// EGL display selection and context creation (private to renderer/src/gl).

#include "dot3/render_context.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <string>

namespace dot3::egl {

/// A process-wide initialized display. Displays are opened once and kept for the life of the
/// process: eglTerminate would tear down every context on the display, including other threads'.
struct Display {
    EGLDisplay display = EGL_NO_DISPLAY;
    std::string platform; ///< "device" or "surfaceless"
    std::string device;   ///< description of the EGL device, when platform is "device"
    bool no_config_context = false;
    bool surfaceless_context = false;
};

/// Opens (or returns the already opened) display for these options. Thread-safe.
Result<Display> open_display(const ContextOptions &options);

/// "eglFoo failed: EGL_BAD_ALLOC (0x3003)" for the current thread's eglGetError().
std::string describe_failure(const char *call);

} // namespace dot3::egl
