#pragma once
// dot3's error model for expected failures: a Result<T> holds either a value or an Error whose
// ErrorCode is stable (tests assert codes). DOT3_ERROR_CODES is the one table of the codes: each
// one's name, the HTTP status dot3d answers it with, the CLI's exit code and its meaning.

#include <cassert>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>

namespace dot3 {

// clang-format off
/// Every error code the renderer library returns, one row each: X(name, status, exit, meaning).
/// `name` is the enumerator and its snake_case name (to_string), part of dot3's public contract:
/// it appears as `error.code` in HTTP bodies and in CLI messages. `status` is the HTTP status
/// dot3d answers it with (server/errors.cpp); `exit` the dot3 CLI's exit code when a render
/// in-process fails with it (client/commands.cpp: 2 bad usage or input, 3 server, network or
/// environment); `meaning` documents the value. dot3d's own codes, which the renderer never
/// returns (the HTTP layer's, the render queue's, the job stores'), are in server/errors.hpp.
#define DOT3_ERROR_CODES(X)                                                                        \
    X(egl_unavailable, 503, 3,                                                                     \
      "No EGL display could be opened or initialized (no driver, no usable platform).")            \
    X(egl_failed, 503, 3,                                                                          \
      "An EGL call failed after the display was open; the message names the call and its error.")  \
    X(gl_failed, 500, 2,                                                                           \
      "OpenGL reported an error, an incomplete framebuffer or a shader that did not compile.")     \
    X(self_test_failed, 503, 2,                                                                    \
      "The render context drew a test pattern and read back something other than expected.")       \
    X(invalid_argument, 400, 2,                                                                    \
      "An argument is outside what the API accepts (an image size of 0, say).")                    \
    X(malformed, 400, 2,                                                                           \
      "The request body or a document is not well-formed (JSON syntax, a truncated GLB).")         \
    X(invalid_scene, 400, 2,                                                                       \
      "A document is well-formed but names an unknown key, a wrong type or a value out of range.") \
    X(too_large, 413, 2,                                                                           \
      "Input exceeds a configured limit (size, nesting depth, counts, image dimensions).")         \
    X(unusable, 422, 2,                                                                            \
      "The input is well-formed but unusable (an index out of range, a normal map without UVs).")  \
    X(forbidden_uri, 422, 2,                                                                       \
      "A URI in a model names something dot3 will not read (a file path, http:, file:, ..).")      \
    X(missing_file, 422, 2,                                                                        \
      "A file a model names was not supplied with it.")                                            \
    X(unsupported_format, 415, 2,                                                                  \
      "The input's format is not one dot3 reads.")                                                 \
    X(io_failed, 500, 3,                                                                           \
      "An I/O operation on a file the user named failed.")                                         \
    X(render_deadline, 503, 2,                                                                     \
      "The request's deadline passed; its work was stopped (Budget::deadline).")                   \
    X(internal, 500, 2,                                                                            \
      "A bug: an invariant that should hold did not.")
// clang-format on

/// Why an operation failed: one enumerator per row of DOT3_ERROR_CODES, documented there.
enum class ErrorCode {
#define DOT3_ERROR_ENUMERATOR(name, status_code, exit_code, meaning) name,
    DOT3_ERROR_CODES(DOT3_ERROR_ENUMERATOR)
#undef DOT3_ERROR_ENUMERATOR
};

/// The stable snake_case name of a code, e.g. "egl_unavailable".
std::string_view to_string(ErrorCode code) noexcept;

/// An expected failure: a code and a message a person can act on.
struct Error {
    ErrorCode code = ErrorCode::internal;
    std::string message;
};

/// A value or an error (an Error unless `E` says otherwise: dot3d's HttpError, say). Access the
/// value only after checking ok() (asserted).
template <typename T, typename E = Error> class Result {
  public:
    Result(T value) : v_(std::move(value)) {}
    Result(E error) : v_(std::move(error)) {}
    Result(ErrorCode code, std::string message) requires std::is_same_v<E, Error>
        : v_(Error{code, std::move(message)}) {}

    bool ok() const noexcept { return v_.index() == 0; }
    explicit operator bool() const noexcept { return ok(); }

    T &value() & {
        assert(ok());
        return std::get<0>(v_);
    }
    const T &value() const & {
        assert(ok());
        return std::get<0>(v_);
    }
    T &&value() && {
        assert(ok());
        return std::get<0>(std::move(v_));
    }
    T *operator->() { return &value(); }
    const T *operator->() const { return &value(); }
    T &operator*() & { return value(); }
    const T &operator*() const & { return value(); }

    const E &error() const {
        assert(!ok());
        return std::get<1>(v_);
    }

  private:
    std::variant<T, E> v_;
};

/// Result of an operation with no value.
struct Ok {};
using Status = Result<Ok>;

} // namespace dot3
