#include "gl/egl.hpp"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <vector>

namespace dot3::egl {

namespace {

bool has_extension(const char *list, const char *name) {
    if (list == nullptr) {
        return false;
    }
    const std::size_t n = std::strlen(name);
    for (const char *p = list; (p = std::strstr(p, name)) != nullptr; p += n) {
        const bool starts = p == list || p[-1] == ' ';
        const bool ends = p[n] == ' ' || p[n] == '\0';
        if (starts && ends) {
            return true;
        }
    }
    return false;
}

const char *error_name(EGLint e) {
    switch (e) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CURRENT_SURFACE: return "EGL_BAD_CURRENT_SURFACE";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_SURFACE: return "EGL_BAD_SURFACE";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    case EGL_BAD_NATIVE_PIXMAP: return "EGL_BAD_NATIVE_PIXMAP";
    case EGL_BAD_NATIVE_WINDOW: return "EGL_BAD_NATIVE_WINDOW";
    case EGL_CONTEXT_LOST: return "EGL_CONTEXT_LOST";
    default: return "unknown EGL error";
    }
}

struct Entry {
    PFNEGLQUERYDEVICESEXTPROC query_devices = nullptr;
    PFNEGLQUERYDEVICESTRINGEXTPROC query_device_string = nullptr;
    PFNEGLGETPLATFORMDISPLAYEXTPROC get_platform_display = nullptr;
};

Entry load_entry_points() {
    Entry e;
    e.query_devices =
        reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    e.query_device_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
        eglGetProcAddress("eglQueryDeviceStringEXT"));
    e.get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
        eglGetProcAddress("eglGetPlatformDisplayEXT"));
    return e;
}

Result<Display> initialize(EGLDisplay display, std::string platform, std::string device) {
    if (display == EGL_NO_DISPLAY) {
        return Error{ErrorCode::egl_unavailable, describe_failure("eglGetPlatformDisplayEXT")};
    }
    EGLint major = 0, minor = 0;
    if (eglInitialize(display, &major, &minor) != EGL_TRUE) {
        return Error{ErrorCode::egl_unavailable, describe_failure("eglInitialize")};
    }
    const char *extensions = eglQueryString(display, EGL_EXTENSIONS);
    Display d;
    d.display = display;
    d.platform = std::move(platform);
    d.device = std::move(device);
    d.no_config_context = has_extension(extensions, "EGL_KHR_no_config_context");
    d.surfaceless_context = has_extension(extensions, "EGL_KHR_surfaceless_context");
    if (!d.surfaceless_context) {
        // Without it a context cannot be made current with no surface; keep the display open
        // (it is shared) but refuse it.
        return Error{ErrorCode::egl_unavailable,
                     "the EGL display lacks EGL_KHR_surfaceless_context (platform " + d.platform +
                         ")"};
    }
    return d;
}

struct Device {
    EGLDeviceEXT handle;
    std::string description;
    bool software;
};

std::vector<Device> list_devices(const Entry &e) {
    std::vector<Device> out;
    if (e.query_devices == nullptr) {
        return out;
    }
    EGLint count = 0;
    if (e.query_devices(0, nullptr, &count) != EGL_TRUE || count <= 0) {
        return out;
    }
    std::vector<EGLDeviceEXT> handles(static_cast<std::size_t>(count));
    if (e.query_devices(count, handles.data(), &count) != EGL_TRUE) {
        return out;
    }
    handles.resize(static_cast<std::size_t>(count));
    for (EGLDeviceEXT h : handles) {
        const char *ext =
            e.query_device_string ? e.query_device_string(h, EGL_EXTENSIONS) : nullptr;
        std::string description;
#ifdef EGL_DRM_DEVICE_FILE_EXT
        if (has_extension(ext, "EGL_EXT_device_drm") && e.query_device_string) {
            if (const char *file = e.query_device_string(h, EGL_DRM_DEVICE_FILE_EXT)) {
                description = file;
            }
        }
#endif
        if (description.empty() && ext != nullptr) {
            description = ext;
        }
        out.push_back(Device{h, description, has_extension(ext, "EGL_MESA_device_software")});
    }
    return out;
}

