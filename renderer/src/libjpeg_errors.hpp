#pragma once
// libjpeg's error callbacks, shared by the JPEG decoder (input/) and encoder (output/). libjpeg
// reports a fatal error through error_exit, which must not return: on_jpeg_error copies the
// message and longjmps back to the small wrapper that called libjpeg (no C++ object with a
// destructor in between); warnings are dropped (libjpeg's default prints them to stderr).

#include <cstdio> // jpeglib.h needs FILE and size_t first
#include <jpeglib.h>

#include <csetjmp>

namespace dot3::detail {

struct JpegErrors {
    jpeg_error_mgr manager; // first: libjpeg's err pointer is cast back to JpegErrors
    std::jmp_buf jump;
    char message[JMSG_LENGTH_MAX];
};

inline void on_jpeg_error(j_common_ptr cinfo) {
    auto *errors = reinterpret_cast<JpegErrors *>(cinfo->err);
    (*cinfo->err->format_message)(cinfo, errors->message);
    std::longjmp(errors->jump, 1);
}

inline void on_jpeg_message(j_common_ptr) {}

} // namespace dot3::detail
