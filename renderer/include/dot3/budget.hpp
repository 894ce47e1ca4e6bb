#pragma once
// One request's bounds on memory and time. Every stage (loading, image decoding, bases, upload,
// each frame, encoding) estimates what it will hold from the declared counts and sizes and checks
// the estimate against `max_bytes` *before* it allocates, and checks the deadline before it
// starts, so a request is refused or stopped instead of spending what it was never given.

#include "dot3/result.hpp"

#include <chrono>
#include <cstddef>
#include <string_view>

namespace dot3 {

struct Budget {
    using Clock = std::chrono::steady_clock;
    /// Bytes one request may hold at once: the expanded geometry, decoded images, GPU buffers,
    /// framebuffers and the answer, as estimated from declared counts before they exist.
    std::size_t max_bytes = std::size_t(1) << 30;
    /// When the request's work must stop (render_deadline past it); max: never.
    Clock::time_point deadline = Clock::time_point::max();

    /// too_large naming `what`, the bytes it needs and the budget, when `bytes` is over it.
    Status check_bytes(std::size_t bytes, std::string_view what) const;
    /// render_deadline naming the stage that found the deadline passed.
    Status check_deadline(std::string_view stage) const;
};

/// a * b + c, saturating at SIZE_MAX (declared counts are untrusted and may overflow).
std::size_t saturating_mul_add(std::size_t a, std::size_t b, std::size_t c = 0) noexcept;

} // namespace dot3
