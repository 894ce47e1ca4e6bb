#pragma once
// libpng's error and warning callbacks, shared by the PNG decoder (input/) and encoder (output/):
// an error's message is copied into the PngError that png_get_error_ptr points at, then libpng
// jumps back to the small wrapper that called it (no C++ object with a destructor in between).

#include <png.h>

#include <cstdio>

namespace dot3::detail {

struct PngError {
    char message[200] = {};
};

inline void on_png_error(png_structp png, png_const_charp message) {
    auto *error = static_cast<PngError *>(png_get_error_ptr(png));
    std::snprintf(error->message, sizeof error->message, "%s", message ? message : "");
    png_longjmp(png, 1);
}

// Warnings (a bad CRC on an ancillary chunk, say) are not errors, and not printed.
inline void on_png_warning(png_structp, png_const_charp) {}

} // namespace dot3::detail