Result<Display> open_uncached(const ContextOptions &options) {
    const char *client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (client == nullptr) {
        return Error{ErrorCode::egl_unavailable,
                     "no EGL client extensions: " +
                         describe_failure("eglQueryString(EGL_NO_DISPLAY)")};
    }
    const Entry e = load_entry_points();
    if (e.get_platform_display == nullptr) {
        return Error{ErrorCode::egl_unavailable, "eglGetPlatformDisplayEXT is not available"};
    }
    std::string reasons;
    const bool want_device = options.platform != EglPlatform::surfaceless;
    const bool device_ok = has_extension(client, "EGL_EXT_platform_device") &&
                           (has_extension(client, "EGL_EXT_device_enumeration") ||
                            has_extension(client, "EGL_EXT_device_base"));
    std::vector<Device> devices;
    if (want_device && device_ok) {
        devices = list_devices(e);
        const Device *chosen = nullptr;
        if (options.device_index) {
            const int i = *options.device_index;
            if (i < 0 || i >= int(devices.size())) {
                return Error{ErrorCode::egl_unavailable,
                             "EGL device index " + std::to_string(i) + " does not exist (" +
                                 std::to_string(devices.size()) + " devices)"};
            }
            chosen = &devices[std::size_t(i)];
        } else {
            for (const Device &d : devices) {
                if (!d.software) {
                    chosen = &d;
                    break;
                }
            }
            if (chosen == nullptr && options.platform == EglPlatform::device && !devices.empty()) {
                chosen = &devices.front();
            }
        }
        if (chosen != nullptr) {
            auto r =
                initialize(e.get_platform_display(EGL_PLATFORM_DEVICE_EXT, chosen->handle, nullptr),
                           "device", chosen->description);
            if (r || options.platform == EglPlatform::device) {
                return r;
            }
            reasons += r.error().message + "; ";
        } else {
            reasons += "no hardware EGL device; ";
        }
    } else if (want_device) {
        reasons += "EGL_EXT_platform_device is not supported; ";
    }
    if (options.platform == EglPlatform::device) {
        return Error{ErrorCode::egl_unavailable, "no EGL device display: " + reasons};
    }
    if (has_extension(client, "EGL_MESA_platform_surfaceless")) {
        auto r = initialize(
            e.get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr),
            "surfaceless", "");
        if (r || options.platform == EglPlatform::surfaceless) {
            return r;
        }
        reasons += r.error().message + "; ";
    } else {
        reasons += "EGL_MESA_platform_surfaceless is not supported; ";
        if (options.platform == EglPlatform::surfaceless) {
            return Error{ErrorCode::egl_unavailable, reasons};
        }
    }
    // Last resort: a software EGL device (Mesa's llvmpipe exposed through platform_device).
    for (const Device &d : devices) {
        if (d.software) {
            auto r = initialize(e.get_platform_display(EGL_PLATFORM_DEVICE_EXT, d.handle, nullptr),
                                "device", d.description);
            if (r) {
                return r;
            }
            reasons += r.error().message + "; ";
        }
    }
    return Error{ErrorCode::egl_unavailable, "no usable EGL display: " + reasons};
}

} // namespace

std::string describe_failure(const char *call) {
    const EGLint e = eglGetError();
    char code[16];
    std::snprintf(code, sizeof code, "0x%04X", static_cast<unsigned>(e));
    return std::string(call) + " failed: " + error_name(e) + " (" + code + ")";
}

Result<Display> open_display(const ContextOptions &options) {
    static std::mutex mutex;
    static std::map<std::pair<int, int>, Display> opened;
    const std::pair<int, int> key{static_cast<int>(options.platform),
                                  options.device_index.value_or(-1)};
    std::lock_guard lock(mutex);
    if (auto it = opened.find(key); it != opened.end()) {
        return it->second;
    }
    auto r = open_uncached(options);
    if (r) {
        opened.emplace(key, *r);
    }
    return r;
}

} // namespace dot3::egl
