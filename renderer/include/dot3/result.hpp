#pragma once
// dot3's error model for expected failures: a Result<T> holds either a value or an Error whose
// ErrorCode is stable (the HTTP boundary maps codes to statuses; tests assert codes).

#include <cassert>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace dot3 {

/// Why an operation failed. The snake_case name (to_string) is part of dot3's public contract:
/// it appears as `error.code` in HTTP bodies and in CLI messages.
enum class ErrorCode {
    /// No EGL display could be opened or initialized (no driver, no usable platform).
    egl_unavailable,
    /// An EGL call failed after the display was open; the message names the call and its error.
    egl_failed,
    /// OpenGL reported an error, an incomplete framebuffer or a shader that did not compile.
    gl_failed,
    /// The render context drew a test pattern and read back something other than expected.
    self_test_failed,
    /// An argument is outside what the API accepts (an image size of 0, say).
    invalid_argument,
    /// The request body or a document is not well-formed (JSON syntax, a truncated GLB).
    malformed,
    /// A document is well-formed but names an unknown key, a wrong type or a value out of range.
    invalid_scene,
    /// Input exceeds a configured limit (size, nesting depth, counts, image dimensions).
    too_large,
    /// The input is well-formed but cannot be used (an index out of range, no UVs for a normal map).
    unusable,
    /// A URI in a model names something dot3 will not read (a file path, http:, file:, ..).
    forbidden_uri,
    /// A file a model names was not supplied with it.
    missing_file,
    /// The input's format is not one dot3 reads.
    unsupported_format,
    /// An I/O operation on a file the user named failed.
    io_failed,
    /// The request's deadline passed; its work was stopped (Budget::deadline).
    render_deadline,
    /// A bug: an invariant that should hold did not.
    internal,
};

/// The stable snake_case name of a code, e.g. "egl_unavailable".
std::string_view to_string(ErrorCode code) noexcept;

/// An expected failure: a code and a message a person can act on.
struct Error {
    ErrorCode code = ErrorCode::internal;
    std::string message;
};

/// A value or an Error. Access the value only after checking ok() (asserted).
template <typename T> class Result {
  public:
    Result(T value) : v_(std::move(value)) {}
    Result(Error error) : v_(std::move(error)) {}
    Result(ErrorCode code, std::string message) : v_(Error{code, std::move(message)}) {}

    bool ok() const noexcept { return v_.index() == 0; }
    explicit operator bool() const noexcept { return ok(); }

    T &value() & { assert(ok()); return std::get<0>(v_); }
    const T &value() const & { assert(ok()); return std::get<0>(v_); }
    T &&value() && { assert(ok()); return std::get<0>(std::move(v_)); }
    T *operator->() { return &value(); }
    const T *operator->() const { return &value(); }
    T &operator*() & { return value(); }
    const T &operator*() const & { return value(); }

    const Error &error() const { assert(!ok()); return std::get<1>(v_); }

  private:
    std::variant<T, Error> v_;
};

/// Result of an operation with no value.
struct Ok {};
using Status = Result<Ok>;

} // namespace dot3
